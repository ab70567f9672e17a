#include "chart_frame.h"

#include <algorithm>
#include <cmath>

#include "absl/strings/str_cat.h"
#include "actioncache/report/plot.h"

namespace actioncache::report::internal {
namespace {

int Round(double v) { return static_cast<int>(std::lround(v)); }

int TickLength(int scale) { return 4 * scale; }
int LabelGap(int scale) { return 3 * scale; }
// Between the x tick labels and the x axis label.
int TitleGap(int scale) { return 4 * scale; }

int TitleScale(int width, int scale, const std::string& title) {
  const bool fits =
      Image::TextWidth(title, 2 * scale) <= width - 2 * Pad(scale);
  return fits ? 2 * scale : scale;
}

}  // namespace

absl::Status CheckChartSize(int width, int height) {
  if (width >= kMinChartWidth && height >= kMinChartHeight) {
    return absl::OkStatus();
  }
  return absl::InvalidArgumentError(
      absl::StrCat("chart size ", width, "x", height, " is under the minimum ",
                   kMinChartWidth, "x", kMinChartHeight));
}

absl::Status CheckYRange(std::optional<double> y_min,
                         std::optional<double> y_max) {
  if ((y_min && !std::isfinite(*y_min)) || (y_max && !std::isfinite(*y_max))) {
    return absl::InvalidArgumentError("y_min and y_max must be finite");
  }
  if (y_min && y_max && !(*y_min < *y_max)) {
    return absl::InvalidArgumentError(
        absl::StrCat("y_min ", *y_min, " must be below y_max ", *y_max));
  }
  return absl::OkStatus();
}

absl::Status CheckPlotArea(const Rect& area) {
  if (area.w >= 20 && area.h >= 20) return absl::OkStatus();
  return absl::InvalidArgumentError(absl::StrCat(
      "labels leave a ", area.w, "x", area.h, " plot area; enlarge the chart"));
}

Rect PlotArea(int width, int height, int scale, bool has_title, const Axis& y,
              bool has_y_label, int bottom, int right) {
  const int pad = Pad(scale);
  int label_width = 0;
  for (const std::string& l : y.Labels()) {
    label_width = std::max(label_width, Image::TextWidth(l, scale));
  }
  Rect area;
  area.y = pad + (has_title ? 2 * Image::TextHeight(scale) + pad : 0);
  area.x = pad + (has_y_label ? Image::TextHeight(scale) + pad : 0) +
           label_width + LabelGap(scale) + TickLength(scale);
  area.w = width - area.x - pad - right;
  area.h = height - area.y - bottom;
  return area;
}

int XAxisHeight(int scale, bool has_x_label) {
  const int labels =
      TickLength(scale) + LabelGap(scale) + Image::TextHeight(scale);
  const int title =
      has_x_label ? TitleGap(scale) + Image::TextHeight(scale) : 0;
  return labels + title + Pad(scale);
}

void DrawTitle(Image* image, int scale, const std::string& title) {
  if (title.empty()) return;
  const int s = TitleScale(image->width(), scale, title);
  const int w = Image::TextWidth(title, s);
  image->DrawText((image->width() - w) / 2, Pad(scale), title, kBlack, s);
}

void DrawYAxis(Image* image, const Rect& area, int scale, const Axis& y,
               const std::string& label) {
  const std::vector<std::string> labels = y.Labels();
  for (size_t i = 0; i < y.ticks.size(); ++i) {
    const int py = Round(PixelY(area, y, y.ticks[i]));
    if (py > area.y && py < area.bottom()) {
      image->DrawLine(area.x + 1, py, area.right() - 1, py, kGridColor);
    }
    image->FillRect(area.x - TickLength(scale), py, TickLength(scale), scale,
                    kBlack);
    const int tx = area.x - TickLength(scale) - LabelGap(scale) -
                   Image::TextWidth(labels[i], scale);
    image->DrawText(tx, py - Image::CapHeight(scale) / 2, labels[i], kBlack,
                    scale);
  }
  if (label.empty()) return;
  const int tw = Image::TextWidth(label, scale);
  image->DrawText(Pad(scale), area.y + (area.h - tw) / 2, label, kBlack, scale,
                  /*vertical=*/true);
}

void DrawXAxis(Image* image, const Rect& area, int scale, const Axis& x,
               const std::string& label) {
  const std::vector<std::string> labels = x.Labels();
  const int below = area.bottom() + 1;
  for (size_t i = 0; i < x.ticks.size(); ++i) {
    const int px = Round(PixelX(area, x, x.ticks[i]));
    if (px > area.x && px < area.right()) {
      image->DrawLine(px, area.y + 1, px, area.bottom() - 1, kGridColor);
    }
    image->FillRect(px, below, scale, TickLength(scale), kBlack);
    const int tw = Image::TextWidth(labels[i], scale);
    image->DrawText(px - tw / 2, below + TickLength(scale) + LabelGap(scale),
                    labels[i], kBlack, scale);
  }
  if (label.empty()) return;
  const int tw = Image::TextWidth(label, scale);
  const int ty = below + TickLength(scale) + LabelGap(scale) +
                 Image::TextHeight(scale) + TitleGap(scale);
  image->DrawText(area.x + (area.w - tw) / 2, ty, label, kBlack, scale);
}

void DrawBorder(Image* image, const Rect& area) {
  image->DrawLine(area.x, area.y, area.right(), area.y, kBlack);
  image->DrawLine(area.x, area.bottom(), area.right(), area.bottom(), kBlack);
  image->DrawLine(area.x, area.y, area.x, area.bottom(), kBlack);
  image->DrawLine(area.right(), area.y, area.right(), area.bottom(), kBlack);
}

void FillDisc(Image* image, int cx, int cy, int radius, Rgb color) {
  for (int dy = -radius; dy <= radius; ++dy) {
    for (int dx = -radius; dx <= radius; ++dx) {
      if (dx * dx + dy * dy <= radius * radius + radius) {
        image->Set(cx + dx, cy + dy, color);
      }
    }
  }
}

}  // namespace actioncache::report::internal
