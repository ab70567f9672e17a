#include "src/replay_study.h"

#include <optional>

#include "actioncache/common/status_macros.h"
#include "actioncache/eval/trace_file.h"

namespace actioncache::experiment {

absl::Status ReplayStudy(const ExperimentOptions& o, const std::string& trace,
                         const std::string& ns, ExperimentResults& r) {
  ASSIGN_OR_RETURN(std::vector<eval::TraceEvent> events,
                   eval::LoadTrace(trace, ns, /*read_only_lookups=*/false));
  if (events.empty()) return absl::FailedPreconditionError("empty trace");
  for (const eval::TraceEvent& e : events) {
    (e.kind == eval::TraceEvent::kLookup ? r.replay_lookups
                                         : r.replay_commits) += 1;
  }
  const int dim = static_cast<int>(events[0].keys[0].size());
  const std::pair<const char*, std::optional<cache::PolicyKind>> policies[] = {
      {"LRU", cache::PolicyKind::kLru},       {"LFU", cache::PolicyKind::kLfu},
      {"FIFO", cache::PolicyKind::kFifo},     {"Random", cache::PolicyKind::kRandom},
      {"Belady (approx.)", std::nullopt}};
  for (const auto& [name, kind] : policies) {
    for (float t : o.t_hits) {
      eval::ReplayOptions ro;
      ro.capacity = o.replay_capacity;
      ro.t_hit = t;
      ro.policy = kind;
      r.replay.push_back({name, t, eval::Replay(events, dim, ro)});
    }
  }
  return absl::OkStatus();
}

}  // namespace actioncache::experiment
