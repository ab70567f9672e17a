// Axis tick values and labels for the charts in plot.h.
//
// Linear axes use Heckbert's nice numbers ("Nice numbers for graph
// labels", Graphics Gems, 1990): the range is rounded to 1, 2, 5 or 10
// x 10^k, the step to about range / (target - 1), rounded the same way,
// and the ticks are the multiples of the step from the one at or below
// the data's minimum to the one at or above its maximum. Log axes put
// ticks on powers of ten, adding 2 and 5 x 10^k when those would cover
// the data with two decades or fewer.
//
//   NiceTicks(0, 0.87)  -> {0, 0.2, 0.4, 0.6, 0.8, 1}
//   LogTicks(3, 2000)   -> {1, 10, 100, 1000, 10000}
//   LogTicks(3, 40)     -> {2, 5, 10, 20, 50}
//
// Thread-safety: pure functions.
#ifndef ACTIONCACHE_REPORT_TICKS_H_
#define ACTIONCACHE_REPORT_TICKS_H_

#include <string>
#include <vector>

namespace actioncache::report {

// Ascending, evenly spaced ticks whose step is 1, 2 or 5 x 10^k, the first
// <= lo and the last >= hi (lo and hi may come in either order); about
// `target_count` of them. lo == hi is widened around the value; a
// non-finite bound gives {0, 1}, a span beyond the doubles {lo, hi}.
std::vector<double> NiceTicks(double lo, double hi, int target_count = 5);

// Ascending ticks for a log axis, the first <= lo and the last >= hi.
// REQUIRES: 0 < lo <= hi, both finite.
std::vector<double> LogTicks(double lo, double hi);

// `value` with just enough decimals for ticks `step` apart ("0.4", "15",
// "0.05"); exponent form ("1e6", "2.5e-5") when |value| >= 1e6 or
// 0 < |value| < 1e-4.
std::string FormatTick(double value, double step);

}  // namespace actioncache::report

#endif  // ACTIONCACHE_REPORT_TICKS_H_
