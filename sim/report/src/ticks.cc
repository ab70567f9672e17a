#include "actioncache/report/ticks.h"

#include <algorithm>
#include <cmath>

#include "absl/strings/str_format.h"
#include "actioncache/report/table.h"

namespace actioncache::report {
namespace {

// Relative slack so that 0.8 / 0.2 = 4.0000000001 does not add a tick.
constexpr double kSlack = 1e-9;

// A nice number near x > 0, as mantissa (1, 2, 5 or 10) and exponent.
struct Nice {
  double mantissa;
  int exponent;
  double value() const { return mantissa * std::pow(10.0, exponent); }
};

Nice NiceNumber(double x, bool round) {
  const int e = static_cast<int>(std::floor(std::log10(x)));
  const double f = x / std::pow(10.0, e);
  double m;
  if (round) {
    m = f < 1.5 ? 1 : f < 3 ? 2 : f < 7 ? 5 : 10;
  } else {
    m = f <= 1 ? 1 : f <= 2 ? 2 : f <= 5 ? 5 : 10;
  }
  return {m, e};
}

// k * step, computed so that 3 * 0.2 is 0.6 and not 0.6000000000000001.
double Multiple(double k, const Nice& step) {
  if (step.exponent >= 0) return k * step.value();
  return k * step.mantissa / std::pow(10.0, -step.exponent);
}

std::string ExponentForm(double value) {
  std::string s = absl::StrFormat("%.2g", value);
  const size_t e = s.find('e');
  if (e == std::string::npos) return s;
  std::string exponent = s.substr(e + 1);
  const bool negative = exponent[0] == '-';
  exponent.erase(0, exponent.find_first_not_of("+-0"));
  return s.substr(0, e + 1) + (negative ? "-" : "") + exponent;
}

}  // namespace

std::vector<double> NiceTicks(double lo, double hi, int target_count) {
  if (!std::isfinite(lo) || !std::isfinite(hi)) return {0.0, 1.0};
  if (lo > hi) std::swap(lo, hi);
  if (lo == hi) {
    const double pad = lo == 0 ? 1.0 : std::abs(lo) * 0.1;
    lo -= pad;
    hi += pad;
  }
  // Beyond the doubles: no tick can lie between the ends.
  if (!std::isfinite(hi - lo)) return {lo, hi};
  const int n = std::max(2, target_count);
  const Nice range = NiceNumber(hi - lo, false);
  const Nice step = NiceNumber(range.value() / (n - 1), true);
  const double s = step.value();
  const double first = std::floor(lo / s + kSlack);
  const double last = std::ceil(hi / s - kSlack);
  std::vector<double> ticks;
  for (double k = first; k <= last; ++k) ticks.push_back(Multiple(k, step));
  return ticks;
}

std::vector<double> LogTicks(double lo, double hi) {
  const int first = static_cast<int>(std::floor(std::log10(lo) + kSlack));
  const int last =
      std::max(first + 1, static_cast<int>(std::ceil(std::log10(hi) - kSlack)));
  std::vector<double> ticks;
  if (last - first >= 3) {
    // At most about eight labels: skip decades on wide ranges.
    const int stride = (last - first + 7) / 8;
    for (int e = first; e < last + stride; e += stride) {
      ticks.push_back(std::pow(10.0, e));
    }
    return ticks;
  }
  for (int e = first; e <= last; ++e) {
    for (double m : {1.0, 2.0, 5.0}) {
      ticks.push_back(Multiple(1, Nice{m, e}));
    }
  }
  // Keep one tick at or below lo and one at or above hi.
  while (ticks.size() > 2 && ticks[1] <= lo) ticks.erase(ticks.begin());
  while (ticks.size() > 2 && ticks[ticks.size() - 2] >= hi) ticks.pop_back();
  return ticks;
}

std::string FormatTick(double value, double step) {
  const double a = std::abs(value);
  if (a < 1e-12 * std::max(1.0, std::abs(step))) return "0";
  if (a >= 1e6 || a < 1e-4) return ExponentForm(value);
  const double digits = std::ceil(-std::log10(std::abs(step)) - kSlack);
  return Fixed(value, static_cast<int>(std::clamp(digits, 0.0, 6.0)));
}

}  // namespace actioncache::report
