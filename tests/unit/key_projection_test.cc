// Key projection: the specification (an independent re-implementation
// here), structural properties, the product, the fingerprint, and golden
// values that pin R across machines and builds.
#include "actioncache/engine/key_projection.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <set>
#include <thread>

#include "actioncache/common/splitmix64.h"
#include "actioncache/engine/fingerprint.h"
#include "actioncache/engine/weights_digest.h"

namespace actioncache::engine {
namespace {

// The header's specification, written plainly with std::set.
void ReferenceRow(const ProjectionParams& p, int row, std::vector<int32_t>* plus,
                  std::vector<int32_t>* minus) {
  const int64_t k = static_cast<int64_t>(std::floor(p.density * p.source_dim / 2));
  SplitMix64 rng(SplitMix64::Mix(p.seed ^ SplitMix64::Mix(row + 1)));
  std::set<int64_t> s;
  for (int64_t j = p.source_dim - 2 * k; j < p.source_dim; ++j) {
    const int64_t t = static_cast<int64_t>(rng.Uniform(j + 1));
    s.insert(s.count(t) ? j : t);
  }
  std::vector<int32_t> c(s.begin(), s.end());
  for (int64_t i = 2 * k - 1; i >= 1; --i) std::swap(c[i], c[rng.Uniform(i + 1)]);
  plus->assign(c.begin(), c.begin() + k);
  minus->assign(c.begin() + k, c.end());
  std::sort(plus->begin(), plus->end());
  std::sort(minus->begin(), minus->end());
}

std::unique_ptr<KeyProjection> Make(int64_t D, int d, double p, uint64_t seed,
                                    int threads = 1) {
  auto r = KeyProjection::Create({D, d, p, seed, threads});
  EXPECT_TRUE(r.ok()) << r.status();
  return r.ok() ? std::move(*r) : nullptr;
}

// Sum of h at `cols` (one block's, increasing) in the header's order:
// entry i into accumulator i % 4 while four remain, the rest into the
// first; (a0 + a1) + (a2 + a3).
float SpecifiedSum(const std::vector<float>& h, const std::vector<int32_t>& cols) {
  float a[4] = {0, 0, 0, 0};
  const size_t main = cols.size() & ~size_t{3};
  for (size_t i = 0; i < cols.size(); ++i) a[i < main ? i % 4 : 0] += h[cols[i]];
  return (a[0] + a[1]) + (a[2] + a[3]);
}

// The product in the header's summation order, from RowColumns alone:
// for each block of 16,384 columns, key[r] += sum(+1) - sum(-1).
std::vector<float> SpecifiedProduct(const KeyProjection& proj,
                                    const std::vector<float>& h) {
  const int64_t D = proj.params().source_dim, kBlock = 16384;
  std::vector<float> key(proj.params().key_dim, 0.0f);
  for (int r = 0; r < proj.params().key_dim; ++r) {
    std::vector<int32_t> plus, minus;
    proj.RowColumns(r, &plus, &minus);
    for (int64_t b0 = 0; b0 < D; b0 += kBlock) {
      auto in_block = [&](const std::vector<int32_t>& all) {
        std::vector<int32_t> v;
        for (int32_t c : all) if (c >= b0 && c < b0 + kBlock) v.push_back(c);
        return v;
      };
      key[r] += SpecifiedSum(h, in_block(plus)) - SpecifiedSum(h, in_block(minus));
    }
  }
  return key;
}

// FNV-1a over the float bits: pins every output bit for bit.
uint64_t BitsDigest(const std::vector<float>& v) {
  uint64_t x = 1469598103934665603ull;
  for (float f : v) {
    uint32_t u;
    std::memcpy(&u, &f, sizeof u);
    x = (x ^ u) * 1099511628211ull;
  }
  return x;
}

std::vector<float> GoldenInput(int64_t D) {
  std::vector<float> h(D);
  for (int64_t j = 0; j < D; ++j) h[j] = static_cast<float>(j % 97) / 97.0f;
  return h;
}

void ExpectSameBits(const std::vector<float>& got, const std::vector<float>& want,
                    const std::string& what) {
  ASSERT_EQ(got.size(), want.size());
  EXPECT_EQ(std::memcmp(got.data(), want.data(), got.size() * sizeof(float)), 0)
      << what;
}

TEST(KeyProjectionTest, MatchesTheSpecificationRowByRow) {
  const std::vector<std::pair<int64_t, double>> cases = {
      {2, 1.0}, {41, 0.05}, {1000, 0.05}, {16384, 0.01}, {40000, 0.05}};
  for (const auto& [D, density] : cases) {
    const ProjectionParams p{D, 20, density, 12345};
    auto proj = Make(p.source_dim, p.key_dim, p.density, p.seed);
    ASSERT_TRUE(proj);
    for (int r = 0; r < p.key_dim; ++r) {
      std::vector<int32_t> plus, minus, want_plus, want_minus;
      proj->RowColumns(r, &plus, &minus);
      ReferenceRow(p, r, &want_plus, &want_minus);
      ASSERT_EQ(plus, want_plus) << "D=" << D << " row " << r;
      ASSERT_EQ(minus, want_minus) << "D=" << D << " row " << r;
    }
  }
}

TEST(KeyProjectionTest, RowsHaveExactCountsAtDistinctColumns) {
  auto proj = Make(16384, 500, 0.01, 7);
  ASSERT_TRUE(proj);
  EXPECT_EQ(proj->entries_per_sign(), 81);  // floor(0.01 * 16384 / 2)
  EXPECT_EQ(proj->nnz(), 2 * 81 * 500);
  for (int r = 0; r < 500; ++r) {
    std::vector<int32_t> plus, minus;
    proj->RowColumns(r, &plus, &minus);
    ASSERT_EQ(plus.size(), 81u);
    ASSERT_EQ(minus.size(), 81u);
    std::set<int32_t> all(plus.begin(), plus.end());
    all.insert(minus.begin(), minus.end());
    ASSERT_EQ(all.size(), 162u) << "row " << r;
    ASSERT_GE(*all.begin(), 0);
    ASSERT_LT(*all.rbegin(), 16384);
  }
}

TEST(KeyProjectionTest, ProductEqualsDenseReference) {
  const int64_t D = 50000;  // several blocks, the last one partial
  const int d = 31;
  auto proj = Make(D, d, 0.02, 99);
  ASSERT_TRUE(proj);
  std::vector<float> h(D);
  for (int64_t j = 0; j < D; ++j) h[j] = std::sin(0.001 * j) + 0.5f * (j % 7);
  std::vector<float> k(d);
  proj->Project(h.data(), k.data());
  for (int r = 0; r < d; ++r) {
    std::vector<int32_t> plus, minus;
    proj->RowColumns(r, &plus, &minus);
    double want = 0;
    for (int32_t c : plus) want += h[c];
    for (int32_t c : minus) want -= h[c];
    EXPECT_NEAR(k[r], want, 1e-3 * (1 + std::abs(want))) << "row " << r;
  }
}

TEST(KeyProjectionTest, BatchEqualsSingle) {
  auto proj = Make(3000, 16, 0.1, 1);
  ASSERT_TRUE(proj);
  std::vector<float> h(3 * 3000);
  for (size_t j = 0; j < h.size(); ++j) h[j] = std::cos(0.37 * j);
  std::vector<float> batch(3 * 16), one(16);
  proj->ProjectBatch(h.data(), 3, batch.data());
  for (int b = 0; b < 3; ++b) {
    proj->Project(h.data() + b * 3000, one.data());
    for (int r = 0; r < 16; ++r) EXPECT_EQ(batch[b * 16 + r], one[r]);
  }
}

TEST(KeyProjectionTest, SameParametersGiveTheSameMatrix) {
  auto a = Make(20000, 50, 0.01, 5), b = Make(20000, 50, 0.01, 5),
       c = Make(20000, 50, 0.01, 6);
  std::vector<int32_t> pa, ma, pb, mb, pc, mc;
  a->RowColumns(17, &pa, &ma);
  b->RowColumns(17, &pb, &mb);
  c->RowColumns(17, &pc, &mc);
  EXPECT_EQ(pa, pb);
  EXPECT_EQ(ma, mb);
  EXPECT_NE(pa, pc);
}

// Pins R for the paper's defaults (seed 0, D = 16,384, d = 500, p = 0.01):
// any change to the PRNG, the sampling or the layout breaks these.
TEST(KeyProjectionTest, GoldenValues) {
  auto proj = Make(16384, 500, 0.01, 0);
  ASSERT_TRUE(proj);
  std::vector<int32_t> plus, minus;
  proj->RowColumns(0, &plus, &minus);
  EXPECT_EQ(std::vector<int32_t>(plus.begin(), plus.begin() + 5),
            (std::vector<int32_t>{523, 644, 860, 886, 928}));
  EXPECT_EQ(std::vector<int32_t>(minus.begin(), minus.begin() + 5),
            (std::vector<int32_t>{94, 100, 539, 1088, 1355}));
  proj->RowColumns(499, &plus, &minus);
  EXPECT_EQ(std::vector<int32_t>(plus.begin(), plus.begin() + 5),
            (std::vector<int32_t>{52, 419, 522, 1269, 1334}));
  std::vector<float> h(16384), k(500);
  for (int j = 0; j < 16384; ++j) h[j] = static_cast<float>(j % 97) / 97.0f;
  proj->Project(h.data(), k.data());
  EXPECT_NEAR(k[0], 0.381447, 1e-3);
  EXPECT_NEAR(k[1], 3.515465, 1e-3);
  EXPECT_NEAR(k[499], 3.742268, 1e-3);
}

// Every output bit at the paper's defaults, at D = 16,384 and at pi0.5's
// D = 1,982,464, for 1 and 2 threads: the summation order is pinned too.
TEST(KeyProjectionTest, GoldenOutputsAreBitExact) {
  struct Golden {
    int64_t D;
    float k0, k1, k499;
    uint64_t digest;
  };
  const Golden goldens[] = {
      {16384, 0x1.869ap-2f, 0x1.c1facp+1f, 0x1.df02ap+1f, 0x76bdd284c1150091ull},
      {1982464, -0x1.acdd3p+2f, 0x1.17ab8ep+6f, -0x1.54f2bcp+5f,
       0xd03049af1568c1abull}};
  for (const Golden& g : goldens) {
    const std::vector<float> h = GoldenInput(g.D);
    for (int threads : {1, 2}) {
      auto proj = Make(g.D, 500, 0.01, 0, threads);
      ASSERT_TRUE(proj);
      std::vector<float> k(500);
      proj->Project(h.data(), k.data());
      EXPECT_EQ(k[0], g.k0) << "D=" << g.D << " threads " << threads;
      EXPECT_EQ(k[1], g.k1) << "D=" << g.D << " threads " << threads;
      EXPECT_EQ(k[499], g.k499) << "D=" << g.D << " threads " << threads;
      EXPECT_EQ(BitsDigest(k), g.digest) << "D=" << g.D << " threads " << threads;
      EXPECT_EQ(proj->threads_used(), g.D == 16384 ? 1 : threads);
      if (threads == 1) {
        ExpectSameBits(k, SpecifiedProduct(*proj, h), "D=" + std::to_string(g.D));
      }
    }
  }
}

// Dense enough that threads are used (k = 4,100, d = 131: nnz just above
// kParallelNnz, and a last range of 3 rows); D around the 16,384-column
// blocks.
TEST(KeyProjectionTest, EveryThreadCountGivesTheSpecifiedBits) {
  for (int64_t D : {16383, 16384, 16385, 32768, 32769, 50000}) {
    std::vector<float> h(D);
    for (int64_t j = 0; j < D; ++j) h[j] = std::sin(0.37 * j) * (1 + j % 13);
    const int d = 131;
    const double p = 8200.5 / D;
    std::vector<float> want;
    for (int threads : {1, 2, 7}) {
      auto proj = Make(D, d, p, 3, threads);
      ASSERT_TRUE(proj);
      ASSERT_GE(proj->nnz(), KeyProjection::kParallelNnz) << "D=" << D;
      EXPECT_EQ(proj->threads_used(), threads);
      if (threads == 1) want = SpecifiedProduct(*proj, h);
      std::vector<float> k(d);
      proj->Project(h.data(), k.data());
      ExpectSameBits(k, want, "D=" + std::to_string(D) + " threads " +
                                  std::to_string(threads));
    }
  }
}

TEST(KeyProjectionTest, SmallProjectionsRunOnTheCallersThread) {
  auto small = Make(16384, 500, 0.01, 0, 2);
  ASSERT_TRUE(small);
  EXPECT_LT(small->nnz(), KeyProjection::kParallelNnz);
  EXPECT_EQ(small->threads_used(), 1);
  auto few_rows = Make(400000, 40, 0.1, 0, 8);  // one thread per 16 rows
  ASSERT_TRUE(few_rows);
  EXPECT_GE(few_rows->nnz(), KeyProjection::kParallelNnz);
  EXPECT_EQ(few_rows->threads_used(), 3);
}

TEST(KeyProjectionTest, ConcurrentCallsGiveTheSameKeys) {
  const int64_t D = 70000;
  const int d = 100, inputs = 4;
  auto proj = Make(D, d, 0.2, 11, 2);
  ASSERT_TRUE(proj);
  ASSERT_EQ(proj->threads_used(), 2);
  std::vector<std::vector<float>> h(inputs, std::vector<float>(D));
  std::vector<std::vector<float>> want(inputs, std::vector<float>(d));
  for (int i = 0; i < inputs; ++i) {
    for (int64_t j = 0; j < D; ++j) h[i][j] = std::cos(0.01 * j * (i + 1));
    proj->Project(h[i].data(), want[i].data());
  }
  std::vector<int> mismatches(6, 0);
  std::vector<std::thread> callers;
  for (int t = 0; t < 6; ++t) {
    callers.emplace_back([&, t] {
      std::vector<float> k(d);
      for (int n = 0; n < 30; ++n) {
        const int i = (t + n) % inputs;
        proj->Project(h[i].data(), k.data());
        if (std::memcmp(k.data(), want[i].data(), d * sizeof(float)) != 0) {
          ++mismatches[t];
        }
      }
    });
  }
  for (std::thread& c : callers) c.join();
  for (int t = 0; t < 6; ++t) EXPECT_EQ(mismatches[t], 0) << "caller " << t;
}

TEST(KeyProjectionTest, RejectsBadParameters) {
  EXPECT_FALSE(KeyProjection::Create({1, 10, 0.5, 0}).ok());
  EXPECT_FALSE(KeyProjection::Create({1000, 0, 0.01, 0}).ok());
  EXPECT_FALSE(KeyProjection::Create({1000, 10, 0.0, 0}).ok());
  EXPECT_FALSE(KeyProjection::Create({1000, 10, 1.5, 0}).ok());
  EXPECT_FALSE(KeyProjection::Create({100, 10, 0.01, 0}).ok());  // k = 0
  EXPECT_FALSE(KeyProjection::Create({1000, 10, 0.5, 0, 0}).ok());
  EXPECT_FALSE(KeyProjection::Create({1000, 10, 0.5, 0, 257}).ok());
}

TEST(FingerprintTest, DependsOnEveryFieldAndIsStable) {
  KeySpace a{"pi05", "key_source", {1982464, 500, 0.01, 0}};
  const std::string fa = KeySpaceFingerprint(a);
  EXPECT_EQ(fa.size(), 32u);
  EXPECT_EQ(fa, KeySpaceFingerprint(a));
  EXPECT_EQ(fa, "f6504eb91b7b23e1c1a22ff9def1a17c");
  std::vector<KeySpace> others(7, a);
  others[0].model_name = "gr00t";
  others[1].key_source = "vlm_inputs";
  others[2].projection.source_dim = 16384;
  others[3].projection.key_dim = 256;
  others[4].projection.density = 0.02;
  others[5].projection.seed = 1;
  others[6].weights_digest = "0a";
  for (const KeySpace& o : others) EXPECT_NE(KeySpaceFingerprint(o), fa);
}

TEST(WeightsDigestTest, IsSha256OfEachTensorsHeaderAndBytes) {
  EXPECT_EQ(WeightsDigest().Finish(),  // nothing added: SHA-256 of ""
            "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855");
  const float w[2] = {1.0f, 2.0f};
  const absl::string_view bytes(reinterpret_cast<const char*>(w), sizeof w);
  auto digest = [&](absl::string_view name, absl::string_view data) {
    WeightsDigest d;
    d.Add(name, "Float", {2}, data);
    return d.Finish();
  };
  const std::string base = digest("head.weight", bytes);
  EXPECT_EQ(base, digest("head.weight", bytes));
  EXPECT_NE(base, digest("head.bias", bytes));
  const float changed[2] = {1.0f, 2.0000002f};
  EXPECT_NE(base, digest("head.weight",
                         absl::string_view(reinterpret_cast<const char*>(changed),
                                           sizeof changed)));
}

}  // namespace
}  // namespace actioncache::engine
