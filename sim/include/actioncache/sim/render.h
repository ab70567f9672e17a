// Small RGB camera images of a Scene, the policy's visual input.
//
// Overhead camera: orthographic, looking straight down at the table area
// [kTableMinX, kTableMaxX] x [kTableMinY, kTableMaxY] (pixels are not
// square: 0.35 x 0.40 m); row 0 is the far edge (x = kTableMaxX), column 0
// the robot's left (y = kTableMaxY), so the base sits just below the
// bottom centre of the image. Bodies are
// drawn in scene order, shaded lighter with height; the arm is drawn over
// them as thick grey segments base-shoulder-elbow-wrist-tip, the gripper
// jaws as two short segments across the tool at the grasp yaw, opened by
// the gripper joint.
//
// Wrist camera: orthographic, centred on the gripper tip's (x, y),
// spanning 0.12 m, rotated with the grasp yaw, showing the bodies under
// the tip (darker the farther below the tip they are) and the two jaws.
//
// Thread-safety: pure functions.
#ifndef ACTIONCACHE_SIM_RENDER_H_
#define ACTIONCACHE_SIM_RENDER_H_

#include <cstdint>
#include <vector>

#include "actioncache/sim/scene.h"

namespace actioncache::sim {

// Row-major uint8 H x W x 3.
struct Image {
  int height = 0, width = 0;
  std::vector<uint8_t> rgb;
  Rgb At(int row, int col) const;
};

Image RenderOverhead(const Scene& scene, int size = 64);
Image RenderWrist(const Scene& scene, int size = 64);

}  // namespace actioncache::sim

#endif  // ACTIONCACHE_SIM_RENDER_H_
