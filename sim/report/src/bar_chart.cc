// RenderBarChart: one group per category along the x axis, one bar per
// series in each group, bars from y = 0; category labels horizontal when
// they fit their group, else vertical; the legend right of the plot area,
// where it cannot hide a bar.
#include <algorithm>
#include <cmath>

#include "absl/strings/str_cat.h"
#include "actioncache/common/status_macros.h"
#include "actioncache/report/plot.h"
#include "actioncache/report/png.h"
#include "chart_frame.h"

namespace actioncache::report {
namespace {

using internal::Axis;
using internal::Rect;

absl::Status Validate(const BarChart& chart, int width, int height) {
  RETURN_IF_ERROR(internal::CheckChartSize(width, height));
  RETURN_IF_ERROR(internal::CheckYRange(chart.y_min, chart.y_max));
  for (const BarSeries& s : chart.series) {
    if (s.values.size() != chart.categories.size()) {
      return absl::InvalidArgumentError(
          absl::StrCat("bar series '", s.name, "' has ", s.values.size(),
                       " values for ", chart.categories.size(), " categories"));
    }
  }
  return absl::OkStatus();
}

Axis ValueAxis(const BarChart& chart) {
  double lo = 0, hi = 0;
  for (const BarSeries& s : chart.series) {
    for (double v : s.values) {
      if (!std::isfinite(v)) continue;
      lo = std::min(lo, v);
      hi = std::max(hi, v);
    }
  }
  return internal::LinearAxis(lo, hi, chart.y_min, chart.y_max);
}

// Category labels: horizontal if each fits its group's width, else
// vertical, cut to a third of the image height.
struct CategoryLabels {
  bool vertical = false;
  int max_length = 0;  // pixels along the text
};

CategoryLabels LayoutLabels(const BarChart& chart, int group_width, int height,
                            int scale) {
  CategoryLabels layout;
  for (const std::string& c : chart.categories) {
    layout.max_length = std::max(layout.max_length, Image::TextWidth(c, scale));
  }
  layout.vertical = layout.max_length > group_width - 2 * scale;
  if (layout.vertical)
    layout.max_length = std::min(layout.max_length, height / 3);
  return layout;
}

// `text` shortened with ".." to at most `max_width` pixels.
std::string Fit(std::string text, int max_width, int scale) {
  if (Image::TextWidth(text, scale) <= max_width) return text;
  while (!text.empty() && Image::TextWidth(text + "..", scale) > max_width) {
    text.pop_back();
  }
  return text + "..";
}

void DrawCategoryLabels(Image* image, const Rect& area, const BarChart& chart,
                        const CategoryLabels& layout, double group_width,
                        int scale) {
  const int top = area.bottom() + 1 + 4 * scale;
  for (size_t i = 0; i < chart.categories.size(); ++i) {
    const int mid = area.x + static_cast<int>((i + 0.5) * group_width);
    const std::string text = Fit(chart.categories[i], layout.max_length, scale);
    const int tw = Image::TextWidth(text, scale);
    if (layout.vertical) {
      image->DrawText(mid - Image::TextHeight(scale) / 2, top, text, kBlack,
                      scale, /*vertical=*/true);
    } else {
      image->DrawText(mid - tw / 2, top, text, kBlack, scale);
    }
  }
}

void DrawBars(Image* image, const Rect& area, const Axis& y,
              const BarChart& chart, double group_width) {
  const double clamped_zero = std::clamp(0.0, y.lo, y.hi);
  const double base = internal::PixelY(area, y, clamped_zero);
  const double bar_width =
      0.8 * group_width / std::max<size_t>(1, chart.series.size());
  for (size_t j = 0; j < chart.series.size(); ++j) {
    for (size_t i = 0; i < chart.categories.size(); ++i) {
      const double v = chart.series[j].values[i];
      if (!std::isfinite(v)) continue;
      const double top = internal::PixelY(area, y, std::clamp(v, y.lo, y.hi));
      const int x0 =
          static_cast<int>(area.x + (i + 0.1) * group_width + j * bar_width);
      const int x1 = static_cast<int>(area.x + (i + 0.1) * group_width +
                                      (j + 1) * bar_width);
      const int y0 = static_cast<int>(std::lround(std::min(top, base)));
      const int y1 = static_cast<int>(std::lround(std::max(top, base)));
      // A 1-pixel gap keeps neighbouring bars apart.
      const int w = std::max(1, x1 - x0 - (x1 - x0 > 3 ? 1 : 0));
      image->FillRect(x0, y0, w, y1 - y0 + 1, SeriesColor(j));
    }
  }
  if (y.lo < 0 && y.hi > 0) {
    const int zero = static_cast<int>(std::lround(base));
    image->DrawLine(area.x, zero, area.right(), zero, kBlack);
  }
}

std::vector<internal::LegendEntry> Entries(const BarChart& chart) {
  std::vector<internal::LegendEntry> entries;
  for (size_t j = 0; j < chart.series.size(); ++j) {
    if (chart.series[j].name.empty()) continue;
    entries.push_back({chart.series[j].name, SeriesColor(j)});
  }
  return entries;
}

}  // namespace

absl::StatusOr<Image> RenderBarChart(const BarChart& chart, int width,
                                     int height) {
  RETURN_IF_ERROR(Validate(chart, width, height));
  const int s = internal::TextScale(width, height);
  const Axis y = ValueAxis(chart);
  const std::vector<internal::LegendEntry> entries = Entries(chart);
  const Rect legend = internal::LegendSize(entries, s);
  const int right = entries.empty() ? 0 : legend.w + internal::Pad(s);
  // The width does not depend on the bottom margin; lay out labels first.
  const Rect probe = internal::PlotArea(width, height, s, !chart.title.empty(),
                                        y, !chart.y_label.empty(), 0, right);
  const double group_width = static_cast<double>(probe.w) /
                             std::max<size_t>(1, chart.categories.size());
  const CategoryLabels labels =
      LayoutLabels(chart, static_cast<int>(group_width), height, s);
  const int label_height =
      labels.vertical ? labels.max_length : Image::TextHeight(s);
  const Rect area = internal::PlotArea(
      width, height, s, !chart.title.empty(), y, !chart.y_label.empty(),
      4 * s + label_height + internal::Pad(s), right);
  RETURN_IF_ERROR(internal::CheckPlotArea(area));
  Image image(width, height);
  internal::DrawTitle(&image, s, chart.title);
  internal::DrawYAxis(&image, area, s, y, chart.y_label);
  DrawBars(&image, area, y, chart, group_width);
  DrawCategoryLabels(&image, area, chart, labels, group_width, s);
  internal::DrawBorder(&image, area);
  if (!entries.empty()) {
    Rect box = legend;
    box.x = area.right() + internal::Pad(s);
    box.y = area.y;
    internal::DrawLegend(&image, box, entries, s,
                         internal::LegendStyle::kSwatch);
  }
  return image;
}

absl::Status WriteBarChartPng(const std::string& path, const BarChart& chart,
                              int width, int height) {
  ASSIGN_OR_RETURN(const Image image, RenderBarChart(chart, width, height));
  return WritePng(path, image);
}

}  // namespace actioncache::report
