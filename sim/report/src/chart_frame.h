// Pieces shared by the line plot and the bar chart: numeric axes, the
// layout of the plot area inside the image, and drawing of the title,
// grid, tick labels, border, markers and legend.
//
// Layout (scale s = TextScale): a pad of 10s around everything; the title
// at twice the text size on top; left of the plot area the vertical y
// label and the y tick labels; below it the x labels; the border, grid
// and data inside. Data are drawn after the grid and before the border.
//
// Thread-safety: pure functions; the drawing functions write only the
// image they are given.
#ifndef ACTIONCACHE_REPORT_SRC_CHART_FRAME_H_
#define ACTIONCACHE_REPORT_SRC_CHART_FRAME_H_

#include <optional>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "actioncache/report/image.h"

namespace actioncache::report::internal {

inline constexpr Rgb kGridColor{225, 225, 225};
inline constexpr Rgb kLegendBorder{160, 160, 160};

struct Rect {
  int x = 0, y = 0, w = 0, h = 0;
  int right() const { return x + w - 1; }
  int bottom() const { return y + h - 1; }
};

// A numeric axis from lo to hi (log10 spaced when `log`), with its ticks.
struct Axis {
  double lo = 0, hi = 1;
  bool log = false;
  std::vector<double> ticks;
  double step = 1;  // tick spacing, sets the labels' decimals

  std::vector<std::string> Labels() const;
  // 0 at lo, 1 at hi.
  double Fraction(double v) const;
};

// Data range [data_lo, data_hi] widened to nice ticks; a fixed end is
// kept exactly and only ticks inside it are kept.
Axis LinearAxis(double data_lo, double data_hi, std::optional<double> fixed_lo,
                std::optional<double> fixed_hi);
// REQUIRES: 0 < data_lo <= data_hi.
Axis LogAxis(double data_lo, double data_hi);

// InvalidArgument below kMinChartWidth x kMinChartHeight.
absl::Status CheckChartSize(int width, int height);
// InvalidArgument unless each set end is finite and y_min < y_max.
absl::Status CheckYRange(std::optional<double> y_min,
                         std::optional<double> y_max);
// InvalidArgument when the labels leave too little room for the plot.
absl::Status CheckPlotArea(const Rect& area);

int TextScale(int width, int height);
int Pad(int scale);

// Pixel column of x, row of y inside `area` (y grows upwards).
double PixelX(const Rect& area, const Axis& x, double v);
double PixelY(const Rect& area, const Axis& y, double v);

// Room left for the plot after the title, the y axis (its widest tick
// label and the label), `bottom` pixels below and `right` pixels right.
Rect PlotArea(int width, int height, int scale, bool has_title, const Axis& y,
              bool has_y_label, int bottom, int right);
// Height the numeric x axis needs below the plot area.
int XAxisHeight(int scale, bool has_x_label);

void DrawTitle(Image* image, int scale, const std::string& title);
// Horizontal grid, tick marks, tick labels and the vertical label.
void DrawYAxis(Image* image, const Rect& area, int scale, const Axis& y,
               const std::string& label);
// Vertical grid, tick marks, tick labels and the label below.
void DrawXAxis(Image* image, const Rect& area, int scale, const Axis& x,
               const std::string& label);
void DrawBorder(Image* image, const Rect& area);
void FillDisc(Image* image, int cx, int cy, int radius, Rgb color);

// Clips the segment to `area`; false when nothing of it is inside.
bool ClipSegment(const Rect& area, double* x0, double* y0, double* x1,
                 double* y1);

struct LegendEntry {
  std::string name;
  Rgb color;
};
enum class LegendStyle { kLine, kSwatch };

// Width and height (x, y unset) of the legend box for `entries`.
Rect LegendSize(const std::vector<LegendEntry>& entries, int scale);
// The corner of `area` where a box of `size` covers the fewest drawn
// pixels (neither white nor grid).
Rect BestLegendCorner(const Image& image, const Rect& area, Rect size,
                      int scale);
void DrawLegend(Image* image, const Rect& box,
                const std::vector<LegendEntry>& entries, int scale,
                LegendStyle style);

}  // namespace actioncache::report::internal

#endif  // ACTIONCACHE_REPORT_SRC_CHART_FRAME_H_
