// The replacement-policy study of the experiment (internal): the online
// traffic of one namespace replayed offline at a small capacity.
#ifndef ACTIONCACHE_EXPERIMENT_SRC_REPLAY_STUDY_H_
#define ACTIONCACHE_EXPERIMENT_SRC_REPLAY_STUDY_H_

#include <string>

#include "absl/status/status.h"
#include "actioncache/experiment/protocol.h"

namespace actioncache::experiment {

// Replays the trace's non-read-only lookups and commits of `ns` under LRU,
// LFU, FIFO, Random and approximate Belady for every T_hit of the options.
absl::Status ReplayStudy(const ExperimentOptions& o, const std::string& trace,
                         const std::string& ns, ExperimentResults& r);

}  // namespace actioncache::experiment

#endif  // ACTIONCACHE_EXPERIMENT_SRC_REPLAY_STUDY_H_
