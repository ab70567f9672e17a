// Random replacement: a dense array of tracked ids plus each id's slot, so
// Insert, Erase and Evict are O(1) (swap with the last slot, pop). The
// victim is ids_[rng.Uniform(size)] from a SplitMix64 seeded by the
// namespace, so a replayed trace evicts the same entries on every machine.
#include "absl/container/flat_hash_map.h"
#include "actioncache/cache/replacement_policy.h"
#include "actioncache/common/splitmix64.h"
#include "policies.h"

namespace actioncache::cache {
namespace {

class RandomPolicy final : public ReplacementPolicy {
 public:
  explicit RandomPolicy(uint64_t seed) : rng_(seed) {}

  PolicyKind kind() const override { return PolicyKind::kRandom; }

  void Insert(EntryId id) override {
    ++tick_;
    Restore(PolicyRecord{id, 1, tick_, tick_});
  }

  // Hits do not change the victim distribution; the record keeps counting
  // them so a checkpoint stays meaningful if the namespace is inspected.
  void Touch(EntryId id) override {
    auto it = slot_.find(id);
    if (it == slot_.end()) return;
    ++tick_;
    records_[it->second].frequency += 1;
    records_[it->second].last_access = tick_;
  }

  void Erase(EntryId id) override {
    auto it = slot_.find(id);
    if (it == slot_.end()) return;
    RemoveSlot(it->second);
  }

  std::optional<PolicyRecord> Evict() override {
    if (records_.empty()) return std::nullopt;
    const size_t slot = rng_.Uniform(records_.size());
    PolicyRecord victim = records_[slot];
    RemoveSlot(slot);
    return victim;
  }

  void Restore(const PolicyRecord& r) override {
    slot_[r.id] = records_.size();
    records_.push_back(r);
    tick_ = std::max({tick_, r.last_access, r.insertion});
  }

  std::vector<PolicyRecord> Snapshot() const override { return records_; }
  bool Contains(EntryId id) const override { return slot_.contains(id); }
  size_t size() const override { return records_.size(); }

 private:
  void RemoveSlot(size_t slot) {
    slot_.erase(records_[slot].id);
    if (slot + 1 != records_.size()) {
      records_[slot] = records_.back();
      slot_[records_[slot].id] = slot;
    }
    records_.pop_back();
  }

  SplitMix64 rng_;
  uint64_t tick_ = 0;
  std::vector<PolicyRecord> records_;
  absl::flat_hash_map<EntryId, size_t> slot_;
};

}  // namespace

std::unique_ptr<ReplacementPolicy> NewRandomPolicy(uint64_t seed) {
  return std::make_unique<RandomPolicy>(seed);
}

}  // namespace actioncache::cache
