// Rounding helpers shared by the int8 quantisers (internal; int8_scan.h).
#ifndef ACTIONCACHE_CACHE_SRC_INT8_ROUND_H_
#define ACTIONCACHE_CACHE_SRC_INT8_ROUND_H_

#include <algorithm>
#include <cmath>

namespace actioncache::cache::int8 {

// The relative inflation of the query's bounds (int8_scan.h).
inline constexpr double kInflate = 1.0 + 0x1.0p-20;

// A float >= x >= 0, with room for the double rounding in computing x.
inline float UpperFloat(double x) {
  const float f = static_cast<float>(x * (1.0 + 0x1.0p-40) + 0x1.0p-40);
  return std::nextafter(f, 4.0f * f + 1.0f);
}

// round(x) to nearest, ties to even, clamped to [-127, 127].
inline int Code(double x) {
  return std::clamp(static_cast<int>(std::lrint(x)), -127, 127);
}

inline float MaxAbs(const float* v, int n) {
  float top = 0;
  for (int j = 0; j < n; ++j) top = std::max(top, std::fabs(v[j]));
  return top;
}

}  // namespace actioncache::cache::int8

#endif  // ACTIONCACHE_CACHE_SRC_INT8_ROUND_H_
