// Tests of FlatIndex (exact cosine top-1 over a dense slot array) against a
// brute-force double-precision reference, and of NormalizeL2.
#include "actioncache/cache/flat_index.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <map>
#include <optional>
#include <random>
#include <vector>

#include "gtest/gtest.h"

namespace actioncache::cache {
namespace {

constexpr double kSimTol = 1e-5;

std::vector<float> RandomUnit(std::mt19937& gen, int dim) {
  std::normal_distribution<float> normal(0.0f, 1.0f);
  std::vector<float> v(dim);
  for (;;) {
    for (float& x : v) x = normal(gen);
    if (NormalizeL2(v.data(), v.size())) return v;
  }
}

std::vector<float> RandomValue(std::mt19937& gen, int64_t n) {
  std::uniform_real_distribution<float> u(-10.0f, 10.0f);
  std::vector<float> v(n);
  for (float& x : v) x = u(gen);
  return v;
}

double Dot(const float* a, const float* b, int dim) {
  double s = 0;
  for (int i = 0; i < dim; ++i) {
    s += static_cast<double>(a[i]) * static_cast<double>(b[i]);
  }
  return s;
}

double Norm(const float* v, size_t n) {
  double s = 0;
  for (size_t i = 0; i < n; ++i) s += static_cast<double>(v[i]) * v[i];
  return std::sqrt(s);
}

// Mirror of what the index should hold: id -> (key, value).
struct Entry {
  std::vector<float> key;
  std::vector<float> value;
};
using Reference = std::map<EntryId, Entry>;

// Checks one TopOne answer against brute force over `ref`.
void ExpectMatchesReference(const FlatIndex& index, const Reference& ref,
                            const float* query,
                            const std::optional<FlatIndex::Match>& got) {
  if (ref.empty()) {
    EXPECT_FALSE(got.has_value());
    return;
  }
  ASSERT_TRUE(got.has_value());
  EntryId best_id = 0;
  double best = -std::numeric_limits<double>::infinity();
  double second = -std::numeric_limits<double>::infinity();
  for (const auto& [id, e] : ref) {
    const double s = Dot(e.key.data(), query, index.dim());
    if (s > best) {
      second = best;
      best = s;
      best_id = id;
    } else if (s > second) {
      second = s;
    }
  }
  ASSERT_TRUE(ref.count(got->id)) << "unknown id " << got->id;
  ASSERT_LT(got->slot, index.size());
  EXPECT_EQ(index.IdAt(got->slot), got->id);
  const double got_ref = Dot(ref.at(got->id).key.data(), query, index.dim());
  // The reported similarity is the returned entry's true cosine.
  EXPECT_NEAR(got->similarity, got_ref, kSimTol);
  EXPECT_NEAR(got->similarity, best, kSimTol);
  // Exact argmax unless the top two are within float rounding of each other
  // (only happens for tiny dims, e.g. d=1 where every key is +-1).
  if (best - second > 1e-4) {
    EXPECT_EQ(got->id, best_id) << "best " << best << " second " << second;
  } else {
    EXPECT_GE(got_ref, best - kSimTol);
  }
}

size_t SlotOf(const FlatIndex& index, EntryId id) {
  for (size_t s = 0; s < index.size(); ++s) {
    if (index.IdAt(s) == id) return s;
  }
  ADD_FAILURE() << "id " << id << " has no slot";
  return 0;
}

// Every id in ref has exactly one slot, with its own key and value.
void ExpectConsistent(const FlatIndex& index, const Reference& ref) {
  ASSERT_EQ(index.size(), ref.size());
  std::map<EntryId, int> seen;
  for (size_t s = 0; s < index.size(); ++s) ++seen[index.IdAt(s)];
  for (const auto& [id, e] : ref) {
    ASSERT_TRUE(index.Contains(id)) << id;
    EXPECT_EQ(seen[id], 1) << id;
    const size_t slot = SlotOf(index, id);
    const float* value = index.ValueAt(slot);
    for (int64_t i = 0; i < index.value_size(); ++i) {
      ASSERT_EQ(value[i], e.value[i]) << "id " << id << " value[" << i << "]";
    }
    const float* key = index.KeyOf(id);
    for (int i = 0; i < index.dim(); ++i) {
      ASSERT_EQ(key[i], e.key[i]) << "id " << id << " key[" << i << "]";
    }
  }
}

void AddEntry(FlatIndex& index, Reference& ref, EntryId id, std::mt19937& gen) {
  Entry e{RandomUnit(gen, index.dim()), RandomValue(gen, index.value_size())};
  index.Add(id, e.key.data(), e.value.data());
  ref[id] = std::move(e);
}

// ------------------------------------------------------------- basics

TEST(FlatIndexTest, EmptyIndexReturnsNullopt) {
  FlatIndex index(17, 3);
  EXPECT_EQ(index.size(), 0u);
  EXPECT_EQ(index.dim(), 17);
  EXPECT_EQ(index.value_size(), 3);
  std::mt19937 gen(1);
  std::vector<float> q = RandomUnit(gen, 17);
  EXPECT_FALSE(index.TopOne(q.data()).has_value());
  std::vector<float> qs;
  for (int i = 0; i < 3; ++i) {
    std::vector<float> x = RandomUnit(gen, 17);
    qs.insert(qs.end(), x.begin(), x.end());
  }
  auto batch = index.TopOneBatch(qs.data(), 3);
  ASSERT_EQ(batch.size(), 3u);
  for (const auto& m : batch) EXPECT_FALSE(m.has_value());
  EXPECT_TRUE(index.TopOneBatch(qs.data(), 0).empty());
  EXPECT_FALSE(index.Contains(1));
  EXPECT_FALSE(index.Remove(1));
}

TEST(FlatIndexTest, EmptyAgainAfterRemovingEverything) {
  FlatIndex index(8, 2);
  std::mt19937 gen(2);
  Reference ref;
  for (EntryId id = 1; id <= 5; ++id) AddEntry(index, ref, id, gen);
  for (EntryId id : {3, 1, 5, 2, 4}) EXPECT_TRUE(index.Remove(id));
  EXPECT_EQ(index.size(), 0u);
  std::vector<float> q = RandomUnit(gen, 8);
  EXPECT_FALSE(index.TopOne(q.data()).has_value());
  auto batch = index.TopOneBatch(q.data(), 1);
  ASSERT_EQ(batch.size(), 1u);
  EXPECT_FALSE(batch[0].has_value());
}

TEST(FlatIndexTest, AddStoresKeyValueAndSlots) {
  FlatIndex index(5, 4);
  std::mt19937 gen(3);
  Reference ref;
  for (EntryId id : {10, 20, 30}) AddEntry(index, ref, id, gen);
  EXPECT_EQ(index.size(), 3u);
  // Slots are assigned densely in insertion order.
  EXPECT_EQ(index.IdAt(0), 10u);
  EXPECT_EQ(index.IdAt(1), 20u);
  EXPECT_EQ(index.IdAt(2), 30u);
  EXPECT_FALSE(index.Contains(40));
  ExpectConsistent(index, ref);
}

TEST(FlatIndexTest, SingleEntryAlwaysReturned) {
  FlatIndex index(500, 1);
  std::mt19937 gen(4);
  Reference ref;
  AddEntry(index, ref, 7, gen);
  for (int i = 0; i < 10; ++i) {
    std::vector<float> q = RandomUnit(gen, 500);
    auto m = index.TopOne(q.data());
    ASSERT_TRUE(m.has_value());
    EXPECT_EQ(m->id, 7u);
    EXPECT_EQ(m->slot, 0u);
    ExpectMatchesReference(index, ref, q.data(), m);
  }
}

TEST(FlatIndexTest, ExactKeyQueryFindsItselfWithSimilarityOne) {
  for (int dim : {17, 64, 500, 513}) {
    SCOPED_TRACE(dim);
    FlatIndex index(dim, 2);
    std::mt19937 gen(5 + dim);
    Reference ref;
    for (EntryId id = 1; id <= 300; ++id) AddEntry(index, ref, id, gen);
    for (EntryId id : {1, 2, 3, 4, 5, 150, 297, 298, 299, 300}) {
      auto m = index.TopOne(ref[id].key.data());
      ASSERT_TRUE(m.has_value());
      EXPECT_EQ(m->id, id);
      EXPECT_NEAR(m->similarity, 1.0, kSimTol);
    }
  }
}

TEST(FlatIndexTest, OppositeQueryGivesSimilarityMinusOne) {
  FlatIndex index(33, 1);
  std::mt19937 gen(6);
  Reference ref;
  AddEntry(index, ref, 1, gen);
  std::vector<float> q = ref[1].key;
  for (float& x : q) x = -x;
  auto m = index.TopOne(q.data());
  ASSERT_TRUE(m.has_value());
  EXPECT_EQ(m->id, 1u);
  EXPECT_NEAR(m->similarity, -1.0, kSimTol);
}

TEST(FlatIndexTest, HandPickedAxes) {
  // d=3, keys along the axes; query closest to the y axis.
  FlatIndex index(3, 1);
  const float x[3] = {1, 0, 0}, y[3] = {0, 1, 0}, z[3] = {0, 0, 1};
  const float v1 = 1, v2 = 2, v3 = 3;
  index.Add(1, x, &v1);
  index.Add(2, y, &v2);
  index.Add(3, z, &v3);
  float q[3] = {0.1f, 0.9f, -0.2f};
  ASSERT_TRUE(NormalizeL2(q, 3));
  auto m = index.TopOne(q);
  ASSERT_TRUE(m.has_value());
  EXPECT_EQ(m->id, 2u);
  EXPECT_EQ(m->slot, 1u);
  EXPECT_NEAR(m->similarity, q[1], 1e-6);
  EXPECT_EQ(*index.ValueAt(m->slot), 2.0f);
}

TEST(FlatIndexTest, ExactTiesGoToLowestSlot) {
  // Identical keys score bit-identically; the scan keeps the first (lowest)
  // row on ties (scan_kernels.h), so the answer is deterministic.
  for (int dim : {1, 3, 17, 500}) {
    SCOPED_TRACE(dim);
    FlatIndex index(dim, 1);
    std::mt19937 gen(40 + dim);
    std::vector<float> other = RandomUnit(gen, dim);
    for (float& x : other) x = -std::abs(x);  // never the best
    std::vector<float> dup = RandomUnit(gen, dim);
    for (float& x : dup) x = std::abs(x);
    const float v = 0;
    index.Add(1, other.data(), &v);
    index.Add(2, other.data(), &v);
    index.Add(3, dup.data(), &v);  // slot 2
    index.Add(4, other.data(), &v);
    index.Add(5, dup.data(), &v);  // slot 4
    index.Add(6, dup.data(), &v);  // slot 5
    std::vector<float> q = dup;
    auto m = index.TopOne(q.data());
    ASSERT_TRUE(m.has_value());
    EXPECT_EQ(m->id, 3u);
    EXPECT_EQ(m->slot, 2u);
    auto b = index.TopOneBatch(q.data(), 1);
    ASSERT_TRUE(b[0].has_value());
    EXPECT_EQ(b[0]->id, 3u);
    // After removing id 3, id 6 moves into slot 2 and wins the tie.
    ASSERT_TRUE(index.Remove(3));
    m = index.TopOne(q.data());
    ASSERT_TRUE(m.has_value());
    EXPECT_EQ(m->id, 6u);
    EXPECT_EQ(m->slot, 2u);
  }
}

// ------------------------------------------- random vs brute force

struct Shape {
  int dim;
  int entries;
};

class FlatIndexRandomTest : public ::testing::TestWithParam<Shape> {};

TEST_P(FlatIndexRandomTest, TopOneMatchesBruteForce) {
  const Shape shape = GetParam();
  FlatIndex index(shape.dim, 3);
  std::mt19937 gen(1000 + shape.dim * 7919 + shape.entries);
  Reference ref;
  index.Reserve(shape.entries);
  for (int i = 0; i < shape.entries; ++i) {
    AddEntry(index, ref, static_cast<EntryId>(i + 1) * 2, gen);
  }
  ExpectConsistent(index, ref);
  for (int q = 0; q < 25; ++q) {
    std::vector<float> query = RandomUnit(gen, shape.dim);
    ExpectMatchesReference(index, ref, query.data(), index.TopOne(query.data()));
  }
}

TEST_P(FlatIndexRandomTest, TopOneBatchEqualsTopOnePerQuery) {
  const Shape shape = GetParam();
  FlatIndex index(shape.dim, 1);
  std::mt19937 gen(2000 + shape.dim * 31 + shape.entries);
  Reference ref;
  for (int i = 0; i < shape.entries; ++i) {
    AddEntry(index, ref, static_cast<EntryId>(i + 1), gen);
  }
  for (size_t n = 1; n <= 9; ++n) {
    SCOPED_TRACE(n);
    std::vector<float> queries;
    for (size_t i = 0; i < n; ++i) {
      std::vector<float> q = RandomUnit(gen, shape.dim);
      queries.insert(queries.end(), q.begin(), q.end());
    }
    auto batch = index.TopOneBatch(queries.data(), n);
    ASSERT_EQ(batch.size(), n);
    for (size_t i = 0; i < n; ++i) {
      const float* q = queries.data() + i * shape.dim;
      auto single = index.TopOne(q);
      ASSERT_TRUE(single.has_value());
      ASSERT_TRUE(batch[i].has_value());
      EXPECT_EQ(batch[i]->id, single->id) << "query " << i;
      EXPECT_EQ(batch[i]->slot, single->slot) << "query " << i;
      EXPECT_NEAR(batch[i]->similarity, single->similarity, 1e-6);
      ExpectMatchesReference(index, ref, q, batch[i]);
    }
  }
}

TEST_P(FlatIndexRandomTest, RemoveThenSearchMatchesBruteForce) {
  const Shape shape = GetParam();
  FlatIndex index(shape.dim, 2);
  std::mt19937 gen(3000 + shape.dim * 13 + shape.entries);
  Reference ref;
  EntryId next_id = 1;
  for (int i = 0; i < shape.entries; ++i) AddEntry(index, ref, next_id++, gen);
  // Remove about a third at random, interleaved with some new adds.
  const int removals = std::max(1, shape.entries / 3);
  for (int i = 0; i < removals; ++i) {
    std::uniform_int_distribution<size_t> pick(0, ref.size() - 1);
    auto it = ref.begin();
    std::advance(it, pick(gen));
    const EntryId victim = it->first;
    ASSERT_TRUE(index.Remove(victim));
    EXPECT_FALSE(index.Contains(victim));
    EXPECT_FALSE(index.Remove(victim));
    ref.erase(it);
    if (i % 4 == 0) AddEntry(index, ref, next_id++, gen);
    if (ref.empty()) AddEntry(index, ref, next_id++, gen);
  }
  ExpectConsistent(index, ref);
  for (int q = 0; q < 20; ++q) {
    std::vector<float> query = RandomUnit(gen, shape.dim);
    ExpectMatchesReference(index, ref, query.data(), index.TopOne(query.data()));
  }
  // Batch after removals too.
  std::vector<float> queries;
  for (int i = 0; i < 5; ++i) {
    std::vector<float> x = RandomUnit(gen, shape.dim);
    queries.insert(queries.end(), x.begin(), x.end());
  }
  auto batch = index.TopOneBatch(queries.data(), 5);
  for (int i = 0; i < 5; ++i) {
    ExpectMatchesReference(index, ref, queries.data() + i * shape.dim,
                           batch[i]);
  }
}

INSTANTIATE_TEST_SUITE_P(
    Shapes, FlatIndexRandomTest,
    ::testing::Values(Shape{1, 1}, Shape{1, 50}, Shape{3, 1}, Shape{3, 2},
                      Shape{3, 7}, Shape{3, 2000}, Shape{17, 1}, Shape{17, 5},
                      Shape{17, 333}, Shape{16, 4}, Shape{15, 9},
                      Shape{500, 1}, Shape{500, 2}, Shape{500, 3},
                      Shape{500, 4}, Shape{500, 5}, Shape{500, 101},
                      Shape{500, 2000}, Shape{513, 6}, Shape{513, 1000},
                      Shape{31, 100}, Shape{32, 100}, Shape{33, 100}),
    [](const ::testing::TestParamInfo<Shape>& info) {
      return "d" + std::to_string(info.param.dim) + "_n" +
             std::to_string(info.param.entries);
    });

// ------------------------------------------------------------- Remove

TEST(FlatIndexRemoveTest, LastSlotMovesIntoHole) {
  FlatIndex index(19, 5);
  std::mt19937 gen(7);
  Reference ref;
  for (EntryId id = 1; id <= 6; ++id) AddEntry(index, ref, id, gen);
  // Slots 0..5 hold ids 1..6. Removing id 2 (slot 1) moves id 6 there.
  ASSERT_TRUE(index.Remove(2));
  ref.erase(2);
  ASSERT_EQ(index.size(), 5u);
  EXPECT_EQ(index.IdAt(0), 1u);
  EXPECT_EQ(index.IdAt(1), 6u);
  EXPECT_EQ(index.IdAt(2), 3u);
  EXPECT_EQ(index.IdAt(3), 4u);
  EXPECT_EQ(index.IdAt(4), 5u);
  for (int64_t i = 0; i < 5; ++i) {
    EXPECT_EQ(index.ValueAt(1)[i], ref[6].value[i]);
  }
  ExpectConsistent(index, ref);
  // The moved entry is found at its new slot.
  auto m = index.TopOne(ref[6].key.data());
  ASSERT_TRUE(m.has_value());
  EXPECT_EQ(m->id, 6u);
  EXPECT_EQ(m->slot, 1u);

  // Removing the entry in the last slot moves nothing.
  ASSERT_TRUE(index.Remove(5));
  ref.erase(5);
  EXPECT_EQ(index.IdAt(0), 1u);
  EXPECT_EQ(index.IdAt(1), 6u);
  EXPECT_EQ(index.IdAt(2), 3u);
  EXPECT_EQ(index.IdAt(3), 4u);
  ExpectConsistent(index, ref);

  // Removing slot 0 moves the last one (id 4) to slot 0.
  ASSERT_TRUE(index.Remove(1));
  ref.erase(1);
  EXPECT_EQ(index.IdAt(0), 4u);
  EXPECT_EQ(index.IdAt(1), 6u);
  EXPECT_EQ(index.IdAt(2), 3u);
  ExpectConsistent(index, ref);
}

TEST(FlatIndexRemoveTest, RemoveMissingReturnsFalseAndChangesNothing) {
  FlatIndex index(4, 2);
  std::mt19937 gen(8);
  Reference ref;
  for (EntryId id = 1; id <= 3; ++id) AddEntry(index, ref, id, gen);
  EXPECT_FALSE(index.Remove(0));
  EXPECT_FALSE(index.Remove(4));
  EXPECT_EQ(index.size(), 3u);
  EXPECT_EQ(index.IdAt(0), 1u);
  EXPECT_EQ(index.IdAt(1), 2u);
  EXPECT_EQ(index.IdAt(2), 3u);
  ExpectConsistent(index, ref);
}

TEST(FlatIndexRemoveTest, ReAddAfterRemove) {
  FlatIndex index(21, 3);
  std::mt19937 gen(9);
  Reference ref;
  for (EntryId id = 1; id <= 4; ++id) AddEntry(index, ref, id, gen);
  ASSERT_TRUE(index.Remove(3));
  ref.erase(3);
  AddEntry(index, ref, 3, gen);  // same id, new key and value
  EXPECT_EQ(index.IdAt(3), 3u);
  ExpectConsistent(index, ref);
  auto m = index.TopOne(ref[3].key.data());
  ASSERT_TRUE(m.has_value());
  EXPECT_EQ(m->id, 3u);
  EXPECT_NEAR(m->similarity, 1.0, kSimTol);
}

TEST(FlatIndexRemoveTest, ChurnKeepsSlotsConsistent) {
  FlatIndex index(17, 4);
  std::mt19937 gen(10);
  Reference ref;
  EntryId next_id = 1;
  std::uniform_int_distribution<int> coin(0, 2);
  for (int step = 0; step < 1500; ++step) {
    if (ref.empty() || coin(gen) != 0) {
      AddEntry(index, ref, next_id++, gen);
    } else {
      std::uniform_int_distribution<size_t> pick(0, ref.size() - 1);
      auto it = ref.begin();
      std::advance(it, pick(gen));
      ASSERT_TRUE(index.Remove(it->first));
      ref.erase(it);
    }
    if (step % 100 == 0) ExpectConsistent(index, ref);
  }
  ExpectConsistent(index, ref);
  for (int q = 0; q < 10; ++q) {
    std::vector<float> query = RandomUnit(gen, 17);
    ExpectMatchesReference(index, ref, query.data(), index.TopOne(query.data()));
  }
}

// ----------------------------------------------------------- NormalizeL2

TEST(NormalizeL2Test, RejectsZeroVectorAndLeavesItUnchanged) {
  for (size_t n : {1u, 3u, 16u, 17u, 500u}) {
    std::vector<float> v(n, 0.0f);
    EXPECT_FALSE(NormalizeL2(v.data(), n)) << n;
    for (float x : v) EXPECT_EQ(x, 0.0f);
  }
  // Negative zeros are still a zero vector.
  std::vector<float> v(5, -0.0f);
  EXPECT_FALSE(NormalizeL2(v.data(), v.size()));
}

TEST(NormalizeL2Test, RejectsNonFiniteAndLeavesItUnchanged) {
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const float inf = std::numeric_limits<float>::infinity();
  for (float bad : {nan, inf, -inf}) {
    std::vector<float> v = {1.0f, bad, 2.0f};
    EXPECT_FALSE(NormalizeL2(v.data(), v.size())) << bad;
    EXPECT_EQ(v[0], 1.0f);
    EXPECT_EQ(v[2], 2.0f);
    if (std::isnan(bad)) {
      EXPECT_TRUE(std::isnan(v[1]));
    } else {
      EXPECT_EQ(v[1], bad);
    }
  }
}

TEST(NormalizeL2Test, ReturnsUnitNormAndKeepsDirection) {
  std::mt19937 gen(11);
  std::normal_distribution<float> normal(0.0f, 5.0f);
  for (size_t n : {1u, 2u, 3u, 15u, 16u, 17u, 500u, 513u}) {
    SCOPED_TRACE(n);
    std::vector<float> v(n);
    for (float& x : v) x = normal(gen);
    const std::vector<float> orig = v;
    const double orig_norm = Norm(orig.data(), n);
    ASSERT_TRUE(NormalizeL2(v.data(), n));
    EXPECT_NEAR(Norm(v.data(), n), 1.0, 1e-6);
    for (size_t i = 0; i < n; ++i) {
      EXPECT_NEAR(v[i], orig[i] / orig_norm, 1e-6);
    }
  }
}

TEST(NormalizeL2Test, HandValues) {
  float v[2] = {3.0f, 4.0f};
  ASSERT_TRUE(NormalizeL2(v, 2));
  EXPECT_NEAR(v[0], 0.6f, 1e-7);
  EXPECT_NEAR(v[1], 0.8f, 1e-7);
  float w[1] = {-2.5f};
  ASSERT_TRUE(NormalizeL2(w, 1));
  EXPECT_FLOAT_EQ(w[0], -1.0f);
  // A vector with a single non-zero component.
  float e[4] = {0, 0, 7, 0};
  ASSERT_TRUE(NormalizeL2(e, 4));
  EXPECT_FLOAT_EQ(e[2], 1.0f);
  EXPECT_EQ(e[0], 0.0f);
}

TEST(NormalizeL2Test, AlreadyUnitStaysUnit) {
  std::mt19937 gen(12);
  std::vector<float> v = RandomUnit(gen, 100);
  const std::vector<float> before = v;
  ASSERT_TRUE(NormalizeL2(v.data(), v.size()));
  for (size_t i = 0; i < v.size(); ++i) EXPECT_NEAR(v[i], before[i], 1e-7);
}

TEST(NormalizeL2Test, VeryLargeAndVerySmallMagnitudes) {
  // Squares overflow / underflow float but not the double accumulator.
  std::vector<float> big = {3e30f, -4e30f};
  ASSERT_TRUE(NormalizeL2(big.data(), 2));
  EXPECT_NEAR(big[0], 0.6, 1e-6);
  EXPECT_NEAR(big[1], -0.8, 1e-6);
  std::vector<float> small = {3e-30f, 4e-30f};
  ASSERT_TRUE(NormalizeL2(small.data(), 2));
  EXPECT_NEAR(small[0], 0.6, 1e-6);
  EXPECT_NEAR(small[1], 0.8, 1e-6);
  std::vector<float> max = {std::numeric_limits<float>::max(),
                            std::numeric_limits<float>::max()};
  ASSERT_TRUE(NormalizeL2(max.data(), 2));
  EXPECT_NEAR(Norm(max.data(), 2), 1.0, 1e-6);
}

// StagedEntry keys may have any non-zero norm, including one below
// 1 / FLT_MAX, where a float reciprocal of the norm would overflow.
TEST(NormalizeL2Test, SubnormalVectorBecomesUnit) {
  std::vector<float> v = {1e-40f, 0.0f, -2e-40f};
  const double n0 = Norm(v.data(), v.size());
  const std::vector<float> orig = v;
  ASSERT_TRUE(NormalizeL2(v.data(), v.size()));
  for (size_t i = 0; i < v.size(); ++i) {
    EXPECT_TRUE(std::isfinite(v[i])) << i << ": " << v[i];
    EXPECT_NEAR(v[i], orig[i] / n0, 1e-5) << i;
  }
  EXPECT_NEAR(Norm(v.data(), v.size()), 1.0, 1e-5);
}

// `count` unit keys (ids 1..count) scattered by `spread` around a random
// direction `base`; returns the keys.
std::vector<std::vector<float>> AddNearDuplicates(FlatIndex& index, int count,
                                                  float spread,
                                                  std::mt19937& gen,
                                                  std::vector<float>& base) {
  std::normal_distribution<float> normal;
  base.assign(index.dim(), 0.0f);
  for (float& x : base) x = normal(gen);
  std::vector<std::vector<float>> keys;
  for (int i = 0; i < count; ++i) {
    std::vector<float> k = base;
    for (float& x : k) x += spread * normal(gen);
    EXPECT_TRUE(NormalizeL2(k.data(), k.size()));
    const float v = static_cast<float>(i);
    index.Add(i + 1, k.data(), &v);
    keys.push_back(k);
  }
  return keys;
}

// Near-duplicate keys that differ by less than fp16 resolution: the fp16
// pre-scan cannot tell them apart, so the exact fp32 rescoring must.
TEST(FlatIndexTest, NearDuplicatesStillGiveTheExactTopOne) {
  constexpr int kD = 500;
  std::mt19937 gen(99);
  std::normal_distribution<float> normal;
  FlatIndex index(kD, 1);
  std::vector<float> base;
  const std::vector<std::vector<float>> keys =
      AddNearDuplicates(index, 300, 3e-3f, gen, base);
  for (int trial = 0; trial < 50; ++trial) {
    std::vector<float> q = keys[trial * 5];
    for (float& x : q) x += 1e-3f * normal(gen);
    ASSERT_TRUE(NormalizeL2(q.data(), kD));
    size_t want = 0;
    double want_score = -2;
    for (size_t i = 0; i < keys.size(); ++i) {
      double s = 0;
      for (int j = 0; j < kD; ++j) s += double(keys[i][j]) * q[j];
      if (s > want_score) {
        want_score = s;
        want = i;
      }
    }
    auto got = index.TopOne(q.data());
    ASSERT_TRUE(got.has_value());
    // Scores closer than fp32 rounding are a genuine tie.
    double got_score = 0;
    for (int j = 0; j < kD; ++j) {
      got_score += double(keys[got->id - 1][j]) * q[j];
    }
    EXPECT_GE(got_score, want_score - 1e-6) << "trial " << trial;
    EXPECT_NEAR(got->similarity, want_score, 1e-5);
    if (want_score - got_score > 1e-6) {
      EXPECT_EQ(got->id, want + 1);
    }
  }
}

// The batched pre-scan keeps the single-query kernel's summation order,
// so among near-duplicates a batch picks exactly what single lookups do.
TEST(FlatIndexTest, BatchAmongNearDuplicatesEqualsSingleLookups) {
  constexpr int kD = 500;
  std::mt19937 gen(7);
  std::normal_distribution<float> normal;
  FlatIndex index(kD, 1);
  std::vector<float> base;
  AddNearDuplicates(index, 301, 3e-3f, gen, base);
  for (size_t n : {1, 4, 7, 8}) {
    SCOPED_TRACE(n);
    std::vector<float> queries;
    for (size_t i = 0; i < n; ++i) {
      std::vector<float> q = base;
      for (float& x : q) x += 3e-3f * normal(gen);
      ASSERT_TRUE(NormalizeL2(q.data(), kD));
      queries.insert(queries.end(), q.begin(), q.end());
    }
    auto batch = index.TopOneBatch(queries.data(), n);
    ASSERT_EQ(batch.size(), n);
    for (size_t i = 0; i < n; ++i) {
      auto single = index.TopOne(queries.data() + i * kD);
      ASSERT_TRUE(single.has_value());
      ASSERT_TRUE(batch[i].has_value());
      EXPECT_EQ(batch[i]->slot, single->slot) << "query " << i;
      EXPECT_EQ(batch[i]->similarity, single->similarity) << "query " << i;
    }
  }
}

}  // namespace
}  // namespace actioncache::cache
