// LRU, LFU and FIFO as one mechanism: an ordered set of (rank, id), where
// the rank is the tuple the policy evicts by, smallest first. The set gives
// O(log C) Insert / Touch / Erase / Evict and lets Restore place a record
// from a checkpoint at its exact position, which linked-list LRUs cannot do
// in O(log C).
#include <set>
#include <tuple>

#include "absl/container/flat_hash_map.h"
#include "actioncache/cache/replacement_policy.h"
#include "policies.h"

namespace actioncache::cache {
namespace {

using Rank = std::tuple<uint64_t, uint64_t, EntryId>;

class OrderedPolicy final : public ReplacementPolicy {
 public:
  explicit OrderedPolicy(PolicyKind kind) : kind_(kind) {}

  PolicyKind kind() const override { return kind_; }

  void Insert(EntryId id) override {
    ++tick_;
    Restore(PolicyRecord{id, 1, tick_, tick_});
  }

  void Touch(EntryId id) override {
    auto it = records_.find(id);
    if (it == records_.end()) return;
    order_.erase(RankOf(it->second));
    ++tick_;
    it->second.frequency += 1;
    it->second.last_access = tick_;
    order_.insert(RankOf(it->second));
  }

  void Erase(EntryId id) override {
    auto it = records_.find(id);
    if (it == records_.end()) return;
    order_.erase(RankOf(it->second));
    records_.erase(it);
  }

  std::optional<PolicyRecord> Evict() override {
    if (order_.empty()) return std::nullopt;
    const EntryId id = std::get<2>(*order_.begin());
    order_.erase(order_.begin());
    auto it = records_.find(id);
    PolicyRecord victim = it->second;
    records_.erase(it);
    return victim;
  }

  void Restore(const PolicyRecord& r) override {
    records_[r.id] = r;
    order_.insert(RankOf(r));
    tick_ = std::max({tick_, r.last_access, r.insertion});
  }

  std::vector<PolicyRecord> Snapshot() const override {
    std::vector<PolicyRecord> out;
    out.reserve(records_.size());
    for (const auto& [id, r] : records_) out.push_back(r);
    return out;
  }

  bool Contains(EntryId id) const override { return records_.contains(id); }
  size_t size() const override { return records_.size(); }

 private:
  Rank RankOf(const PolicyRecord& r) const {
    switch (kind_) {
      case PolicyKind::kLfu: return {r.frequency, r.last_access, r.id};
      case PolicyKind::kFifo: return {r.insertion, 0, r.id};
      default: return {r.last_access, 0, r.id};
    }
  }

  const PolicyKind kind_;
  uint64_t tick_ = 0;
  absl::flat_hash_map<EntryId, PolicyRecord> records_;
  std::set<Rank> order_;
};

}  // namespace

std::unique_ptr<ReplacementPolicy> NewOrderedPolicy(PolicyKind kind) {
  return std::make_unique<OrderedPolicy>(kind);
}

std::unique_ptr<ReplacementPolicy> NewReplacementPolicy(PolicyKind kind,
                                                        uint64_t seed) {
  if (kind == PolicyKind::kRandom) return NewRandomPolicy(seed);
  return NewOrderedPolicy(kind);
}

}  // namespace actioncache::cache
