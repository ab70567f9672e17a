// Axis construction and the data-to-pixel mapping of chart_frame.h.
#include <algorithm>
#include <cmath>

#include "actioncache/report/ticks.h"
#include "chart_frame.h"

namespace actioncache::report::internal {

std::vector<std::string> Axis::Labels() const {
  std::vector<std::string> labels;
  for (double t : ticks) labels.push_back(FormatTick(t, log ? t : step));
  return labels;
}

double Axis::Fraction(double v) const {
  if (log) {
    return (std::log10(v) - std::log10(lo)) / (std::log10(hi) - std::log10(lo));
  }
  return (v - lo) / (hi - lo);
}

Axis LinearAxis(double data_lo, double data_hi, std::optional<double> fixed_lo,
                std::optional<double> fixed_hi) {
  double lo = fixed_lo.value_or(data_lo);
  double hi = fixed_hi.value_or(data_hi);
  // One fixed end with all data beyond it: span from that end alone.
  if (hi < lo && fixed_lo && !fixed_hi) hi = lo;
  if (hi < lo && fixed_hi && !fixed_lo) lo = hi;
  std::vector<double> nice = NiceTicks(lo, hi);
  Axis axis;
  axis.step = nice.size() > 1 ? nice[1] - nice[0] : 1.0;
  axis.lo = fixed_lo.value_or(nice.front());
  axis.hi = fixed_hi.value_or(nice.back());
  const double slack = axis.step * 1e-9;
  for (double t : nice) {
    if (t >= axis.lo - slack && t <= axis.hi + slack) axis.ticks.push_back(t);
  }
  return axis;
}

Axis LogAxis(double data_lo, double data_hi) {
  Axis axis;
  axis.log = true;
  axis.ticks = LogTicks(data_lo, data_hi);
  axis.lo = axis.ticks.front();
  axis.hi = axis.ticks.back();
  return axis;
}

int TextScale(int width, int height) {
  return std::max(1, std::min(width / 640, height / 420));
}

int Pad(int scale) { return 10 * scale; }

double PixelX(const Rect& area, const Axis& x, double v) {
  return area.x + x.Fraction(v) * (area.w - 1);
}

double PixelY(const Rect& area, const Axis& y, double v) {
  return area.bottom() - y.Fraction(v) * (area.h - 1);
}

// Liang-Barsky: the segment is x0 + t (x1 - x0), t in [0, 1]; each edge
// of the area bounds t from one side.
bool ClipSegment(const Rect& area, double* x0, double* y0, double* x1,
                 double* y1) {
  const double dx = *x1 - *x0, dy = *y1 - *y0;
  const double p[4] = {-dx, dx, -dy, dy};
  const double q[4] = {*x0 - area.x, area.right() - *x0, *y0 - area.y,
                       area.bottom() - *y0};
  double t0 = 0, t1 = 1;
  for (int i = 0; i < 4; ++i) {
    if (p[i] == 0) {
      if (q[i] < 0) return false;
      continue;
    }
    const double r = q[i] / p[i];
    if (p[i] < 0) {
      t0 = std::max(t0, r);
    } else {
      t1 = std::min(t1, r);
    }
  }
  if (t0 > t1) return false;
  const double ox = *x0, oy = *y0;
  *x0 = ox + t0 * dx;
  *y0 = oy + t0 * dy;
  *x1 = ox + t1 * dx;
  *y1 = oy + t1 * dy;
  return true;
}

}  // namespace actioncache::report::internal
