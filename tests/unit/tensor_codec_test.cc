// The wire checks of actioncache.v1.Tensor (rpc/tensor_codec.h): every
// inconsistent tensor is INVALID_ARGUMENT before anything is copied.
#include "actioncache/rpc/tensor_codec.h"

#include <gtest/gtest.h>

#include <cstdint>
#include <string>
#include <vector>

namespace actioncache::rpc {
namespace {

v1::Tensor Make(std::vector<int64_t> shape, v1::DType dtype, std::string data) {
  v1::Tensor t;
  t.mutable_shape()->Assign(shape.begin(), shape.end());
  t.set_dtype(dtype);
  t.set_data(std::move(data));
  return t;
}

TEST(TensorCodecTest, RoundTripsFloats) {
  v1::Tensor t;
  EncodeFloat32({1.5f, -2.0f, 3.25f, 0.0f, 7.0f, 8.0f}, {2, 3}, &t);
  auto back = DecodeFloat32("x", t, std::vector<int64_t>{2, 3});
  ASSERT_TRUE(back.ok()) << back.status();
  EXPECT_EQ(*back, (std::vector<float>{1.5f, -2.0f, 3.25f, 0.0f, 7.0f, 8.0f}));
  EXPECT_EQ(*CheckTensor("x", t), 6);
}

TEST(TensorCodecTest, InconsistentTensorsAreInvalid) {
  const auto invalid = [](const v1::Tensor& t) {
    return CheckTensor("x", t).status().code() ==
               absl::StatusCode::kInvalidArgument &&
           DecodeFloat32("x", t).status().code() ==
               absl::StatusCode::kInvalidArgument;
  };
  const std::string four(16, '\0');
  EXPECT_TRUE(invalid(Make({5}, v1::DTYPE_FLOAT32, four)));   // too few bytes
  EXPECT_TRUE(invalid(Make({4}, v1::DTYPE_UNSPECIFIED, four)));
  EXPECT_TRUE(invalid(Make({0}, v1::DTYPE_FLOAT32, "")));
  EXPECT_TRUE(invalid(Make({-4}, v1::DTYPE_FLOAT32, four)));
  EXPECT_TRUE(invalid(Make({int64_t{1} << 62, 4}, v1::DTYPE_FLOAT32, four)));
  // 2^62 float32 elements "need" 2^64 bytes, which wraps to 0 in 64 bits:
  // the check must not take an empty buffer for them.
  EXPECT_TRUE(invalid(Make({int64_t{1} << 62}, v1::DTYPE_FLOAT32, "")));
  EXPECT_TRUE(invalid(Make({int64_t{1} << 61}, v1::DTYPE_FLOAT64, "")));
  EXPECT_TRUE(invalid(Make({3}, v1::DTYPE_FLOAT32, std::string(13, '\0'))));
}

TEST(TensorCodecTest, FloatDecodingNeedsFloat32AndTheShape) {
  v1::Tensor t = Make({4}, v1::DTYPE_INT32, std::string(16, '\0'));
  EXPECT_TRUE(CheckTensor("x", t).ok());
  EXPECT_EQ(DecodeFloat32("x", t).status().code(),
            absl::StatusCode::kInvalidArgument);
  v1::Tensor f;
  EncodeFloat32({1, 2, 3, 4}, {4}, &f);
  EXPECT_EQ(DecodeFloat32("x", f, std::vector<int64_t>{2, 2}).status().code(),
            absl::StatusCode::kInvalidArgument);
}

}  // namespace
}  // namespace actioncache::rpc
