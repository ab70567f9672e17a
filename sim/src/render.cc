// Overhead and wrist camera renderers (see render.h).
//
// Details fixed here where render.h is loose:
// - Images are size x size (size < 0 is treated as 0), filled by testing
//   each pixel centre (no supersampling). Pixel (row, col) of the
//   overhead image has its centre at x = kTableMaxX - (row + 0.5) * dx,
//   y = kTableMaxY - (col + 0.5) * dy, with dx = (kTableMaxX - kTableMinX)
//   / size and dy = (kTableMaxY - kTableMinY) / size (pixels are not
//   square: the table is 0.35 m x 0.40 m).
// - Table colour (150, 130, 100). Overhead bodies are lightened by
//   min(40, 200 * (z + height)) per channel (full +40 at a 0.2 m top).
// - Arm: grey (r = g = b) segments 0.012 m wide, grey level
//   100 + min(80, 200 * z) with z interpolated along each segment.
// - Jaws: two 0.02 m x 0.008 m bars, colour (50, 50, 50), parallel to the
//   grasp yaw direction (cos yaw, sin yaw) and on either side of the tip;
//   the gap between their inner faces is the opening,
//   0.04 m * clamp(q[kGripper], 0, 1.745) / 1.745.
// - Wrist image: up = (cos yaw, sin yaw), right = (sin yaw, -cos yaw)
//   (i.e. as the overhead image when yaw = 0), spanning 0.12 m in both
//   directions. Ground colour is the topmost visible body whose top is
//   strictly below the tip (ties: later in scene order), else the table
//   at height 0, scaled by 1 - min(0.6, max(0, tip.z - top) / 0.3). The
//   jaws are full-height vertical bars of the same colour and width as
//   above, with the same inner gap, in the 0.12 m scale.
#include "actioncache/sim/render.h"

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <algorithm>
#include <cassert>
#include <cmath>
#include <cstddef>
#include <cstdint>

#include "actioncache/sim/scene.h"
#include "actioncache/sim/so101.h"

namespace actioncache::sim {
namespace {

constexpr Rgb kTableColor{150, 130, 100};
constexpr Rgb kJawColor{50, 50, 50};
constexpr double kMaxBodyLighten = 40.0;
constexpr double kBodyLightenPerMetre = 200.0;
constexpr double kArmWidth = 0.012;
constexpr double kArmGreyBase = 100.0;
constexpr double kMaxArmLighten = 80.0;
constexpr double kArmLightenPerMetre = 200.0;
constexpr double kJawLength = 0.02;
constexpr double kJawWidth = 0.008;
constexpr double kMaxJawOpening = 0.04;
constexpr double kGripperWide = 1.745;
constexpr double kWristSpan = 0.12;
constexpr double kMaxDarken = 0.6;
constexpr double kDarkenDepth = 0.3;

uint8_t ToByte(double v) {
  return static_cast<uint8_t>(std::lround(std::clamp(v, 0.0, 255.0)));
}

Rgb Lighten(Rgb c, double add) {
  return {ToByte(c.r + add), ToByte(c.g + add), ToByte(c.b + add)};
}

Rgb Scale(Rgb c, double f) {
  return {ToByte(c.r * f), ToByte(c.g * f), ToByte(c.b * f)};
}

Image MakeImage(int size) {
  Image img;
  img.height = img.width = std::max(size, 0);
  img.rgb.assign(static_cast<size_t>(img.height) * img.width * 3, 0);
  return img;
}

void Set(Image& img, int row, int col, Rgb c) {
  const size_t i = (static_cast<size_t>(row) * img.width + col) * 3;
  img.rgb[i] = c.r;
  img.rgb[i + 1] = c.g;
  img.rgb[i + 2] = c.b;
}

double Top(const Body& b) { return b.z + b.height; }

bool Covers(const Body& b, const Eigen::Vector2d& p) {
  const Eigen::Vector2d d = p - Eigen::Vector2d(b.x, b.y);
  if (b.shape == Shape::kDisc) {
    const double r = b.size_x / 2;
    return d.squaredNorm() <= r * r;
  }
  // p in the body's own frame.
  const Eigen::Vector2d local =
      Eigen::Rotation2Dd(b.yaw).toRotationMatrix().transpose() * d;
  return std::abs(local.x()) <= b.size_x / 2 &&
         std::abs(local.y()) <= b.size_y / 2;
}

// Planar distance from p to segment ab; *t gets the nearest point's
// parameter in [0, 1].
double SegmentDistance(const Eigen::Vector2d& p, const Eigen::Vector2d& a,
                       const Eigen::Vector2d& b, double* t) {
  const Eigen::Vector2d e = b - a;
  const double len2 = e.squaredNorm();
  *t = len2 > 1e-12 ? std::clamp((p - a).dot(e) / len2, 0.0, 1.0) : 0.0;
  // std::hypot: Eigen's norm() rounds differently.
  const Eigen::Vector2d off = p - (a + *t * e);
  return std::hypot(off.x(), off.y());
}

double JawOpening(const Joints& q) {
  return kMaxJawOpening * std::clamp(q[kGripper], 0.0, kGripperWide) /
         kGripperWide;
}

// Topmost-last body colour over the table, overhead shading.
Rgb OverheadGround(const Scene& scene, const Eigen::Vector2d& p) {
  Rgb c = kTableColor;
  for (const Body& b : scene.bodies) {
    if (!b.visible || !Covers(b, p)) continue;
    c = Lighten(b.color, std::min(kMaxBodyLighten, kBodyLightenPerMetre *
                                                       std::max(0.0, Top(b))));
  }
  return c;
}

// Grey of the last arm segment covering p, if any.
bool ArmPixel(const ArmPose& pose, const Eigen::Vector2d& p, Rgb* out) {
  const Eigen::Vector3d* chain[] = {&pose.base, &pose.shoulder, &pose.elbow,
                                    &pose.wrist, &pose.tip};
  bool hit = false;
  for (int i = 0; i + 1 < 5; ++i) {
    const Eigen::Vector3d& a = *chain[i];
    const Eigen::Vector3d& b = *chain[i + 1];
    double t = 0;
    if (SegmentDistance(p, a.head<2>(), b.head<2>(), &t) > kArmWidth / 2)
      continue;
    const double z = std::max(0.0, a.z() + t * (b.z() - a.z()));
    const double g =
        kArmGreyBase + std::min(kMaxArmLighten, kArmLightenPerMetre * z);
    *out = Lighten({0, 0, 0}, g);
    hit = true;
  }
  return hit;
}

bool JawPixel(const ArmPose& pose, double opening, const Eigen::Vector2d& p) {
  const Eigen::Vector2d d(std::cos(pose.yaw), std::sin(pose.yaw));
  const Eigen::Vector2d n(-d.y(), d.x());
  const double offset = opening / 2 + kJawWidth / 2;
  for (const double side : {-1.0, 1.0}) {
    const Eigen::Vector2d c = pose.tip.head<2>() + side * offset * n;
    const Eigen::Vector2d a = c - d * kJawLength / 2;
    const Eigen::Vector2d b = c + d * kJawLength / 2;
    double t = 0;
    if (SegmentDistance(p, a, b, &t) <= kJawWidth / 2) return true;
  }
  return false;
}

// Wrist-camera ground colour at table point p, seen from height tip_z.
Rgb WristGround(const Scene& scene, double tip_z, const Eigen::Vector2d& p) {
  const Body* best = nullptr;
  for (const Body& b : scene.bodies) {
    if (!b.visible || Top(b) >= tip_z || !Covers(b, p)) continue;
    if (best == nullptr || Top(b) >= Top(*best)) best = &b;
  }
  const double top = best != nullptr ? Top(*best) : 0.0;
  const double depth = std::max(0.0, tip_z - top);
  const double f = 1.0 - std::min(kMaxDarken, depth / kDarkenDepth);
  return Scale(best != nullptr ? best->color : kTableColor, f);
}

}  // namespace

Rgb Image::At(int row, int col) const {
  assert(row >= 0 && row < height && col >= 0 && col < width);
  const size_t i = (static_cast<size_t>(row) * width + col) * 3;
  return {rgb[i], rgb[i + 1], rgb[i + 2]};
}

Image RenderOverhead(const Scene& scene, int size) {
  Image img = MakeImage(size);
  const ArmPose pose = ForwardKinematics(scene.joints);
  const double opening = JawOpening(scene.joints);
  const double dx = (kTableMaxX - kTableMinX) / img.height;
  const double dy = (kTableMaxY - kTableMinY) / img.width;
  for (int row = 0; row < img.height; ++row) {
    for (int col = 0; col < img.width; ++col) {
      const Eigen::Vector2d p(kTableMaxX - (row + 0.5) * dx,
                              kTableMaxY - (col + 0.5) * dy);
      Rgb c = OverheadGround(scene, p);
      ArmPixel(pose, p, &c);
      if (JawPixel(pose, opening, p)) c = kJawColor;
      Set(img, row, col, c);
    }
  }
  return img;
}

Image RenderWrist(const Scene& scene, int size) {
  Image img = MakeImage(size);
  const ArmPose pose = ForwardKinematics(scene.joints);
  const double opening = JawOpening(scene.joints);
  const Eigen::Vector2d up(std::cos(pose.yaw), std::sin(pose.yaw));
  const Eigen::Vector2d right(up.y(), -up.x());
  for (int row = 0; row < img.height; ++row) {
    const double v = (0.5 - (row + 0.5) / img.height) * kWristSpan;
    for (int col = 0; col < img.width; ++col) {
      const double u = ((col + 0.5) / img.width - 0.5) * kWristSpan;
      const double au = std::abs(u);
      if (au >= opening / 2 && au <= opening / 2 + kJawWidth) {
        Set(img, row, col, kJawColor);
        continue;
      }
      const Eigen::Vector2d p = pose.tip.head<2>() + v * up + u * right;
      Set(img, row, col, WristGround(scene, pose.tip.z(), p));
    }
  }
  return img;
}

}  // namespace actioncache::sim
