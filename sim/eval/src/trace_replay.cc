#include "actioncache/eval/trace_replay.h"

#include <algorithm>
#include <deque>
#include <iterator>
#include <limits>
#include <map>
#include <memory>
#include <set>

#include "actioncache/cache/flat_index.h"
#include "actioncache/cache/replacement_policy.h"

namespace actioncache::eval {
namespace {

using cache::EntryId;

constexpr int64_t kNever = std::numeric_limits<int64_t>::max();

std::vector<float> Unit(std::vector<float> v) {
  cache::NormalizeL2(v.data(), v.size());
  return v;
}

float Dot(const std::vector<float>& a, const std::vector<float>& b) {
  float s = 0;
  for (size_t i = 0; i < a.size(); ++i) s += a[i] * b[i];
  return s;
}

// For every committed key, in commit order, the times (event indices) of
// the later lookups within T_hit of it.
std::vector<std::vector<int64_t>> FutureUses(
    const std::vector<TraceEvent>& trace, float t_hit) {
  std::vector<std::vector<float>> queries;
  std::vector<int64_t> query_time;
  for (size_t t = 0; t < trace.size(); ++t) {
    if (trace[t].kind != TraceEvent::kLookup) continue;
    queries.push_back(Unit(trace[t].keys[0]));
    query_time.push_back(static_cast<int64_t>(t));
  }
  std::vector<std::vector<int64_t>> uses;
  for (size_t t = 0; t < trace.size(); ++t) {
    if (trace[t].kind != TraceEvent::kCommit) continue;
    for (const auto& k : trace[t].keys) {
      const std::vector<float> key = Unit(k);
      std::vector<int64_t> times;
      for (size_t q = 0; q < queries.size(); ++q) {
        if (query_time[q] > static_cast<int64_t>(t) &&
            Dot(key, queries[q]) >= t_hit) {
          times.push_back(query_time[q]);
        }
      }
      uses.push_back(std::move(times));
    }
  }
  return uses;
}

// Belady's victim order: next use time per entry (farthest leaves first).
class BeladyOrder {
 public:
  explicit BeladyOrder(std::vector<std::vector<int64_t>> uses)
      : uses_(std::move(uses)) {}
  void Insert(EntryId id, int64_t now) { Set(id, NextUse(id, now)); }
  void Erase(EntryId id) {
    auto it = next_.find(id);
    if (it == next_.end()) return;
    order_.erase({it->second, id});
    next_.erase(it);
  }
  EntryId Victim() const { return std::prev(order_.end())->second; }
  void Refresh(EntryId id, int64_t now) {
    Erase(id);
    Insert(id, now);
  }

 private:
  int64_t NextUse(EntryId id, int64_t now) const {
    const auto& t = uses_[id - 1];
    auto it = std::upper_bound(t.begin(), t.end(), now);
    return it == t.end() ? kNever : *it;
  }
  void Set(EntryId id, int64_t next) {
    next_[id] = next;
    order_.insert({next, id});
  }
  std::vector<std::vector<int64_t>> uses_;
  std::map<EntryId, int64_t> next_;
  std::set<std::pair<int64_t, EntryId>> order_;
};

}  // namespace

ReplayResult Replay(const std::vector<TraceEvent>& trace, int key_dim,
                    const ReplayOptions& o) {
  ReplayResult r;
  cache::FlatIndex index(key_dim, 1);
  std::unique_ptr<cache::ReplacementPolicy> policy;
  std::unique_ptr<BeladyOrder> belady;
  if (o.policy) {
    policy = cache::NewReplacementPolicy(*o.policy, o.seed);
  } else {
    belady = std::make_unique<BeladyOrder>(FutureUses(trace, o.t_hit));
  }
  EntryId next_id = 1;
  const float zero = 0;
  std::deque<std::pair<int64_t, EntryId>> reported;  // (due, entry) touches
  for (size_t t = 0; t < trace.size(); ++t) {
    const int64_t now = static_cast<int64_t>(t);
    while (!reported.empty() && reported.front().first <= now) {
      // An entry evicted before its report arrived is no longer tracked.
      if (policy && index.Contains(reported.front().second)) {
        policy->Touch(reported.front().second);
      }
      reported.pop_front();
    }
    if (trace[t].kind == TraceEvent::kLookup) {
      ++r.lookups;
      const std::vector<float> q = Unit(trace[t].keys[0]);
      auto m = index.TopOne(q.data());
      if (!m || m->similarity < o.t_hit) continue;
      ++r.hits;
      r.hit_similarity_sum += m->similarity;
      if (policy && o.touch_delay == 0) policy->Touch(m->id);
      if (policy && o.touch_delay > 0) reported.push_back({now + o.touch_delay, m->id});
      if (belady) belady->Refresh(m->id, now);
      continue;
    }
    for (const auto& k : trace[t].keys) {
      const std::vector<float> key = Unit(k);
      const EntryId id = next_id++;
      index.Add(id, key.data(), &zero);
      ++r.inserts;
      if (policy) policy->Insert(id);
      if (belady) belady->Insert(id, now);
    }
    while (static_cast<int64_t>(index.size()) > o.capacity) {
      const EntryId victim =
          policy ? policy->Evict()->id : belady->Victim();
      if (belady) belady->Erase(victim);
      index.Remove(victim);
      ++r.evictions;
      r.victims.push_back(victim);
    }
  }
  for (size_t slot = 0; slot < index.size(); ++slot) {
    r.final_entries.push_back(index.IdAt(slot));
  }
  std::sort(r.final_entries.begin(), r.final_entries.end());
  return r;
}

ReplayAgreement Compare(const ReplayResult& a, const ReplayResult& b) {
  ReplayAgreement g;
  const size_t n = std::min(a.victims.size(), b.victims.size());
  size_t same = 0;
  for (size_t i = 0; i < n; ++i) same += a.victims[i] == b.victims[i] ? 1 : 0;
  const size_t most = std::max(a.victims.size(), b.victims.size());
  g.same_victims = most ? double(same) / most : 1.0;
  std::vector<EntryId> both;
  std::set_intersection(a.final_entries.begin(), a.final_entries.end(),
                        b.final_entries.begin(), b.final_entries.end(),
                        std::back_inserter(both));
  const size_t kept = std::max(a.final_entries.size(), b.final_entries.size());
  g.same_final_entries = kept ? double(both.size()) / kept : 1.0;
  return g;
}

}  // namespace actioncache::eval
