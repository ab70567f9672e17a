// Starts a project binary as a child process (integration tests, the
// evaluation driver), waits for its port file, and stops it with a chosen
// signal. Every wait is bounded, so a hung child is reported instead of
// hanging its parent.
//
// Thread-safety: a Subprocess is used from one thread.
#ifndef ACTIONCACHE_COMMON_SUBPROCESS_H_
#define ACTIONCACHE_COMMON_SUBPROCESS_H_

#include <sys/types.h>

#include <optional>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "absl/time/time.h"

namespace actioncache {

class Subprocess {
 public:
  // Runs `binary` with `args`; stdout and stderr go to `log_path`.
  static absl::StatusOr<Subprocess> Start(const std::string& binary,
                                          const std::vector<std::string>& args,
                                          const std::string& log_path);
  Subprocess(Subprocess&& other) noexcept;
  Subprocess& operator=(Subprocess&& other) noexcept;
  ~Subprocess();  // SIGKILLs a child that is still running

  // Waits until `path` holds a port number (the child writes it once it
  // listens); fails if the child exits first or `timeout` passes.
  absl::StatusOr<int> WaitForPortFile(const std::string& path,
                                      absl::Duration timeout);
  // Sends `sig`; then waits up to `timeout` for the exit status.
  absl::StatusOr<int> Stop(int sig, absl::Duration timeout);
  bool running() const { return pid_ > 0; }
  pid_t pid() const { return pid_; }

 private:
  explicit Subprocess(pid_t pid) : pid_(pid) {}
  std::optional<int> Reap(bool block);

  pid_t pid_ = -1;
};

}  // namespace actioncache

#endif  // ACTIONCACHE_COMMON_SUBPROCESS_H_
