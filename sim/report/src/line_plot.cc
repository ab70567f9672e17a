// RenderLinePlot: axes from the finite data (or the fixed y ends), each
// series as a polyline clipped to the plot area with a disc at every
// point, the legend in the emptiest corner of the plot area.
#include <algorithm>
#include <cmath>
#include <limits>

#include "absl/strings/str_cat.h"
#include "actioncache/common/status_macros.h"
#include "actioncache/report/plot.h"
#include "actioncache/report/png.h"
#include "chart_frame.h"

namespace actioncache::report {
namespace {

using internal::Axis;
using internal::Rect;

bool Finite(double x, double y) { return std::isfinite(x) && std::isfinite(y); }

absl::Status Validate(const LinePlot& plot, int width, int height) {
  RETURN_IF_ERROR(internal::CheckChartSize(width, height));
  RETURN_IF_ERROR(internal::CheckYRange(plot.y_min, plot.y_max));
  for (const Series& s : plot.series) {
    if (s.x.size() != s.y.size()) {
      return absl::InvalidArgumentError(
          absl::StrCat("series '", s.name, "' has ", s.x.size(), " x and ",
                       s.y.size(), " y values"));
    }
    for (size_t i = 0; plot.x_log && i < s.x.size(); ++i) {
      if (Finite(s.x[i], s.y[i]) && s.x[i] <= 0) {
        return absl::InvalidArgumentError(absl::StrCat(
            "series '", s.name, "' has x = ", s.x[i], " on a log axis"));
      }
    }
  }
  return absl::OkStatus();
}

struct Range {
  double lo = std::numeric_limits<double>::infinity();
  double hi = -std::numeric_limits<double>::infinity();
  void Add(double v) {
    lo = std::min(lo, v);
    hi = std::max(hi, v);
  }
  bool empty() const { return lo > hi; }
};

void DataRanges(const LinePlot& plot, Range* x, Range* y) {
  for (const Series& s : plot.series) {
    for (size_t i = 0; i < s.x.size(); ++i) {
      if (!Finite(s.x[i], s.y[i])) continue;
      x->Add(s.x[i]);
      y->Add(s.y[i]);
    }
  }
}

void DrawSeries(Image* image, const Rect& area, const Axis& x, const Axis& y,
                const Series& s, Rgb color, int scale) {
  auto px = [&](size_t i) { return internal::PixelX(area, x, s.x[i]); };
  auto py = [&](size_t i) { return internal::PixelY(area, y, s.y[i]); };
  for (size_t i = 1; i < s.x.size(); ++i) {
    if (!Finite(s.x[i - 1], s.y[i - 1]) || !Finite(s.x[i], s.y[i])) continue;
    double x0 = px(i - 1), y0 = py(i - 1), x1 = px(i), y1 = py(i);
    if (!std::isfinite(x0 + y0 + x1 + y1)) continue;  // axis overflowed
    if (!internal::ClipSegment(area, &x0, &y0, &x1, &y1)) continue;
    image->DrawLine(std::lround(x0), std::lround(y0), std::lround(x1),
                    std::lround(y1), color, 2 * scale);
  }
  for (size_t i = 0; i < s.x.size(); ++i) {
    if (!Finite(s.x[i], s.y[i])) continue;
    const double cx = px(i), cy = py(i);
    const bool inside = cx >= area.x && cx <= area.right() && cy >= area.y &&
                        cy <= area.bottom();  // false for NaN too
    if (!inside) continue;
    internal::FillDisc(image, std::lround(cx), std::lround(cy), 3 * scale,
                       color);
  }
}

void DrawLegend(Image* image, const Rect& area, const LinePlot& plot,
                int scale) {
  std::vector<internal::LegendEntry> entries;
  for (size_t i = 0; i < plot.series.size(); ++i) {
    if (plot.series[i].name.empty()) continue;
    entries.push_back({plot.series[i].name, SeriesColor(i)});
  }
  if (entries.empty()) return;
  const Rect size = internal::LegendSize(entries, scale);
  const Rect box = internal::BestLegendCorner(*image, area, size, scale);
  internal::DrawLegend(image, box, entries, scale,
                       internal::LegendStyle::kLine);
}

}  // namespace

absl::StatusOr<Image> RenderLinePlot(const LinePlot& plot, int width,
                                     int height) {
  RETURN_IF_ERROR(Validate(plot, width, height));
  Range xr, yr;
  DataRanges(plot, &xr, &yr);
  if (xr.empty()) xr = plot.x_log ? Range{1, 10} : Range{0, 1};
  if (yr.empty()) yr = Range{0, 1};
  const Axis x = plot.x_log ? internal::LogAxis(xr.lo, xr.hi)
                            : internal::LinearAxis(xr.lo, xr.hi, {}, {});
  const Axis y = internal::LinearAxis(yr.lo, yr.hi, plot.y_min, plot.y_max);
  const int s = internal::TextScale(width, height);
  // Room for the half of the last x tick label that sticks out.
  const int overhang =
      Image::TextWidth(x.Labels().back(), s) / 2 - internal::Pad(s) + 2;
  const Rect area = internal::PlotArea(
      width, height, s, !plot.title.empty(), y, !plot.y_label.empty(),
      internal::XAxisHeight(s, !plot.x_label.empty()), std::max(0, overhang));
  RETURN_IF_ERROR(internal::CheckPlotArea(area));
  Image image(width, height);
  internal::DrawTitle(&image, s, plot.title);
  internal::DrawYAxis(&image, area, s, y, plot.y_label);
  internal::DrawXAxis(&image, area, s, x, plot.x_label);
  for (size_t i = 0; i < plot.series.size(); ++i) {
    DrawSeries(&image, area, x, y, plot.series[i], SeriesColor(i), s);
  }
  internal::DrawBorder(&image, area);
  DrawLegend(&image, area, plot, s);
  return image;
}

absl::Status WritePlotPng(const std::string& path, const LinePlot& plot,
                          int width, int height) {
  ASSIGN_OR_RETURN(const Image image, RenderLinePlot(plot, width, height));
  return WritePng(path, image);
}

}  // namespace actioncache::report
