// Server binaries as child processes in integration tests (the launcher
// lives in ac_client).
#ifndef ACTIONCACHE_TESTS_INTEGRATION_SERVER_PROCESS_H_
#define ACTIONCACHE_TESTS_INTEGRATION_SERVER_PROCESS_H_

#include "actioncache/client/server_process.h"
#include "support/subprocess.h"

namespace actioncache::testing {

using ::actioncache::client::PickFreePort;
using ::actioncache::client::ServerProcess;

}  // namespace actioncache::testing

#endif  // ACTIONCACHE_TESTS_INTEGRATION_SERVER_PROCESS_H_
