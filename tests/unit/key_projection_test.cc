// Key projection: the specification (an independent re-implementation
// here), structural properties, the product, the fingerprint, and golden
// values that pin R across machines and builds.
#include "actioncache/engine/key_projection.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <set>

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

std::unique_ptr<KeyProjection> Make(int64_t D, int d, double p, uint64_t seed) {
  auto r = KeyProjection::Create({D, d, p, seed});
  EXPECT_TRUE(r.ok()) << r.status();
  return r.ok() ? std::move(*r) : nullptr;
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

TEST(KeyProjectionTest, RejectsBadParameters) {
  EXPECT_FALSE(KeyProjection::Create({1, 10, 0.5, 0}).ok());
  EXPECT_FALSE(KeyProjection::Create({1000, 0, 0.01, 0}).ok());
  EXPECT_FALSE(KeyProjection::Create({1000, 10, 0.0, 0}).ok());
  EXPECT_FALSE(KeyProjection::Create({1000, 10, 1.5, 0}).ok());
  EXPECT_FALSE(KeyProjection::Create({100, 10, 0.01, 0}).ok());  // k = 0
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
