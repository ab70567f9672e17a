// Tests of the overhead and wrist camera renderers (sim/render.h), using
// the pixel mapping and colours documented at the top of sim/src/render.cc.
#include "actioncache/sim/render.h"

#include <cmath>
#include <cstddef>
#include <vector>

#include "actioncache/sim/scene.h"
#include "actioncache/sim/so101.h"
#include "gtest/gtest.h"

namespace actioncache::sim {
namespace {

constexpr int kSize = 64;
constexpr double kWristSpan = 0.12;

struct Pixel {
  int row, col;
};

// Overhead pixel whose area contains table point (x, y).
Pixel OverheadPixel(double x, double y, int size = kSize) {
  return {static_cast<int>(
              std::floor((kTableMaxX - x) / (kTableMaxX - kTableMinX) * size)),
          static_cast<int>(
              std::floor((kTableMaxY - y) / (kTableMaxY - kTableMinY) * size))};
}

// Table point at the centre of overhead pixel (row, col).
void OverheadCentre(int row, int col, double* x, double* y) {
  *x = kTableMaxX - (row + 0.5) * (kTableMaxX - kTableMinX) / kSize;
  *y = kTableMaxY - (col + 0.5) * (kTableMaxY - kTableMinY) / kSize;
}

Rgb OverheadAt(const Image& img, double x, double y) {
  const Pixel p = OverheadPixel(x, y, img.height);
  return img.At(p.row, p.col);
}

bool IsRed(Rgb c) { return c.r > 200 && c.g < 90 && c.b < 90; }
bool IsGreen(Rgb c) { return c.g > c.r + 30 && c.g > c.b + 30; }
bool IsBlueish(Rgb c) { return c.b > c.r + 30 && c.b > c.g + 30; }
bool IsGrey(Rgb c) { return c.r == c.g && c.g == c.b; }
bool IsJaw(Rgb c) { return IsGrey(c) && c.r < 80; }
bool IsTable(Rgb c) { return c.r == 150 && c.g == 130 && c.b == 100; }
int Brightness(Rgb c) { return c.r + c.g + c.b; }

// Arm straight up: out of the overhead view (at most near the base).
Joints ArmUp() {
  Joints q{};
  q[kGripper] = kGripperOpen;
  return q;
}

// Arm bent forward with the tool roughly pointing down a few cm above the
// table in front of the base.
Joints ArmOverTable(double pan = 0, double roll = 0,
                    double gripper = kGripperOpen) {
  Joints q{};
  q[kPan] = pan;
  q[kLift] = 0.6;
  q[kElbow] = 1.2;
  q[kWrist] = 1.3;
  q[kRoll] = roll;
  q[kGripper] = gripper;
  return q;
}

Body MakeBody(Shape shape, Rgb color, double x, double y, double sx, double sy,
              double height) {
  Body b;
  b.shape = shape;
  b.color = color;
  b.x = x;
  b.y = y;
  b.size_x = sx;
  b.size_y = sy;
  b.height = height;
  return b;
}

// ------------------------------------------------------------ Image basics

TEST(RenderTest, ImagesAreSizeBySizeByThree) {
  Scene scene;
  scene.joints = ArmOverTable();
  for (int size : {1, 17, 64}) {
    const Image o = RenderOverhead(scene, size);
    EXPECT_EQ(o.height, size);
    EXPECT_EQ(o.width, size);
    EXPECT_EQ(o.rgb.size(), static_cast<size_t>(size) * size * 3);
    const Image w = RenderWrist(scene, size);
    EXPECT_EQ(w.height, size);
    EXPECT_EQ(w.width, size);
    EXPECT_EQ(w.rgb.size(), static_cast<size_t>(size) * size * 3);
  }
  EXPECT_TRUE(RenderOverhead(scene, 0).rgb.empty());
  EXPECT_TRUE(RenderWrist(scene, -3).rgb.empty());
}

TEST(RenderTest, DefaultSizeIs64) {
  Scene scene;
  EXPECT_EQ(RenderOverhead(scene).height, 64);
  EXPECT_EQ(RenderWrist(scene).width, 64);
}

TEST(RenderTest, AtReadsRowMajorRgb) {
  Scene scene;
  scene.joints = ArmOverTable();
  scene.bodies.push_back(
      MakeBody(Shape::kDisc, {255, 0, 0}, 0.3, 0.1, 0.05, 0.05, 0.02));
  const Image img = RenderOverhead(scene, 16);
  for (int row = 0; row < img.height; ++row) {
    for (int col = 0; col < img.width; ++col) {
      const size_t i = (static_cast<size_t>(row) * img.width + col) * 3;
      const Rgb c = img.At(row, col);
      ASSERT_EQ(c.r, img.rgb[i]);
      ASSERT_EQ(c.g, img.rgb[i + 1]);
      ASSERT_EQ(c.b, img.rgb[i + 2]);
    }
  }
}

TEST(RenderTest, Deterministic) {
  Scene scene;
  scene.joints = ArmOverTable(0.3, 0.4);
  scene.bodies.push_back(
      MakeBody(Shape::kBox, {0, 0, 255}, 0.26, 0.05, 0.05, 0.02, 0.02));
  scene.bodies.back().yaw = 0.7;
  scene.bodies.push_back(
      MakeBody(Shape::kDisc, {255, 0, 0}, 0.2, -0.1, 0.04, 0.04, 0.01));
  EXPECT_EQ(RenderOverhead(scene).rgb, RenderOverhead(scene).rgb);
  EXPECT_EQ(RenderWrist(scene).rgb, RenderWrist(scene).rgb);
}

// ------------------------------------------------------------ Overhead

TEST(RenderOverheadTest, EmptyTableIsTableColour) {
  Scene scene;
  scene.joints = ArmUp();
  const Image img = RenderOverhead(scene);
  EXPECT_TRUE(IsTable(img.At(0, 0)));
  EXPECT_TRUE(IsTable(img.At(0, kSize - 1)));
  EXPECT_TRUE(IsTable(img.At(kSize / 2, kSize / 2)));
  EXPECT_TRUE(IsTable(img.At(kSize - 1, 0)));
}

TEST(RenderOverheadTest, RedDiscAppearsAtItsPixelOnly) {
  Scene scene;
  scene.joints = ArmUp();
  const double cx = 0.30, cy = 0.10;  // far half, robot's left
  scene.bodies.push_back(
      MakeBody(Shape::kDisc, {255, 0, 0}, cx, cy, 0.04, 0.04, 0.02));
  const Image img = RenderOverhead(scene);
  const Pixel p = OverheadPixel(cx, cy);
  EXPECT_LT(p.row, kSize / 2);  // far edge at the top
  EXPECT_LT(p.col, kSize / 2);  // robot's left on the left
  EXPECT_TRUE(IsRed(img.At(p.row, p.col)));
  EXPECT_TRUE(IsTable(OverheadAt(img, 0.15, -0.15)));
  EXPECT_TRUE(IsTable(OverheadAt(img, cx, -cy)));  // mirrored side
  int red = 0;
  for (int row = 0; row < kSize; ++row) {
    for (int col = 0; col < kSize; ++col) {
      if (!IsRed(img.At(row, col))) continue;
      ++red;
      double x, y;
      OverheadCentre(row, col, &x, &y);
      EXPECT_LE(std::hypot(x - cx, y - cy), 0.02 + 1e-9)
          << "red pixel at " << row << "," << col;
    }
  }
  EXPECT_GT(red, 20);  // ~pi * 0.02^2 / (0.35 * 0.40 / 64^2) = 36.8
}

TEST(RenderOverheadTest, RotatedBoxCoversItsLongAxis) {
  Scene scene;
  scene.joints = ArmUp();
  const double cx = 0.25, cy = 0.0, yaw = M_PI / 4;
  Body box = MakeBody(Shape::kBox, {0, 200, 0}, cx, cy, 0.12, 0.02, 0.02);
  box.yaw = yaw;
  scene.bodies.push_back(box);
  const Image img = RenderOverhead(scene);
  const double c = std::cos(yaw), s = std::sin(yaw);
  // Inside, along the long (local x) axis, both ends.
  EXPECT_TRUE(IsGreen(OverheadAt(img, cx + 0.045 * c, cy + 0.045 * s)));
  EXPECT_TRUE(IsGreen(OverheadAt(img, cx - 0.045 * c, cy - 0.045 * s)));
  EXPECT_TRUE(IsGreen(OverheadAt(img, cx, cy)));
  // Outside: across the short axis, and where the unrotated box would be.
  EXPECT_TRUE(IsTable(OverheadAt(img, cx - 0.03 * s, cy + 0.03 * c)));
  EXPECT_TRUE(IsTable(OverheadAt(img, cx + 0.05, cy)));
  EXPECT_TRUE(IsTable(OverheadAt(img, cx, cy + 0.05)));
}

TEST(RenderOverheadTest, LaterBodiesDrawnOverEarlier) {
  Scene scene;
  scene.joints = ArmUp();
  scene.bodies.push_back(
      MakeBody(Shape::kBox, {0, 200, 0}, 0.25, 0.0, 0.10, 0.10, 0.02));
  scene.bodies.push_back(
      MakeBody(Shape::kDisc, {255, 0, 0}, 0.25, 0.0, 0.03, 0.03, 0.02));
  Image img = RenderOverhead(scene);
  EXPECT_TRUE(IsRed(OverheadAt(img, 0.25, 0.0)));
  EXPECT_TRUE(IsGreen(OverheadAt(img, 0.28, 0.03)));
  scene.bodies[1].visible = false;
  img = RenderOverhead(scene);
  EXPECT_TRUE(IsGreen(OverheadAt(img, 0.25, 0.0)));
}

TEST(RenderOverheadTest, HigherBodiesAreLighter) {
  Scene scene;
  scene.joints = ArmUp();
  const Rgb color{60, 60, 160};
  scene.bodies.push_back(
      MakeBody(Shape::kDisc, color, 0.25, 0.12, 0.04, 0.04, 0.01));
  scene.bodies.push_back(
      MakeBody(Shape::kDisc, color, 0.25, 0.0, 0.04, 0.04, 0.08));
  scene.bodies.push_back(
      MakeBody(Shape::kDisc, color, 0.25, -0.12, 0.04, 0.04, 0.01));
  scene.bodies.back().z = 0.12;  // carried
  const Image img = RenderOverhead(scene);
  const Rgb low = OverheadAt(img, 0.25, 0.12);
  const Rgb tall = OverheadAt(img, 0.25, 0.0);
  const Rgb carried = OverheadAt(img, 0.25, -0.12);
  EXPECT_GE(Brightness(low), Brightness(color));
  EXPECT_GT(Brightness(tall), Brightness(low));
  EXPECT_GT(Brightness(carried), Brightness(tall));
  EXPECT_TRUE(IsBlueish(carried));
}

TEST(RenderOverheadTest, ArmIsDrawnAlongProjectedUpperArm) {
  for (const double pan : {0.0, 0.5, -0.5}) {
    Scene scene;
    scene.joints = Joints{};
    scene.joints[kPan] = pan;
    scene.joints[kLift] = 1.3;  // leaning well forward
    scene.joints[kElbow] = -0.6;
    const ArmPose pose = ForwardKinematics(scene.joints);
    const double t = 0.7;
    const double x =
        pose.shoulder.x() + t * (pose.elbow.x() - pose.shoulder.x());
    const double y =
        pose.shoulder.y() + t * (pose.elbow.y() - pose.shoulder.y());
    ASSERT_GT(x, kTableMinX + 0.01) << "upper arm should reach the table";
    ASSERT_LT(std::abs(y), kTableMaxY);
    const Image img = RenderOverhead(scene);
    const Rgb c = OverheadAt(img, x, y);
    EXPECT_TRUE(IsGrey(c)) << "pan " << pan;
    EXPECT_FALSE(IsTable(c));
    if (pan != 0) {  // the mirrored side of the table stays empty
      EXPECT_TRUE(IsTable(OverheadAt(img, x, -y))) << "pan " << pan;
    }
  }
}

TEST(RenderOverheadTest, ArmIsDrawnOverBodies) {
  Scene scene;
  scene.joints = ArmOverTable();
  const ArmPose pose = ForwardKinematics(scene.joints);
  const double x = (pose.elbow.x() + pose.wrist.x()) / 2;
  const double y = (pose.elbow.y() + pose.wrist.y()) / 2;
  scene.bodies.push_back(
      MakeBody(Shape::kBox, {255, 0, 0}, x, y, 0.06, 0.06, 0.02));
  const Image img = RenderOverhead(scene);
  EXPECT_TRUE(IsGrey(OverheadAt(img, x, y)));
  EXPECT_TRUE(IsRed(OverheadAt(img, x, y + 0.025)));
}

TEST(RenderOverheadTest, JawsAreDrawnBesideTheTip) {
  Scene scene;
  scene.joints = ArmOverTable(0, 0, 1.745);  // wide open: 0.04 m gap
  const ArmPose pose = ForwardKinematics(scene.joints);
  ASSERT_GT(pose.tip.x(), kTableMinX + 0.02);
  const Image img = RenderOverhead(scene);
  // Jaw centres at 0.02 + 0.004 m either side of the tip, across the yaw
  // direction; look for jaw colour within one pixel of each.
  const double nx = -std::sin(pose.yaw), ny = std::cos(pose.yaw);
  for (const double side : {-1.0, 1.0}) {
    const Pixel p = OverheadPixel(pose.tip.x() + side * 0.024 * nx,
                                  pose.tip.y() + side * 0.024 * ny);
    bool found = false;
    for (int dr = -1; dr <= 1; ++dr) {
      for (int dc = -1; dc <= 1; ++dc) {
        found = found || IsJaw(img.At(p.row + dr, p.col + dc));
      }
    }
    EXPECT_TRUE(found) << "side " << side;
  }
}

// ------------------------------------------------------------ Wrist

// Centre of the wrist image's pixel at (right u, up v) metres from the tip.
Pixel WristPixel(double u, double v, int size = kSize) {
  return {static_cast<int>(std::floor((0.5 - v / kWristSpan) * size)),
          static_cast<int>(std::floor((0.5 + u / kWristSpan) * size))};
}

TEST(RenderWristTest, BodyUnderTipAppearsDistantBodyDoesNot) {
  Scene scene;
  scene.joints = ArmOverTable();
  const ArmPose pose = ForwardKinematics(scene.joints);
  ASSERT_GT(pose.tip.z(), 0.02);
  scene.bodies.push_back(MakeBody(Shape::kBox, {30, 30, 230}, pose.tip.x(),
                                  pose.tip.y(), 0.04, 0.04, 0.01));
  scene.bodies.push_back(MakeBody(Shape::kBox, {30, 230, 30}, pose.tip.x(),
                                  pose.tip.y() + 0.15, 0.04, 0.04, 0.01));
  const Image img = RenderWrist(scene);
  EXPECT_TRUE(IsBlueish(img.At(kSize / 2, kSize / 2)));
  EXPECT_TRUE(IsBlueish(img.At(kSize / 2 - 1, kSize / 2 - 1)));
  for (int row = 0; row < kSize; ++row) {
    for (int col = 0; col < kSize; ++col) {
      ASSERT_FALSE(IsGreen(img.At(row, col))) << row << "," << col;
    }
  }
  // Corners show the (darkened, not grey) table.
  const Rgb corner = img.At(0, 0);
  EXPECT_GT(corner.r, corner.g);
  EXPECT_GT(corner.g, corner.b);
  EXPECT_LT(corner.r, 150);
}

TEST(RenderWristTest, BodiesAboveTheTipAreNotSeen) {
  Scene scene;
  scene.joints = ArmOverTable();
  const ArmPose pose = ForwardKinematics(scene.joints);
  ASSERT_GT(pose.tip.z(), 0.02);
  scene.bodies.push_back(MakeBody(Shape::kBox, {30, 30, 230}, pose.tip.x(),
                                  pose.tip.y(), 0.04, 0.04, 0.01));
  scene.bodies.push_back(MakeBody(Shape::kBox, {255, 0, 0}, pose.tip.x(),
                                  pose.tip.y(), 0.06, 0.06,
                                  pose.tip.z() + 0.05));
  const Image img = RenderWrist(scene);
  EXPECT_TRUE(IsBlueish(img.At(kSize / 2, kSize / 2)));
}

TEST(RenderWristTest, FartherBelowTheTipIsDarker) {
  Scene scene;
  scene.joints = ArmOverTable();
  const ArmPose pose = ForwardKinematics(scene.joints);
  ASSERT_GT(pose.tip.z(), 0.02);
  const Rgb color{30, 30, 230};
  Body b = MakeBody(Shape::kBox, color, pose.tip.x(), pose.tip.y(), 0.04, 0.04,
                    0.002);
  scene.bodies = {b};
  const Rgb low = RenderWrist(scene).At(kSize / 2, kSize / 2);
  b.height = pose.tip.z() - 0.005;
  scene.bodies = {b};
  const Rgb high = RenderWrist(scene).At(kSize / 2, kSize / 2);
  EXPECT_GT(Brightness(high), Brightness(low));
  EXPECT_LE(Brightness(high), Brightness(color));
  EXPECT_TRUE(IsBlueish(low));
}

TEST(RenderWristTest, ImageUpIsTheGraspYaw) {
  Scene scene;
  scene.joints = ArmOverTable(0.3, 0.5);
  const ArmPose pose = ForwardKinematics(scene.joints);
  ASSERT_GT(pose.tip.z(), 0.02);
  const double c = std::cos(pose.yaw), s = std::sin(pose.yaw);
  // Red marker 0.04 m along the yaw direction, green one 0.04 m to the
  // image's right (yaw direction turned clockwise seen from above).
  scene.bodies.push_back(MakeBody(Shape::kDisc, {255, 0, 0},
                                  pose.tip.x() + 0.04 * c,
                                  pose.tip.y() + 0.04 * s, 0.02, 0.02, 0.005));
  scene.bodies.push_back(MakeBody(Shape::kDisc, {0, 255, 0},
                                  pose.tip.x() + 0.04 * s,
                                  pose.tip.y() - 0.04 * c, 0.02, 0.02, 0.005));
  const Image img = RenderWrist(scene);
  const Pixel up = WristPixel(0, 0.04);
  const Pixel right = WristPixel(0.04, 0);
  EXPECT_LT(up.row, kSize / 2);
  EXPECT_GT(right.col, kSize / 2);
  const Rgb red = img.At(up.row, up.col);
  EXPECT_GT(red.r, red.g + 100);
  EXPECT_TRUE(IsGreen(img.At(right.row, right.col)));
  const Pixel down = WristPixel(0, -0.04);
  EXPECT_FALSE(IsGreen(img.At(down.row, down.col)));
  EXPECT_LT(img.At(down.row, down.col).r, 150);
}

// Gap in pixels between the jaw bars' inner edges on the given row.
int JawGap(const Image& img, int row) {
  int left = -1, right = -1;
  for (int col = img.width / 2 - 1; col >= 0 && left < 0; --col) {
    if (IsJaw(img.At(row, col))) left = col;
  }
  for (int col = img.width / 2; col < img.width && right < 0; ++col) {
    if (IsJaw(img.At(row, col))) right = col;
  }
  return left < 0 || right < 0 ? -1 : right - left - 1;
}

TEST(RenderWristTest, OpeningTheGripperMovesJawBarsApart) {
  Scene scene;
  scene.joints = ArmOverTable(0, 0, 0.3);
  const Image closed = RenderWrist(scene);
  scene.joints = ArmOverTable(0, 0, 1.6);
  const Image open = RenderWrist(scene);
  for (const int row : {0, kSize / 2, kSize - 1}) {
    const int gap_closed = JawGap(closed, row);
    const int gap_open = JawGap(open, row);
    ASSERT_GE(gap_closed, 0) << "row " << row;
    EXPECT_GT(gap_open, gap_closed + 5) << "row " << row;
    // Gap = opening (0.04 m * q / 1.745) at 0.12 m per image width.
    EXPECT_NEAR(gap_open, 0.04 * 1.6 / 1.745 / kWristSpan * kSize, 1.5);
    EXPECT_NEAR(gap_closed, 0.04 * 0.3 / 1.745 / kWristSpan * kSize, 1.5);
  }
  // The bars are vertical: the same columns on every row.
  for (int row = 1; row < kSize; ++row) {
    for (int col = 0; col < kSize; ++col) {
      ASSERT_EQ(IsJaw(open.At(row, col)), IsJaw(open.At(0, col)));
    }
  }
  // Beyond the closed gripper's bars the ground shows again.
  const Rgb outer = closed.At(kSize / 2, kSize / 2 + 12);
  EXPECT_FALSE(IsJaw(outer));
}

}  // namespace
}  // namespace actioncache::sim
