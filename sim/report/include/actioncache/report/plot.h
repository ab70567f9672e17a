// PNG charts for evaluation results: line plots (e.g. hit rate against
// episodes, one series per replacement policy) and grouped bar charts
// (e.g. success rate per configuration). White background, light grey
// grid on nice tick values (ticks.h), a fixed colour palette, markers at
// the data points, a legend box and axis labels in the built-in font.
//
//   report::LinePlot plot;
//   plot.title = "Hit rate vs episodes";
//   plot.x_label = "episode";
//   plot.y_label = "hit rate";
//   plot.y_min = 0;
//   plot.series.push_back({"LRU", {10, 20, 30}, {0.1, 0.3, 0.4}});
//   RETURN_IF_ERROR(report::WritePlotPng("hit_rate.png", plot));
//
// Thread-safety: pure functions (the writers touch only their path).
#ifndef ACTIONCACHE_REPORT_PLOT_H_
#define ACTIONCACHE_REPORT_PLOT_H_

#include <cstddef>
#include <optional>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "actioncache/report/image.h"

namespace actioncache::report {

struct Series {
  std::string name;
  // Same length. A point with a non-finite coordinate is skipped and
  // breaks the line.
  std::vector<double> x, y;
};

struct LinePlot {
  std::string title, x_label, y_label;
  std::vector<Series> series;
  // Fixed y-axis ends; unset ends follow the data out to a nice tick.
  std::optional<double> y_min, y_max;
  // Log10 x axis; every finite x must then be > 0.
  bool x_log = false;
};

struct BarSeries {
  std::string name;
  std::vector<double> values;  // one per category; NaN draws no bar
};

struct BarChart {
  std::string title, y_label;
  std::vector<std::string> categories;  // groups along the x axis
  std::vector<BarSeries> series;        // one bar per group each
  // As for LinePlot; the axis always includes 0, where bars start.
  std::optional<double> y_min, y_max;
};

// Colour of the series at `index`: a palette of ten distinct colours
// (Tableau 10), repeating after the tenth.
Rgb SeriesColor(size_t index);

// Smallest image the charts lay out in.
inline constexpr int kMinChartWidth = 240, kMinChartHeight = 160;

// The chart as an image. InvalidArgument for an image under the minimum
// size, a series whose lengths disagree with its x values (or, for bars,
// with the categories), y_min >= y_max, or x <= 0 on a log axis. Text is
// drawn at scale min(width / 640, height / 420), at least 1. A series
// with an empty name is left out of the legend.
absl::StatusOr<Image> RenderLinePlot(const LinePlot& plot, int width = 640,
                                     int height = 420);
absl::StatusOr<Image> RenderBarChart(const BarChart& chart, int width = 640,
                                     int height = 420);

// Render, then WritePng.
absl::Status WritePlotPng(const std::string& path, const LinePlot& plot,
                          int width = 640, int height = 420);
absl::Status WriteBarChartPng(const std::string& path, const BarChart& chart,
                              int width = 640, int height = 420);

}  // namespace actioncache::report

#endif  // ACTIONCACHE_REPORT_PLOT_H_
