// What is on the table: the objects a task places and the arm, as the
// renderer and the task logic see them.
#ifndef ACTIONCACHE_SIM_SCENE_H_
#define ACTIONCACHE_SIM_SCENE_H_

#include <cstdint>
#include <string>
#include <vector>

#include "actioncache/sim/so101.h"

namespace actioncache::sim {

struct Rgb {
  uint8_t r = 0, g = 0, b = 0;
};

enum class Shape {
  kDisc,  // a button or a round object: radius = size_x / 2
  kBox,   // axis-aligned in its own frame, rotated by `yaw`
};

// A flat-topped object resting on the table (z from 0 to height).
struct Body {
  std::string name;  // "red button", "blue cube", "drawer", ...
  Shape shape = Shape::kBox;
  Rgb color;
  double x = 0, y = 0;           // centre on the table, metres
  double size_x = 0.03, size_y = 0.03;
  double yaw = 0;                // radians about z
  double height = 0.02;
  double z = 0;                  // bottom; > 0 while carried
  bool visible = true;
};

struct Scene {
  std::vector<Body> bodies;  // drawn in order (later over earlier)
  Joints joints{};           // the arm's current joint positions
};

// Table area the cameras look at (metres).
inline constexpr double kTableMinX = 0.05, kTableMaxX = 0.40;
inline constexpr double kTableMinY = -0.20, kTableMaxY = 0.20;

}  // namespace actioncache::sim

#endif  // ACTIONCACHE_SIM_SCENE_H_
