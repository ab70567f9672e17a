// The check observations export_reference_vla.py writes beside the
// reference VLA (NAME_check.tsv), with the eager PyTorch actions for the
// server's noise of a seed: what the served actions are compared with.
//
//   line: instruction \t image seed \t state (6, comma-separated)
//         \t noise seed \t actions (H x 6, space-separated)
#ifndef ACTIONCACHE_TESTS_SUPPORT_REFERENCE_VLA_CHECKS_H_
#define ACTIONCACHE_TESTS_SUPPORT_REFERENCE_VLA_CHECKS_H_

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <fstream>
#include <string>
#include <vector>

#include "absl/strings/numbers.h"
#include "absl/strings/str_split.h"

namespace actioncache::testing {

struct VlaCheck {
  std::string instruction;
  int image_seed = 0;
  std::vector<float> state;
  uint64_t noise_seed = 0;
  std::vector<float> actions;  // eager, the robot's width
};

inline std::vector<float> ParseFloats(const std::string& text, char sep) {
  std::vector<float> out;
  for (absl::string_view part : absl::StrSplit(text, sep, absl::SkipEmpty())) {
    float v = 0;
    if (absl::SimpleAtof(part, &v)) out.push_back(v);
  }
  return out;
}

inline std::vector<VlaCheck> ReadVlaChecks(const std::string& path) {
  std::vector<VlaCheck> checks;
  std::ifstream in(path);
  for (std::string line; std::getline(in, line);) {
    std::vector<std::string> f = absl::StrSplit(line, '\t');
    if (f.size() != 5) continue;
    VlaCheck c;
    c.instruction = f[0];
    if (!absl::SimpleAtoi(f[1], &c.image_seed) ||
        !absl::SimpleAtoi(f[3], &c.noise_seed)) {
      continue;
    }
    c.state = ParseFloats(f[2], ',');
    c.actions = ParseFloats(f[4], ' ');
    checks.push_back(std::move(c));
  }
  return checks;
}

// uint8 [size, size, 3], pixel (y, x, c) = (7 y + 13 x + 29 c + 31 seed)
// mod 256, as the export script draws it.
inline std::string CheckImage(int seed, int size) {
  std::string img;
  img.reserve(size * size * 3);
  for (int y = 0; y < size; ++y) {
    for (int x = 0; x < size; ++x) {
      for (int c = 0; c < 3; ++c) {
        img.push_back(static_cast<char>((7 * y + 13 * x + 29 * c + 31 * seed) % 256));
      }
    }
  }
  return img;
}

inline float MaxAbsDiff(const std::vector<float>& a,
                        const std::vector<float>& b) {
  if (a.size() != b.size()) return 1e30f;
  float m = 0;
  for (size_t i = 0; i < a.size(); ++i) m = std::max(m, std::abs(a[i] - b[i]));
  return m;
}

}  // namespace actioncache::testing

#endif  // ACTIONCACHE_TESTS_SUPPORT_REFERENCE_VLA_CHECKS_H_
