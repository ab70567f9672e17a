// Tests of the replacement policies (LRU, LFU, FIFO, Random) behind
// NewReplacementPolicy. Every expected eviction order below is derived by
// hand from the table in replacement_policy.h, with the logical tick noted
// next to each operation.
#include "actioncache/cache/replacement_policy.h"

#include <algorithm>
#include <cstdint>
#include <memory>
#include <optional>
#include <random>
#include <set>
#include <string>
#include <vector>

#include "actioncache/common/splitmix64.h"
#include "gtest/gtest.h"

namespace actioncache::cache {
namespace {

std::unique_ptr<ReplacementPolicy> Make(PolicyKind kind, uint64_t seed = 0) {
  return NewReplacementPolicy(kind, seed);
}

// Evicts until empty; returns the ids in eviction order.
std::vector<EntryId> DrainIds(ReplacementPolicy& p) {
  std::vector<EntryId> out;
  while (auto r = p.Evict()) out.push_back(r->id);
  return out;
}

// Evicts until empty; returns the full records in eviction order.
std::vector<PolicyRecord> DrainRecords(ReplacementPolicy& p) {
  std::vector<PolicyRecord> out;
  while (auto r = p.Evict()) out.push_back(*r);
  return out;
}

void InsertAll(ReplacementPolicy& p, const std::vector<EntryId>& ids) {
  for (EntryId id : ids) p.Insert(id);
}

std::string KindName(PolicyKind kind) {
  switch (kind) {
    case PolicyKind::kLru: return "Lru";
    case PolicyKind::kLfu: return "Lfu";
    case PolicyKind::kFifo: return "Fifo";
    case PolicyKind::kRandom: return "Random";
  }
  return "Unknown";
}

using Ids = std::vector<EntryId>;

// ---------------------------------------------------------------- LRU

TEST(LruPolicyTest, KindIsLru) {
  EXPECT_EQ(Make(PolicyKind::kLru)->kind(), PolicyKind::kLru);
}

TEST(LruPolicyTest, TouchMovesToMostRecent) {
  auto p = Make(PolicyKind::kLru);
  InsertAll(*p, {1, 2, 3});  // ticks 1, 2, 3
  p->Touch(1);               // tick 4
  EXPECT_EQ(DrainIds(*p), (Ids{2, 3, 1}));
}

TEST(LruPolicyTest, EvictedRecordsCarryExactMetadata) {
  auto p = Make(PolicyKind::kLru);
  InsertAll(*p, {1, 2, 3});  // ticks 1, 2, 3
  p->Touch(1);               // tick 4
  std::vector<PolicyRecord> got = DrainRecords(*p);
  std::vector<PolicyRecord> want = {
      {2, 1, 2, 2},  // id, frequency, last_access, insertion
      {3, 1, 3, 3},
      {1, 2, 4, 1},
  };
  EXPECT_EQ(got, want);
}

TEST(LruPolicyTest, MixedTouchesAndErase) {
  auto p = Make(PolicyKind::kLru);
  InsertAll(*p, {1, 2, 3, 4, 5});  // ticks 1..5
  p->Touch(3);                     // 3: la 6
  p->Touch(1);                     // 1: la 7
  p->Touch(3);                     // 3: la 8
  p->Erase(2);
  EXPECT_EQ(p->size(), 4u);
  EXPECT_EQ(DrainIds(*p), (Ids{4, 5, 1, 3}));
}

TEST(LruPolicyTest, InterleavedInsertTouchEvict) {
  auto p = Make(PolicyKind::kLru);
  InsertAll(*p, {1, 2});  // ticks 1, 2
  ASSERT_EQ(p->Evict()->id, 1u);
  p->Insert(3);  // tick 3
  p->Touch(2);   // tick 4
  ASSERT_EQ(p->Evict()->id, 3u);
  p->Insert(4);  // tick 5
  EXPECT_EQ(DrainIds(*p), (Ids{2, 4}));
}

TEST(LruPolicyTest, RepeatedTouchOfSameIdKeepsItLast) {
  auto p = Make(PolicyKind::kLru);
  InsertAll(*p, {10, 20, 30});
  for (int i = 0; i < 5; ++i) p->Touch(10);
  p->Touch(20);  // 20 is now most recent
  EXPECT_EQ(DrainIds(*p), (Ids{30, 10, 20}));
}

// ---------------------------------------------------------------- LFU

TEST(LfuPolicyTest, KindIsLfu) {
  EXPECT_EQ(Make(PolicyKind::kLfu)->kind(), PolicyKind::kLfu);
}

TEST(LfuPolicyTest, FrequenciesThreeOneOneTiesByRecency) {
  auto p = Make(PolicyKind::kLfu);
  InsertAll(*p, {1, 2, 3});  // f=1 each, la 1, 2, 3
  p->Touch(1);               // 1: f2 la4
  p->Touch(1);               // 1: f3 la5
  // Frequencies 3, 1, 1: 2 and 3 tie at f=1, 2 is less recent.
  std::vector<PolicyRecord> want = {
      {2, 1, 2, 2},
      {3, 1, 3, 3},
      {1, 3, 5, 1},
  };
  EXPECT_EQ(DrainRecords(*p), want);
}

TEST(LfuPolicyTest, TiesAmongEqualFrequencyGoLeastRecentFirst) {
  auto p = Make(PolicyKind::kLfu);
  InsertAll(*p, {1, 2, 3});  // ticks 1, 2, 3
  p->Touch(2);               // 2: f2 la4
  p->Touch(1);               // 1: f2 la5
  p->Touch(3);               // 3: f2 la6
  p->Touch(3);               // 3: f3 la7
  EXPECT_EQ(DrainIds(*p), (Ids{2, 1, 3}));
}

TEST(LfuPolicyTest, DiffersFromLru) {
  // Same trace on LFU and LRU; LFU protects the frequently hit entry.
  for (PolicyKind kind : {PolicyKind::kLfu, PolicyKind::kLru}) {
    auto p = Make(kind);
    InsertAll(*p, {1, 2, 3});  // ticks 1, 2, 3
    p->Touch(1);               // 1: f2 la4
    p->Touch(1);               // 1: f3 la5
    p->Touch(2);               // 2: f2 la6
    p->Touch(3);               // 3: f2 la7
    if (kind == PolicyKind::kLfu) {
      EXPECT_EQ(DrainIds(*p), (Ids{2, 3, 1}));
    } else {
      EXPECT_EQ(DrainIds(*p), (Ids{1, 2, 3}));
    }
  }
}

TEST(LfuPolicyTest, NewcomerLeavesBeforeFrequentOldEntry) {
  auto p = Make(PolicyKind::kLfu);
  p->Insert(1);                           // tick 1
  for (int i = 0; i < 3; ++i) p->Touch(1);  // f4, la 4
  p->Insert(2);                           // f1 la5
  ASSERT_EQ(p->Evict()->id, 2u);
  p->Insert(3);  // f1 la6
  p->Touch(3);   // f2 la7
  p->Insert(4);  // f1 la8
  EXPECT_EQ(DrainIds(*p), (Ids{4, 3, 1}));
}

TEST(LfuPolicyTest, EraseRemovesFromOrder) {
  auto p = Make(PolicyKind::kLfu);
  InsertAll(*p, {1, 2, 3, 4});  // ticks 1..4
  p->Touch(4);                  // 4: f2 la5
  p->Erase(1);
  p->Touch(2);  // 2: f2 la6
  // f=1: 3 (la3); f=2: 4 (la5), 2 (la6)
  EXPECT_EQ(DrainIds(*p), (Ids{3, 4, 2}));
}

// ---------------------------------------------------------------- FIFO

TEST(FifoPolicyTest, KindIsFifo) {
  EXPECT_EQ(Make(PolicyKind::kFifo)->kind(), PolicyKind::kFifo);
}

TEST(FifoPolicyTest, TouchesDoNotChangeOrder) {
  auto p = Make(PolicyKind::kFifo);
  InsertAll(*p, {1, 2, 3});
  p->Touch(1);
  p->Touch(1);
  p->Touch(3);
  p->Touch(2);
  p->Touch(1);
  EXPECT_EQ(DrainIds(*p), (Ids{1, 2, 3}));
}

TEST(FifoPolicyTest, InsertionOrderWithEraseAndInterleavedInserts) {
  auto p = Make(PolicyKind::kFifo);
  InsertAll(*p, {5, 4, 3});
  p->Touch(5);
  p->Erase(4);
  ASSERT_EQ(p->Evict()->id, 5u);
  p->Insert(9);
  p->Touch(3);
  p->Insert(1);
  EXPECT_EQ(DrainIds(*p), (Ids{3, 9, 1}));
}

TEST(FifoPolicyTest, InsertionTickIsKept) {
  auto p = Make(PolicyKind::kFifo);
  InsertAll(*p, {7, 8});  // ticks 1, 2
  p->Touch(7);
  auto r = p->Evict();
  ASSERT_TRUE(r.has_value());
  EXPECT_EQ(r->id, 7u);
  EXPECT_EQ(r->insertion, 1u);
  r = p->Evict();
  ASSERT_TRUE(r.has_value());
  EXPECT_EQ(r->id, 8u);
  EXPECT_EQ(r->insertion, 2u);
}

// ---------------------------------------------- Snapshot / Restore (ordered)

class OrderedPolicyTest : public ::testing::TestWithParam<PolicyKind> {};

// Applies a fixed mixed trace that exercises every ordering field.
void ApplyTrace(ReplacementPolicy& p) {
  InsertAll(p, {1, 2, 3, 4, 5, 6, 7, 8});
  p.Touch(3);
  p.Touch(1);
  p.Touch(3);
  p.Touch(8);
  p.Erase(5);
  p.Touch(6);
  p.Touch(6);
  p.Touch(6);
  p.Insert(9);
  p.Touch(2);
  p.Insert(10);
}

// Operations applied after the snapshot, to both the original and the copy.
void ApplyTail(ReplacementPolicy& p) {
  p.Insert(11);
  p.Touch(4);
  p.Touch(11);
  p.Insert(12);
  p.Touch(7);
}

TEST_P(OrderedPolicyTest, SnapshotRestoreReproducesEvictionSequence) {
  auto original = Make(GetParam());
  ApplyTrace(*original);
  std::vector<PolicyRecord> snap = original->Snapshot();
  ASSERT_EQ(snap.size(), original->size());

  auto copy = Make(GetParam());
  for (const PolicyRecord& r : snap) copy->Restore(r);
  EXPECT_EQ(copy->size(), original->size());

  // Later inserts and hits must also line up: the restored tick counter
  // must continue from where the original's was.
  ApplyTail(*original);
  ApplyTail(*copy);
  std::vector<PolicyRecord> a = DrainRecords(*original);
  std::vector<PolicyRecord> b = DrainRecords(*copy);
  EXPECT_EQ(a.size(), 11u);
  EXPECT_EQ(a, b);
}

TEST_P(OrderedPolicyTest, RestoreOrderDoesNotMatter) {
  auto original = Make(GetParam());
  ApplyTrace(*original);
  std::vector<PolicyRecord> snap = original->Snapshot();
  std::mt19937 gen(12345);
  std::shuffle(snap.begin(), snap.end(), gen);
  auto copy = Make(GetParam());
  for (const PolicyRecord& r : snap) copy->Restore(r);
  std::reverse(snap.begin(), snap.end());
  auto copy2 = Make(GetParam());
  for (const PolicyRecord& r : snap) copy2->Restore(r);
  std::vector<PolicyRecord> a = DrainRecords(*original);
  EXPECT_EQ(a, DrainRecords(*copy));
  EXPECT_EQ(a, DrainRecords(*copy2));
}

TEST_P(OrderedPolicyTest, SnapshotHoldsEveryTrackedRecord) {
  auto p = Make(GetParam());
  ApplyTrace(*p);
  std::vector<PolicyRecord> snap = p->Snapshot();
  std::set<EntryId> ids;
  for (const PolicyRecord& r : snap) ids.insert(r.id);
  EXPECT_EQ(ids, (std::set<EntryId>{1, 2, 3, 4, 6, 7, 8, 9, 10}));
  // The snapshot is the same metadata Evict hands out.
  std::vector<PolicyRecord> drained = DrainRecords(*p);
  auto by_id = [](const PolicyRecord& x, const PolicyRecord& y) {
    return x.id < y.id;
  };
  std::sort(snap.begin(), snap.end(), by_id);
  std::sort(drained.begin(), drained.end(), by_id);
  EXPECT_EQ(snap, drained);
}

TEST_P(OrderedPolicyTest, RestoreOfEvictedRecordPutsItBackInPlace) {
  auto reference = Make(GetParam());
  ApplyTrace(*reference);
  const std::vector<PolicyRecord> want = DrainRecords(*reference);

  auto p = Make(GetParam());
  ApplyTrace(*p);
  // Undo an Evict (as a failed transaction would) at every position.
  std::vector<PolicyRecord> got;
  while (true) {
    std::optional<PolicyRecord> v = p->Evict();
    if (!v) break;
    const size_t before = p->size();
    EXPECT_FALSE(p->Contains(v->id));
    p->Restore(*v);
    EXPECT_TRUE(p->Contains(v->id));
    EXPECT_EQ(p->size(), before + 1);
    std::optional<PolicyRecord> again = p->Evict();
    ASSERT_TRUE(again.has_value());
    EXPECT_EQ(*again, *v);
    got.push_back(*again);
  }
  EXPECT_EQ(got, want);
}

TEST_P(OrderedPolicyTest, RestoreOfEvictedRecordThenMoreOpsMatchesNoEvict) {
  // Evict + Restore must leave the policy exactly as if nothing happened,
  // including for later inserts and hits.
  auto reference = Make(GetParam());
  ApplyTrace(*reference);
  ApplyTail(*reference);

  auto p = Make(GetParam());
  ApplyTrace(*p);
  std::optional<PolicyRecord> v1 = p->Evict();
  std::optional<PolicyRecord> v2 = p->Evict();
  ASSERT_TRUE(v1 && v2);
  p->Restore(*v2);
  p->Restore(*v1);
  ApplyTail(*p);
  EXPECT_EQ(DrainRecords(*p), DrainRecords(*reference));
}

INSTANTIATE_TEST_SUITE_P(
    Kinds, OrderedPolicyTest,
    ::testing::Values(PolicyKind::kLru, PolicyKind::kLfu, PolicyKind::kFifo),
    [](const ::testing::TestParamInfo<PolicyKind>& info) {
      return KindName(info.param);
    });

// ---------------------------------------------------------------- Random

TEST(RandomPolicyTest, KindIsRandom) {
  EXPECT_EQ(Make(PolicyKind::kRandom, 7)->kind(), PolicyKind::kRandom);
}

TEST(RandomPolicyTest, SameSeedSameSequence) {
  for (uint64_t seed : {0ull, 1ull, 42ull, 0xDEADBEEFull}) {
    auto a = Make(PolicyKind::kRandom, seed);
    auto b = Make(PolicyKind::kRandom, seed);
    for (EntryId id = 1; id <= 50; ++id) {
      a->Insert(id);
      b->Insert(id);
    }
    a->Erase(17);
    b->Erase(17);
    // Interleave evictions and inserts.
    std::vector<EntryId> sa, sb;
    for (int i = 0; i < 10; ++i) {
      sa.push_back(a->Evict()->id);
      sb.push_back(b->Evict()->id);
    }
    a->Insert(100);
    b->Insert(100);
    for (EntryId id : DrainIds(*a)) sa.push_back(id);
    for (EntryId id : DrainIds(*b)) sb.push_back(id);
    EXPECT_EQ(sa.size(), 50u);
    EXPECT_EQ(sa, sb) << "seed " << seed;
  }
}

TEST(RandomPolicyTest, DifferentSeedsDifferentSequences) {
  std::vector<std::vector<EntryId>> seqs;
  for (uint64_t seed : {1ull, 2ull, 3ull, 1000ull}) {
    auto p = Make(PolicyKind::kRandom, seed);
    for (EntryId id = 1; id <= 50; ++id) p->Insert(id);
    seqs.push_back(DrainIds(*p));
  }
  for (size_t i = 0; i < seqs.size(); ++i) {
    for (size_t j = i + 1; j < seqs.size(); ++j) {
      EXPECT_NE(seqs[i], seqs[j]) << i << " vs " << j;
    }
  }
}

TEST(RandomPolicyTest, NotInsertionOrder) {
  auto p = Make(PolicyKind::kRandom, 99);
  Ids in;
  for (EntryId id = 1; id <= 50; ++id) {
    p->Insert(id);
    in.push_back(id);
  }
  Ids out = DrainIds(*p);
  EXPECT_NE(out, in);
  std::reverse(in.begin(), in.end());
  EXPECT_NE(out, in);
}

TEST(RandomPolicyTest, EveryIdEvictedExactlyOnce) {
  auto p = Make(PolicyKind::kRandom, 5);
  std::multiset<EntryId> want;
  for (EntryId id = 1; id <= 200; ++id) {
    p->Insert(id * 3);
    want.insert(id * 3);
  }
  EXPECT_EQ(p->size(), 200u);
  std::multiset<EntryId> got;
  size_t remaining = 200;
  while (auto r = p->Evict()) {
    EXPECT_FALSE(p->Contains(r->id));
    --remaining;
    EXPECT_EQ(p->size(), remaining);
    got.insert(r->id);
  }
  EXPECT_EQ(got, want);
  EXPECT_EQ(p->size(), 0u);
  EXPECT_FALSE(p->Evict().has_value());
}

TEST(RandomPolicyTest, FirstVictimRoughlyUniform) {
  constexpr int kTrials = 2000;
  constexpr int kEntries = 10;
  std::vector<int> count(kEntries + 1, 0);
  for (int t = 0; t < kTrials; ++t) {
    auto p = Make(PolicyKind::kRandom, static_cast<uint64_t>(t));
    for (EntryId id = 1; id <= kEntries; ++id) p->Insert(id);
    auto r = p->Evict();
    ASSERT_TRUE(r.has_value());
    ASSERT_GE(r->id, 1u);
    ASSERT_LE(r->id, static_cast<EntryId>(kEntries));
    ++count[r->id];
  }
  for (int id = 1; id <= kEntries; ++id) {
    EXPECT_GE(count[id], 120) << "id " << id;
    EXPECT_LE(count[id], 280) << "id " << id;
  }
}

TEST(RandomPolicyTest, TouchesDoNotChangeVictims) {
  auto plain = Make(PolicyKind::kRandom, 31337);
  auto touched = Make(PolicyKind::kRandom, 31337);
  for (EntryId id = 1; id <= 30; ++id) {
    plain->Insert(id);
    touched->Insert(id);
  }
  for (EntryId id = 1; id <= 30; id += 2) {
    touched->Touch(id);
    touched->Touch(id);
  }
  EXPECT_EQ(DrainIds(*plain), DrainIds(*touched));
}

TEST(RandomPolicyTest, SizeAndContainsTrack) {
  auto p = Make(PolicyKind::kRandom, 3);
  EXPECT_EQ(p->size(), 0u);
  InsertAll(*p, {4, 8, 15, 16, 23, 42});
  EXPECT_EQ(p->size(), 6u);
  for (EntryId id : {4, 8, 15, 16, 23, 42}) EXPECT_TRUE(p->Contains(id));
  EXPECT_FALSE(p->Contains(5));
  p->Erase(15);
  EXPECT_FALSE(p->Contains(15));
  EXPECT_EQ(p->size(), 5u);
  // Erase the element in the last slot, then the first one.
  p->Erase(42);
  p->Erase(4);
  EXPECT_EQ(p->size(), 3u);
  for (EntryId id : {8, 16, 23}) EXPECT_TRUE(p->Contains(id));
  auto v = p->Evict();
  ASSERT_TRUE(v.has_value());
  EXPECT_FALSE(p->Contains(v->id));
  EXPECT_EQ(p->size(), 2u);
  p->Restore(*v);
  EXPECT_TRUE(p->Contains(v->id));
  EXPECT_EQ(p->size(), 3u);
  std::multiset<EntryId> rest;
  for (EntryId id : DrainIds(*p)) rest.insert(id);
  EXPECT_EQ(rest, (std::multiset<EntryId>{8, 16, 23}));
}

TEST(RandomPolicyTest, ErasedIdsAreNeverEvicted) {
  auto p = Make(PolicyKind::kRandom, 77);
  for (EntryId id = 1; id <= 100; ++id) p->Insert(id);
  for (EntryId id = 1; id <= 100; id += 3) p->Erase(id);
  std::set<EntryId> got;
  for (EntryId id : DrainIds(*p)) {
    EXPECT_NE(id % 3, 1u) << id;
    EXPECT_TRUE(got.insert(id).second) << "evicted twice: " << id;
  }
  EXPECT_EQ(got.size(), 66u);
}

// The victim is documented (random_policy.cc) as ids[rng.Uniform(size)]
// over a dense array with swap-remove, driven by SplitMix64(seed), so the
// sequence is specified to the bit on every machine.
TEST(RandomPolicyTest, MatchesSpecifiedSplitMix64Model) {
  for (uint64_t seed : {0ull, 9ull, 123456789ull}) {
    auto p = Make(PolicyKind::kRandom, seed);
    std::vector<EntryId> model;
    for (EntryId id = 1; id <= 40; ++id) {
      p->Insert(id);
      model.push_back(id);
    }
    SplitMix64 rng(seed);
    while (!model.empty()) {
      const size_t slot = rng.Uniform(model.size());
      const EntryId want = model[slot];
      model[slot] = model.back();
      model.pop_back();
      auto r = p->Evict();
      ASSERT_TRUE(r.has_value());
      EXPECT_EQ(r->id, want) << "seed " << seed;
    }
    EXPECT_FALSE(p->Evict().has_value());
  }
}

// ------------------------------------------------ Common invariants (all)

class AllPoliciesTest : public ::testing::TestWithParam<PolicyKind> {};

TEST_P(AllPoliciesTest, FactoryReturnsRequestedKind) {
  auto p = Make(GetParam(), 11);
  ASSERT_NE(p, nullptr);
  EXPECT_EQ(p->kind(), GetParam());
  EXPECT_EQ(p->size(), 0u);
}

TEST_P(AllPoliciesTest, EvictOnEmptyReturnsNullopt) {
  auto p = Make(GetParam(), 1);
  EXPECT_FALSE(p->Evict().has_value());
  p->Insert(1);
  EXPECT_TRUE(p->Evict().has_value());
  EXPECT_FALSE(p->Evict().has_value());
  EXPECT_FALSE(p->Evict().has_value());
  EXPECT_EQ(p->size(), 0u);
}

TEST_P(AllPoliciesTest, SizeTracksInsertEvictErase) {
  auto p = Make(GetParam(), 2);
  for (EntryId id = 1; id <= 10; ++id) {
    p->Insert(id);
    EXPECT_EQ(p->size(), id);
    EXPECT_TRUE(p->Contains(id));
  }
  p->Erase(4);
  EXPECT_EQ(p->size(), 9u);
  EXPECT_FALSE(p->Contains(4));
  p->Erase(4);  // already gone: no-op
  EXPECT_EQ(p->size(), 9u);
  auto v = p->Evict();
  ASSERT_TRUE(v.has_value());
  EXPECT_NE(v->id, 4u);
  EXPECT_FALSE(p->Contains(v->id));
  EXPECT_EQ(p->size(), 8u);
  p->Touch(v->id);  // evicted id: ignored
  EXPECT_EQ(p->size(), 8u);
  EXPECT_FALSE(p->Contains(v->id));
  // Re-inserting an erased or evicted id tracks it again.
  p->Insert(4);
  EXPECT_TRUE(p->Contains(4));
  EXPECT_EQ(p->size(), 9u);
}

TEST_P(AllPoliciesTest, UnknownIdsAreNoOps) {
  // A control policy and one that also sees Touch/Erase of unknown ids must
  // evict the same records with the same metadata.
  auto control = Make(GetParam(), 8);
  auto p = Make(GetParam(), 8);
  p->Touch(1);
  p->Erase(1);
  EXPECT_EQ(p->size(), 0u);
  EXPECT_FALSE(p->Contains(1));
  for (auto* q : {control.get(), p.get()}) InsertAll(*q, {1, 2, 3});
  p->Touch(99);
  p->Erase(98);
  p->Touch(0);
  p->Erase(0);
  EXPECT_EQ(p->size(), 3u);
  EXPECT_FALSE(p->Contains(99));
  EXPECT_FALSE(p->Contains(98));
  for (auto* q : {control.get(), p.get()}) {
    q->Touch(1);
    q->Insert(4);
  }
  p->Touch(77);
  EXPECT_EQ(DrainRecords(*p), DrainRecords(*control));
}

TEST_P(AllPoliciesTest, EvictAllReturnsEachIdOnceWithInsertMetadata) {
  auto p = Make(GetParam(), 4);
  for (EntryId id = 1; id <= 25; ++id) p->Insert(id * 10);
  std::set<EntryId> seen;
  std::set<uint64_t> insertion_ticks;
  while (auto r = p->Evict()) {
    EXPECT_TRUE(seen.insert(r->id).second) << r->id;
    EXPECT_EQ(r->frequency, 1u);
    EXPECT_EQ(r->last_access, r->insertion);
    // Inserted id*10 at tick id.
    EXPECT_EQ(r->insertion * 10, r->id);
    insertion_ticks.insert(r->insertion);
  }
  EXPECT_EQ(seen.size(), 25u);
  EXPECT_EQ(insertion_ticks.size(), 25u);
}

TEST_P(AllPoliciesTest, SnapshotMatchesTrackedIds) {
  auto p = Make(GetParam(), 6);
  InsertAll(*p, {3, 1, 4, 15, 9, 2, 6});
  p->Erase(15);
  p->Evict();
  std::vector<PolicyRecord> snap = p->Snapshot();
  EXPECT_EQ(snap.size(), p->size());
  std::set<EntryId> ids;
  for (const PolicyRecord& r : snap) {
    EXPECT_TRUE(p->Contains(r.id));
    ids.insert(r.id);
  }
  EXPECT_EQ(ids.size(), snap.size());
  EXPECT_FALSE(ids.count(15));
}

TEST_P(AllPoliciesTest, RestoreIntoFreshPolicyTracksSameIds) {
  auto p = Make(GetParam(), 10);
  InsertAll(*p, {1, 2, 3, 4, 5});
  p->Touch(2);
  std::vector<PolicyRecord> snap = p->Snapshot();
  auto q = Make(GetParam(), 10);
  for (const PolicyRecord& r : snap) q->Restore(r);
  EXPECT_EQ(q->size(), 5u);
  for (EntryId id = 1; id <= 5; ++id) EXPECT_TRUE(q->Contains(id));
  std::vector<PolicyRecord> a = p->Snapshot();
  std::vector<PolicyRecord> b = q->Snapshot();
  auto by_id = [](const PolicyRecord& x, const PolicyRecord& y) {
    return x.id < y.id;
  };
  std::sort(a.begin(), a.end(), by_id);
  std::sort(b.begin(), b.end(), by_id);
  EXPECT_EQ(a, b);
}

INSTANTIATE_TEST_SUITE_P(
    Kinds, AllPoliciesTest,
    ::testing::Values(PolicyKind::kLru, PolicyKind::kLfu, PolicyKind::kFifo,
                      PolicyKind::kRandom),
    [](const ::testing::TestParamInfo<PolicyKind>& info) {
      return KindName(info.param);
    });

}  // namespace
}  // namespace actioncache::cache
