// Flow sampler against velocity fields whose Euler solutions are known in
// closed form, for both time conventions, plus the batched schedule.
#include "actioncache/engine/flow_sampler.h"

#include <gtest/gtest.h>

#include <cmath>
#include <functional>

namespace actioncache::engine {
namespace {

// v = f(x, t) element-wise; records every call's rows.
class FieldFn final : public VelocityFn {
 public:
  explicit FieldFn(std::function<float(float, float)> f) : f_(std::move(f)) {}
  absl::Status Velocity(absl::Span<const int> rows, absl::Span<const float> x,
                        absl::Span<const float> tau,
                        absl::Span<float> v) override {
    calls.emplace_back(rows.begin(), rows.end());
    const size_t chunk = x.size() / rows.size();
    for (size_t i = 0; i < x.size(); ++i) v[i] = f_(x[i], tau[i / chunk]);
    return absl::OkStatus();
  }
  std::vector<std::vector<int>> calls;

 private:
  std::function<float(float, float)> f_;
};

SampleRequest Miss(std::vector<float> x, std::vector<int> capture = {}) {
  return SampleRequest{0, std::move(x), std::move(capture)};
}

TEST(FlowSamplerTest, GridFollowsTheConvention) {
  EXPECT_FLOAT_EQ(GridTime(TimeConvention::kNoiseAt0, 10, 0), 0.0f);
  EXPECT_FLOAT_EQ(GridTime(TimeConvention::kNoiseAt0, 10, 9), 0.9f);
  EXPECT_FLOAT_EQ(GridTime(TimeConvention::kNoiseAt1, 10, 0), 1.0f);
  EXPECT_FLOAT_EQ(GridTime(TimeConvention::kNoiseAt1, 10, 10), 0.0f);
  EXPECT_EQ(*ParseTimeConvention("noise_at_1"), TimeConvention::kNoiseAt1);
  EXPECT_FALSE(ParseTimeConvention("gr00t").ok());
}

TEST(FlowSamplerTest, ConstantFieldMovesByOneUnitOfTime) {
  FieldFn f([](float, float) { return 2.0f; });
  auto a = SampleBatch(f, TimeConvention::kNoiseAt0, 10, 2, {Miss({1, -1})});
  ASSERT_TRUE(a.ok());
  EXPECT_NEAR((*a)[0].actions[0], 3.0f, 1e-6);  // x0 + 2 * (1 - 0)
  EXPECT_EQ((*a)[0].nfe, 10);
  auto b = SampleBatch(f, TimeConvention::kNoiseAt1, 10, 2, {Miss({1, -1})});
  EXPECT_NEAR((*b)[0].actions[1], -3.0f, 1e-6);  // x0 + 2 * (0 - 1)
}

TEST(FlowSamplerTest, LinearFieldGivesTheEulerProduct) {
  FieldFn f([](float x, float) { return x; });
  for (int n : {1, 4, 10}) {
    auto r = SampleBatch(f, TimeConvention::kNoiseAt0, n, 1, {Miss({1.5f})});
    ASSERT_TRUE(r.ok());
    EXPECT_NEAR((*r)[0].actions[0], 1.5 * std::pow(1.0 + 1.0 / n, n), 1e-5);
    r = SampleBatch(f, TimeConvention::kNoiseAt1, n, 1, {Miss({1.5f})});
    EXPECT_NEAR((*r)[0].actions[0], 1.5 * std::pow(1.0 - 1.0 / n, n), 1e-5);
  }
}

TEST(FlowSamplerTest, TimeDependentFieldSeesEveryGridTime) {
  // v = t: x_N = x_0 + sum_k dt * t_k (left Riemann sum).
  FieldFn f([](float, float t) { return t; });
  auto r = SampleBatch(f, TimeConvention::kNoiseAt0, 4, 1, {Miss({0.0f})});
  EXPECT_NEAR((*r)[0].actions[0], 0.25 * (0 + 0.25 + 0.5 + 0.75), 1e-6);
  r = SampleBatch(f, TimeConvention::kNoiseAt1, 4, 1, {Miss({0.0f})});
  EXPECT_NEAR((*r)[0].actions[0], -0.25 * (1 + 0.75 + 0.5 + 0.25), 1e-6);
}

TEST(FlowSamplerTest, CaptureThenWarmStartReproducesTheFullRun) {
  FieldFn f([](float x, float t) { return std::sin(3 * x) + t * t; });
  for (auto conv : {TimeConvention::kNoiseAt0, TimeConvention::kNoiseAt1}) {
    for (int n_hit : {1, 2, 3}) {
      auto full = SampleBatch(f, conv, 10, 3, {Miss({0.3f, -1.2f, 2.0f},
                                                   {10 - n_hit})});
      ASSERT_TRUE(full.ok());
      SampleRequest hit{10 - n_hit, (*full)[0].captured[0], {}};
      auto warm = SampleBatch(f, conv, 10, 3, {hit});
      ASSERT_TRUE(warm.ok());
      EXPECT_EQ((*warm)[0].nfe, n_hit);
      EXPECT_EQ((*warm)[0].actions, (*full)[0].actions);  // bit-exact
    }
  }
}

TEST(FlowSamplerTest, ZeroStepsReturnTheCachedChunk) {
  FieldFn f([](float, float) { return 1.0f; });
  auto r = SampleBatch(f, TimeConvention::kNoiseAt0, 10, 2,
                       {SampleRequest{10, {4.0f, 5.0f}, {}}});
  ASSERT_TRUE(r.ok());
  EXPECT_EQ((*r)[0].actions, (std::vector<float>{4.0f, 5.0f}));
  EXPECT_EQ((*r)[0].nfe, 0);
  EXPECT_TRUE(f.calls.empty());
}

TEST(FlowSamplerTest, HitsShareTheFirstCallsAndLeaveEarly) {
  FieldFn f([](float x, float t) { return x * t + 1; });
  std::vector<SampleRequest> reqs = {Miss({1.0f}), SampleRequest{9, {2.0f}, {}},
                                     SampleRequest{8, {3.0f}, {}},
                                     Miss({4.0f}), SampleRequest{10, {5.0f}, {}}};
  std::vector<std::pair<size_t, size_t>> done;  // (row, calls made so far)
  auto batched = SampleBatch(f, TimeConvention::kNoiseAt0, 10, 1, reqs,
                             [&](size_t i, const SampleResult&) {
                               done.emplace_back(i, f.calls.size());
                             });
  ASSERT_TRUE(batched.ok());
  ASSERT_EQ(f.calls.size(), 10u);  // one velocity call per iteration
  EXPECT_EQ(f.calls[0], (std::vector<int>{0, 1, 2, 3}));
  EXPECT_EQ(f.calls[1], (std::vector<int>{0, 2, 3}));
  EXPECT_EQ(f.calls[2], (std::vector<int>{0, 3}));
  // N_hit = 0 is done before any call, N_hit = 1 after one, 2 after two.
  ASSERT_EQ(done.size(), 5u);
  EXPECT_EQ(done[0], std::make_pair(size_t{4}, size_t{0}));
  EXPECT_EQ(done[1], std::make_pair(size_t{1}, size_t{1}));
  EXPECT_EQ(done[2], std::make_pair(size_t{2}, size_t{2}));
  for (size_t i = 0; i < reqs.size(); ++i) {
    FieldFn alone([](float x, float t) { return x * t + 1; });
    auto single = SampleBatch(alone, TimeConvention::kNoiseAt0, 10, 1, {reqs[i]});
    EXPECT_EQ((*batched)[i].actions, (*single)[0].actions) << i;
    EXPECT_EQ((*batched)[i].nfe, 10 - reqs[i].start_step);
  }
}

TEST(FlowSamplerTest, RejectsBadRequests) {
  FieldFn f([](float, float) { return 0.0f; });
  EXPECT_FALSE(SampleBatch(f, TimeConvention::kNoiseAt0, 10, 2,
                           {SampleRequest{11, {1, 2}, {}}})
                   .ok());
  EXPECT_FALSE(
      SampleBatch(f, TimeConvention::kNoiseAt0, 10, 2, {Miss({1})}).ok());
  EXPECT_FALSE(SampleBatch(f, TimeConvention::kNoiseAt0, 10, 1,
                           {SampleRequest{5, {1}, {4}}})
                   .ok());
}

TEST(GaussianNoiseTest, SeededAndStandardNormal) {
  EXPECT_EQ(GaussianNoise(7, 100), GaussianNoise(7, 100));
  EXPECT_NE(GaussianNoise(7, 100), GaussianNoise(8, 100));
  const std::vector<float> z = GaussianNoise(1, 200000);
  double mean = 0, var = 0;
  for (float x : z) mean += x / z.size();
  for (float x : z) var += (x - mean) * (x - mean) / z.size();
  EXPECT_NEAR(mean, 0.0, 0.01);
  EXPECT_NEAR(var, 1.0, 0.01);
  EXPECT_EQ(GaussianNoise(3, 5).size(), 5u);  // odd lengths
}

// Pinned values, the same in client/python/actioncache/export.py's
// gaussian_noise (tests/python/test_export.py), so Python reproduces a
// served Predict's noise exactly.
TEST(GaussianNoiseTest, GoldenValues) {
  const std::vector<float> golden = {1.3649922609329224f, 0.14452122151851654f,
                                     -0.39652398228645325f,
                                     -0.22759631276130676f,
                                     0.0044985259883105755f};
  EXPECT_EQ(GaussianNoise(7, 5), golden);
}

}  // namespace
}  // namespace actioncache::engine
