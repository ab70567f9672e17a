#include "actioncache/rpc/process_tuning.h"

#include "absl/flags/flag.h"
#include "absl/synchronization/mutex.h"

ABSL_FLAG(bool, mutex_deadlock_detection, false,
          "check every absl::Mutex acquisition against a global lock graph "
          "and abort on a cycle (debugging; costs about 15% of CPU under "
          "load)");

namespace actioncache::rpc {

void TuneServerProcess() {
  absl::SetMutexDeadlockDetectionMode(
      absl::GetFlag(FLAGS_mutex_deadlock_detection)
          ? absl::OnDeadlockCycle::kAbort
          : absl::OnDeadlockCycle::kIgnore);
}

}  // namespace actioncache::rpc
