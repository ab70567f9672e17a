// actioncache_cli verbs for PolicyService.
#ifndef ACTIONCACHE_CLIENT_POLICY_COMMANDS_H_
#define ACTIONCACHE_CLIENT_POLICY_COMMANDS_H_

#include <ostream>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "actioncache/client/policy_client.h"

namespace actioncache::client {

// True if `verb` is a policy verb (then RunPolicyCommand handles it).
bool IsPolicyCommand(const std::string& verb);
// `robot` is sent with predict (the episode's owner).
absl::Status RunPolicyCommand(const std::string& verb,
                              const std::vector<std::string>& args,
                              PolicyClient& client, uint64_t seed,
                              const std::string& robot, std::ostream& out);
const char* PolicyCommandsUsage();

}  // namespace actioncache::client

#endif  // ACTIONCACHE_CLIENT_POLICY_COMMANDS_H_
