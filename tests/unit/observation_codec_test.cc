// Wire observations to engine observations: raw tensors, JPEG frames and
// the errors each gets.
#include "actioncache/policy_grpc/observation_codec.h"

#include <gtest/gtest.h>

#include "actioncache/policy_grpc/jpeg.h"

namespace actioncache::policy_grpc {
namespace {

engine::HostTensor Rgb(int h, int w, uint8_t r, uint8_t g, uint8_t b) {
  engine::HostTensor t{engine::DType::kUInt8, {h, w, 3}, {}};
  for (int i = 0; i < h * w; ++i) {
    t.data.push_back(static_cast<char>(r));
    t.data.push_back(static_cast<char>(g));
    t.data.push_back(static_cast<char>(b));
  }
  return t;
}

TEST(JpegTest, RoundTripKeepsShapeAndColour) {
  auto jpeg = EncodeJpeg(Rgb(16, 24, 200, 40, 10), 95);
  ASSERT_TRUE(jpeg.ok()) << jpeg.status();
  auto back = DecodeJpeg(*jpeg);
  ASSERT_TRUE(back.ok()) << back.status();
  EXPECT_EQ(back->shape, (std::vector<int64_t>{16, 24, 3}));
  EXPECT_NEAR(static_cast<uint8_t>(back->data[0]), 200, 4);
  EXPECT_NEAR(static_cast<uint8_t>(back->data[1]), 40, 4);
  EXPECT_NEAR(static_cast<uint8_t>(back->data[2]), 10, 4);
}

TEST(JpegTest, GarbageIsInvalidArgument) {
  EXPECT_EQ(DecodeJpeg("definitely not a jpeg").status().code(),
            absl::StatusCode::kInvalidArgument);
  auto jpeg = EncodeJpeg(Rgb(8, 8, 1, 2, 3));
  ASSERT_TRUE(jpeg.ok());
  EXPECT_FALSE(DecodeJpeg(jpeg->substr(0, jpeg->size() / 3)).ok());
}

TEST(ObservationCodecTest, DecodesRawTensorsAndJpegFrames) {
  v1::Observation p;
  p.set_instruction("pick the cube");
  v1::Tensor& s = (*p.mutable_tensors())["state"];
  s.set_dtype(v1::DTYPE_FLOAT32);
  s.add_shape(2);
  s.set_data(std::string(8, '\0'));
  (*p.mutable_jpeg_images())["wrist"] = *EncodeJpeg(Rgb(8, 8, 9, 9, 9));
  auto obs = DecodeObservation(p);
  ASSERT_TRUE(obs.ok()) << obs.status();
  EXPECT_EQ(obs->instruction, "pick the cube");
  EXPECT_EQ(obs->tensors.at("state").shape, (std::vector<int64_t>{2}));
  EXPECT_EQ(obs->tensors.at("wrist").shape, (std::vector<int64_t>{8, 8, 3}));
}

TEST(ObservationCodecTest, RejectsInconsistentTensors) {
  v1::Observation p;
  v1::Tensor& s = (*p.mutable_tensors())["state"];
  s.set_dtype(v1::DTYPE_FLOAT32);
  s.add_shape(2);
  s.set_data(std::string(7, '\0'));
  EXPECT_EQ(DecodeObservation(p).status().code(),
            absl::StatusCode::kInvalidArgument);
  s.set_data(std::string(8, '\0'));
  s.set_dtype(v1::DTYPE_UNSPECIFIED);
  EXPECT_EQ(DecodeObservation(p).status().code(),
            absl::StatusCode::kInvalidArgument);
  s.set_dtype(v1::DTYPE_FLOAT32);
  (*p.mutable_jpeg_images())["state"] = *EncodeJpeg(Rgb(2, 2, 0, 0, 0));
  EXPECT_EQ(DecodeObservation(p).status().code(),
            absl::StatusCode::kInvalidArgument);
}

}  // namespace
}  // namespace actioncache::policy_grpc
