// Tests of FlatIndex's int8 pre-scan (and of its fp16 fallback): every
// answer (entry, slot and similarity, bit for bit) must be the plain fp32
// scan's, through the FlatIndex interface, on random keys, adversarial
// near-ties, duplicates, removal and overwrite of slots, and batches.
#include <cmath>
#include <cstdint>
#include <optional>
#include <random>
#include <vector>

#include "actioncache/cache/flat_index.h"
#include "gtest/gtest.h"

namespace actioncache::cache {
namespace {

using PreScan = FlatIndex::PreScan;
constexpr int64_t kValue = 3;

std::vector<float> RandomUnit(std::mt19937& gen, int dim) {
  std::normal_distribution<float> normal(0.0f, 1.0f);
  std::vector<float> v(dim);
  for (;;) {
    for (float& x : v) x = normal(gen);
    if (NormalizeL2(v.data(), v.size())) return v;
  }
}

// `base` moved by `eps` along a random direction, renormalised.
std::vector<float> Near(std::mt19937& gen, const std::vector<float>& base,
                        float eps) {
  std::vector<float> v = RandomUnit(gen, base.size());
  for (size_t j = 0; j < v.size(); ++j) v[j] = base[j] + eps * v[j];
  NormalizeL2(v.data(), v.size());
  return v;
}

// The index under test and the plain fp32 scan, fed the same operations.
class Twin {
 public:
  explicit Twin(int dim, PreScan prescan = PreScan::kInt8)
      : dim_(dim), want_(prescan), ref_(dim, kValue, PreScan::kNone),
        int8_(dim, kValue, prescan) {}

  bool Supported() const { return int8_.prescan() == want_; }

  void Add(EntryId id, const std::vector<float>& key) {
    const float value[kValue] = {static_cast<float>(id), 1, 2};
    ref_.Add(id, key.data(), value);
    int8_.Add(id, key.data(), value);
  }
  void Remove(EntryId id) {
    ASSERT_EQ(ref_.Remove(id), int8_.Remove(id));
  }

  void ExpectSame(const std::vector<float>& query) const {
    Expect(ref_.TopOne(query.data()), int8_.TopOne(query.data()));
  }
  // A batch of queries (n x dim) against single fp32 lookups.
  void ExpectSameBatch(const std::vector<float>& queries) const {
    const size_t n = queries.size() / dim_;
    const auto got = int8_.TopOneBatch(queries.data(), n);
    ASSERT_EQ(got.size(), n);
    for (size_t i = 0; i < n; ++i) {
      Expect(ref_.TopOne(&queries[i * dim_]), got[i]);
    }
  }
  size_t size() const { return int8_.size(); }

 private:
  static void Expect(const std::optional<FlatIndex::Match>& want,
                     const std::optional<FlatIndex::Match>& got) {
    ASSERT_EQ(want.has_value(), got.has_value());
    if (!want) return;
    EXPECT_EQ(got->id, want->id);
    EXPECT_EQ(got->slot, want->slot);
    // Bit-identical: the same T_hit decision at any threshold.
    EXPECT_EQ(got->similarity, want->similarity);
  }

  const int dim_;
  const PreScan want_;
  FlatIndex ref_;
  FlatIndex int8_;
};

#define SKIP_UNLESS_SUPPORTED(twin) \
  if (!(twin).Supported()) GTEST_SKIP() << "no such pre-scan on this CPU"

struct Shape {
  int dim;
  int rows;
};

class Int8ScanRandomTest : public ::testing::TestWithParam<Shape> {};

TEST_P(Int8ScanRandomTest, RandomKeysGiveTheFp32Answer) {
  const Shape shape = GetParam();
  std::mt19937 gen(shape.dim * 7919 + shape.rows);
  Twin twin(shape.dim);
  SKIP_UNLESS_SUPPORTED(twin);
  std::vector<std::vector<float>> keys;
  for (int i = 0; i < shape.rows; ++i) {
    keys.push_back(RandomUnit(gen, shape.dim));
    twin.Add(100 + i, keys.back());
  }
  for (int i = 0; i < 40; ++i) {
    twin.ExpectSame(RandomUnit(gen, shape.dim));                // miss
    twin.ExpectSame(Near(gen, keys[gen() % keys.size()], 0.05f));  // hit
    twin.ExpectSame(keys[gen() % keys.size()]);                // exact key
  }
}

TEST_P(Int8ScanRandomTest, BatchesGiveTheFp32Answers) {
  const Shape shape = GetParam();
  std::mt19937 gen(shape.dim * 31 + shape.rows);
  Twin twin(shape.dim);
  SKIP_UNLESS_SUPPORTED(twin);
  std::vector<std::vector<float>> keys;
  for (int i = 0; i < shape.rows; ++i) {
    keys.push_back(RandomUnit(gen, shape.dim));
    twin.Add(i, keys.back());
  }
  for (int n = 1; n <= 9; ++n) {
    std::vector<float> queries;
    for (int i = 0; i < n; ++i) {
      const auto q = i % 2 ? RandomUnit(gen, shape.dim)
                           : Near(gen, keys[gen() % keys.size()], 0.02f);
      queries.insert(queries.end(), q.begin(), q.end());
    }
    twin.ExpectSameBatch(queries);
  }
}

// Tails of every width: d % 64, rows % 4 and rows around the 1,024-row
// chunks of the scan.
INSTANTIATE_TEST_SUITE_P(
    Shapes, Int8ScanRandomTest,
    ::testing::Values(Shape{1, 5}, Shape{3, 9}, Shape{63, 17}, Shape{64, 4},
                      Shape{65, 31}, Shape{500, 1}, Shape{500, 3},
                      Shape{500, 1023}, Shape{500, 1025}, Shape{128, 2049},
                      Shape{500, 3000}));

// Keys within 1e-7..1e-3 of each other and of the query: their true
// scores differ far less than the int8 error bound, so the answer rests
// entirely on the bounds and the fp32 rescore.
TEST(Int8ScanTest, AdversarialNearTiesGiveTheFp32Answer) {
  std::mt19937 gen(5);
  constexpr int kDim = 500;
  Twin twin(kDim);
  SKIP_UNLESS_SUPPORTED(twin);
  const std::vector<float> base = RandomUnit(gen, kDim);
  for (int i = 0; i < 300; ++i) twin.Add(i, RandomUnit(gen, kDim));
  EntryId id = 1000;
  for (float eps : {1e-3f, 3e-4f, 1e-4f, 3e-5f, 1e-5f, 1e-6f, 1e-7f}) {
    for (int i = 0; i < 8; ++i) twin.Add(id++, Near(gen, base, eps));
  }
  twin.ExpectSame(base);
  for (float eps : {1e-3f, 1e-5f, 1e-7f}) {
    for (int i = 0; i < 20; ++i) twin.ExpectSame(Near(gen, base, eps));
  }
}

// Keys whose elements sit on int8 rounding boundaries (code + 1/2), where
// the quantisation error of each key is largest.
TEST(Int8ScanTest, KeysOnRoundingBoundariesGiveTheFp32Answer) {
  std::mt19937 gen(6);
  constexpr int kDim = 500;
  Twin twin(kDim);
  SKIP_UNLESS_SUPPORTED(twin);
  std::uniform_int_distribution<int> code(-126, 125);
  std::vector<std::vector<float>> keys;
  for (int i = 0; i < 400; ++i) {
    std::vector<float> k(kDim);
    for (float& x : k) x = static_cast<float>(code(gen)) + 0.5f;
    k[gen() % kDim] = 127.0f;
    ASSERT_TRUE(NormalizeL2(k.data(), k.size()));
    keys.push_back(k);
    twin.Add(i, k);
  }
  for (int i = 0; i < 60; ++i) {
    twin.ExpectSame(Near(gen, keys[gen() % keys.size()], 1e-3f));
    twin.ExpectSame(RandomUnit(gen, kDim));
  }
}

TEST(Int8ScanTest, DuplicatesGoToTheLowestSlotLikeFp32) {
  std::mt19937 gen(7);
  constexpr int kDim = 500;
  Twin twin(kDim);
  SKIP_UNLESS_SUPPORTED(twin);
  const std::vector<float> dup = RandomUnit(gen, kDim);
  for (int i = 0; i < 200; ++i) {
    twin.Add(i, i % 3 == 0 ? dup : RandomUnit(gen, kDim));
  }
  twin.ExpectSame(dup);
  for (int i = 0; i < 20; ++i) twin.ExpectSame(Near(gen, dup, 1e-4f));
  std::vector<float> batch;
  for (int i = 0; i < 5; ++i) batch.insert(batch.end(), dup.begin(), dup.end());
  twin.ExpectSameBatch(batch);
}

// Removal moves the last slot into the hole, and re-adding an id gives it
// a new key: the int8 copy must follow both.
TEST(Int8ScanTest, RemovalAndOverwriteKeepTheFp32Answer) {
  std::mt19937 gen(8);
  constexpr int kDim = 500;
  Twin twin(kDim);
  SKIP_UNLESS_SUPPORTED(twin);
  std::vector<std::vector<float>> keys(600);
  std::vector<bool> present(keys.size(), false);
  for (int step = 0; step < 3000; ++step) {
    const size_t id = gen() % keys.size();
    if (present[id] && gen() % 2) {
      twin.Remove(id);
      present[id] = false;
    } else if (!present[id]) {
      keys[id] = RandomUnit(gen, kDim);  // overwrite: a new key for the id
      twin.Add(id, keys[id]);
      present[id] = true;
    }
    if (step % 50 != 0 || twin.size() == 0) continue;
    twin.ExpectSame(RandomUnit(gen, kDim));
    if (present[id]) twin.ExpectSame(Near(gen, keys[id], 1e-3f));
  }
  for (size_t id = 0; id < keys.size(); ++id) {
    if (present[id]) twin.Remove(id);
  }
  EXPECT_EQ(twin.size(), 0u);
  twin.ExpectSame(RandomUnit(gen, kDim));  // empty: both nullopt
}

// The fp16 pre-scan, what CPUs without VNNI use, under the same churn.
TEST(Int8ScanTest, HalfPreScanFallbackGivesTheFp32Answer) {
  std::mt19937 gen(10);
  constexpr int kDim = 500;
  Twin twin(kDim, PreScan::kHalf);
  SKIP_UNLESS_SUPPORTED(twin);
  std::vector<std::vector<float>> keys;
  for (int i = 0; i < 700; ++i) {
    keys.push_back(i % 5 == 0 && i > 0 ? keys[i - 1] : RandomUnit(gen, kDim));
    twin.Add(i, keys.back());
  }
  for (int i = 0; i < 200; i += 3) twin.Remove(i);
  std::vector<float> batch;
  for (int i = 0; i < 30; ++i) {
    const float eps = i % 2 ? 1e-6f : 0.05f;
    const auto q = Near(gen, keys[gen() % keys.size()], eps);
    twin.ExpectSame(q);
    twin.ExpectSame(RandomUnit(gen, kDim));
    if (i < 6) batch.insert(batch.end(), q.begin(), q.end());
  }
  twin.ExpectSameBatch(batch);
}

// A query the caller did not normalise takes the plain fp32 scan.
TEST(Int8ScanTest, NonUnitQueryGivesTheFp32Answer) {
  std::mt19937 gen(9);
  Twin twin(64);
  SKIP_UNLESS_SUPPORTED(twin);
  for (int i = 0; i < 50; ++i) twin.Add(i, RandomUnit(gen, 64));
  std::vector<float> q = RandomUnit(gen, 64);
  for (float& x : q) x *= 3.0f;
  twin.ExpectSame(q);
  std::vector<float> two = q;
  two.insert(two.end(), q.begin(), q.end());
  twin.ExpectSameBatch(two);
}

TEST(Int8ScanTest, ReportsPreScanAndBytesPerEntry) {
  FlatIndex none(500, 300, PreScan::kNone);
  EXPECT_EQ(none.prescan(), PreScan::kNone);
  const size_t fp32 = none.BytesPerEntry();
  EXPECT_GE(fp32, 4u * (500 + 300));
  FlatIndex int8(500, 300, PreScan::kInt8);
  if (int8.prescan() != PreScan::kInt8) GTEST_SKIP() << "no AVX-512 VNNI";
  EXPECT_EQ(int8.BytesPerEntry(), fp32 + 512 + 12);
  EXPECT_EQ(FlatIndex(500, 300).prescan(), PreScan::kInt8);  // the default
}

}  // namespace
}  // namespace actioncache::cache
