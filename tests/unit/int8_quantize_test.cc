// The key and query quantisers behind the int8 pre-scan
// (cache_service/src): the eight-wide loops give the reference loops'
// codes, and their bounds hold.
#include <cmath>
#include <cstdint>
#include <random>
#include <vector>

#include "gtest/gtest.h"
#include "int8_scan.h"

namespace actioncache::cache {
namespace {

struct Coded {
  Int8Query q;
  std::vector<int8_t> codes;
};

Coded Quantize(bool reference, const std::vector<float>& v, int stride) {
  Coded c{{}, std::vector<int8_t>(2 * stride, int8_t{99})};
  const int dim = static_cast<int>(v.size());
  c.q = reference ? QuantizeQueryScalar(v.data(), dim, stride, c.codes.data())
                  : QuantizeQuery(v.data(), dim, stride, c.codes.data());
  return c;
}

// ||q - q''||, ||q - q'|| and ||q||, in long double from the codes.
void ExpectBoundsHold(const std::vector<float>& v, const Coded& c, int stride) {
  const long double t = c.q.unit;
  long double coarse2 = 0, err2 = 0, norm2 = 0;
  for (size_t j = 0; j < v.size(); ++j) {
    const long double d = c.codes[j], g = c.codes[stride + j];
    coarse2 += std::pow(v[j] - t * 256 * d, 2);
    err2 += std::pow(v[j] - t * (256 * d + g), 2);
    norm2 += static_cast<long double>(v[j]) * v[j];
  }
  EXPECT_GE(c.q.err_coarse, std::sqrt(coarse2));
  EXPECT_GE(c.q.err, std::sqrt(err2));
  EXPECT_GE(c.q.norm, std::sqrt(norm2));
  EXPECT_LE(c.q.err, c.q.err_coarse);
}

void ExpectSameAsReference(const std::vector<float>& v, int stride) {
  const Coded ref = Quantize(true, v, stride), got = Quantize(false, v, stride);
  EXPECT_EQ(got.codes, ref.codes);
  EXPECT_EQ(got.q.unit, ref.q.unit);
  EXPECT_EQ(got.q.offset_d, ref.q.offset_d);
  EXPECT_EQ(got.q.offset_g, ref.q.offset_g);
  EXPECT_NEAR(got.q.err, ref.q.err, 1e-6f * ref.q.err + 1e-12f);
  EXPECT_NEAR(got.q.err_coarse, ref.q.err_coarse, 1e-6f * ref.q.err_coarse);
  EXPECT_NEAR(got.q.norm, ref.q.norm, 1e-6f * ref.q.norm);
  ExpectBoundsHold(v, ref, stride);
  ExpectBoundsHold(v, got, stride);
}

TEST(Int8QueryTest, EightWideGivesTheReferenceCodesAtEveryLength) {
  std::mt19937 rng(7);
  std::normal_distribution<float> gauss;
  for (int dim : {1, 7, 8, 9, 15, 16, 17, 63, 64, 65, 500, 512, 1000}) {
    for (float scale : {1e-3f, 0.05f, 1.0f, 30.0f}) {
      std::vector<float> v(dim);
      for (float& x : v) x = scale * gauss(rng);
      SCOPED_TRACE(testing::Message() << "dim " << dim << " scale " << scale);
      ExpectSameAsReference(v, Int8Stride(dim));
    }
  }
}

TEST(Int8QueryTest, HalfwayValuesRoundToEvenInBoth) {
  // max|q| = 127 * 256 t exactly, so q_j = (k + 1/2) 256 t are ties.
  const float t = 1.0f / 256.0f;  // with max 127: unit = 127 / 32512
  std::vector<float> v;
  for (int k = -127; k < 127; ++k) v.push_back((k + 0.5f) * 256.0f * t);
  v.push_back(127.0f);
  ExpectSameAsReference(v, Int8Stride(static_cast<int>(v.size())));
  const Coded c = Quantize(false, v, Int8Stride(static_cast<int>(v.size())));
  EXPECT_EQ(c.codes[0], -126);  // -126.5 to even
  EXPECT_EQ(c.codes[1], -126);  // -125.5 to even
  EXPECT_EQ(c.codes[127], 0);   // 0.5 to even
}

TEST(Int8QueryTest, ZeroAndUnderflowingQueriesGiveZeroCodes) {
  for (float x : {0.0f, 1e-44f}) {
    const std::vector<float> v(20, x);
    const Coded c = Quantize(false, v, Int8Stride(20));
    EXPECT_EQ(c.q.unit, 0.0f);
    for (int8_t code : c.codes) EXPECT_EQ(code, 0);
    ExpectBoundsHold(v, c, Int8Stride(20));
  }
}

TEST(Int8QueryTest, PaddingIsZeroWhateverTheBufferHeld) {
  const std::vector<float> v(10, 0.25f);
  const int stride = Int8Stride(10);
  const Coded c = Quantize(false, v, stride);
  for (int j = 10; j < stride; ++j) {
    EXPECT_EQ(c.codes[j], 0) << j;
    EXPECT_EQ(c.codes[stride + j], 0) << j;
  }
  EXPECT_EQ(c.codes[0], 127);
}

struct CodedKey {
  Int8KeyInfo info;
  std::vector<uint8_t> codes;
};

CodedKey QuantizeK(bool reference, const std::vector<float>& k, int stride) {
  CodedKey c{{}, std::vector<uint8_t>(stride, uint8_t{7})};
  const int dim = static_cast<int>(k.size());
  c.info = reference ? QuantizeKeyScalar(k.data(), dim, stride, c.codes.data())
                     : QuantizeKey(k.data(), dim, stride, c.codes.data());
  return c;
}

// e_k >= ||k - s c|| and n_k >= ||k|| + e_k, in long double.
void ExpectKeyBoundsHold(const std::vector<float>& k, const CodedKey& c) {
  long double err2 = 0, norm2 = 0;
  for (size_t j = 0; j < k.size(); ++j) {
    const long double code = static_cast<int>(c.codes[j]) - 128;
    err2 += std::pow(k[j] - static_cast<long double>(c.info.scale) * code, 2);
    norm2 += static_cast<long double>(k[j]) * k[j];
  }
  EXPECT_GE(c.info.err, std::sqrt(err2));
  EXPECT_GE(c.info.norm, std::sqrt(norm2) + std::sqrt(err2));
}

TEST(Int8KeyTest, EightWideGivesTheReferenceCodesAtEveryLength) {
  std::mt19937 rng(11);
  std::normal_distribution<float> gauss;
  for (int dim : {1, 7, 8, 9, 15, 16, 17, 63, 64, 65, 500, 512, 1000}) {
    for (float scale : {1e-3f, 0.05f, 1.0f}) {
      std::vector<float> k(dim);
      for (float& x : k) x = scale * gauss(rng);
      SCOPED_TRACE(testing::Message() << "dim " << dim << " scale " << scale);
      const int stride = Int8Stride(dim);
      const CodedKey ref = QuantizeK(true, k, stride);
      const CodedKey got = QuantizeK(false, k, stride);
      EXPECT_EQ(got.codes, ref.codes);
      EXPECT_EQ(got.info.scale, ref.info.scale);
      EXPECT_NEAR(got.info.err, ref.info.err, 1e-6f * ref.info.err + 1e-12f);
      EXPECT_NEAR(got.info.norm, ref.info.norm, 1e-6f * ref.info.norm);
      ExpectKeyBoundsHold(k, ref);
      ExpectKeyBoundsHold(k, got);
      for (int j = dim; j < stride; ++j) EXPECT_EQ(got.codes[j], 128) << j;
    }
  }
}

TEST(Int8KeyTest, HalfwayValuesRoundToEvenAndZeroKeysCodeZero) {
  // max|k| = 127, so s = 1 and k_j = k + 1/2 are ties.
  std::vector<float> k;
  for (int c = -127; c < 127; ++c) k.push_back(c + 0.5f);
  k.push_back(127.0f);
  const int stride = Int8Stride(static_cast<int>(k.size()));
  const CodedKey got = QuantizeK(false, k, stride);
  EXPECT_EQ(got.codes, QuantizeK(true, k, stride).codes);
  EXPECT_EQ(got.codes[0], -126 + 128);  // -126.5 to even
  EXPECT_EQ(got.codes[127], 0 + 128);   // 0.5 to even
  const std::vector<float> zero(20, 0.0f);
  const CodedKey z = QuantizeK(false, zero, Int8Stride(20));
  EXPECT_EQ(z.info.scale, 0.0f);
  for (uint8_t code : z.codes) EXPECT_EQ(code, 128);
}

}  // namespace
}  // namespace actioncache::cache
