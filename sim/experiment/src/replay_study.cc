#include "src/replay_study.h"

#include <optional>

#include "actioncache/common/status_macros.h"
#include "actioncache/eval/trace_file.h"

namespace actioncache::experiment {
namespace {

absl::Status NearReplay(const ExperimentOptions& o,
                        const std::vector<eval::TraceEvent>& events, int dim,
                        ExperimentResults& r) {
  ASSIGN_OR_RETURN(const cache::PolicyKind live, cache::ParsePolicyName(o.policy));
  eval::ReplayOptions ro;
  ro.capacity = o.replay_capacity;
  ro.t_hit = o.t_hit;
  ro.policy = live;
  const eval::ReplayResult immediate = eval::Replay(events, dim, ro);
  for (int64_t delay : {0, 10, 100, 1000}) {
    ro.touch_delay = delay;
    eval::ReplayResult late = delay == 0 ? immediate : eval::Replay(events, dim, ro);
    const eval::ReplayAgreement g = eval::Compare(immediate, late);
    r.near_replay.push_back({delay, std::move(late), g});
  }
  return absl::OkStatus();
}

}  // namespace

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
  return NearReplay(o, events, dim, r);
}

}  // namespace actioncache::experiment
