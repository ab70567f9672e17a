// The legend box and the series palette.
#include <algorithm>
#include <array>

#include "actioncache/report/plot.h"
#include "chart_frame.h"

namespace actioncache::report {

Rgb SeriesColor(size_t index) {
  // Tableau 10: distinct in hue and lightness, readable on white.
  static constexpr std::array<Rgb, 10> kPalette = {{{31, 119, 180},
                                                    {255, 127, 14},
                                                    {44, 160, 44},
                                                    {214, 39, 40},
                                                    {148, 103, 189},
                                                    {140, 86, 75},
                                                    {227, 119, 194},
                                                    {127, 127, 127},
                                                    {188, 189, 34},
                                                    {23, 190, 207}}};
  return kPalette[index % kPalette.size()];
}

namespace internal {
namespace {

int Inset(int scale) { return 5 * scale; }
int RowHeight(int scale) { return Image::TextHeight(scale) + 5 * scale; }
int KeyWidth(int scale) { return 22 * scale; }

// Pixels in `box` that data drew on (neither background nor grid).
int CoveredPixels(const Image& image, const Rect& box) {
  int covered = 0;
  for (int y = std::max(0, box.y);
       y <= std::min(box.bottom(), image.height() - 1); ++y) {
    for (int x = std::max(0, box.x);
         x <= std::min(box.right(), image.width() - 1); ++x) {
      const Rgb c = image.Get(x, y);
      covered += c != kWhite && c != kGridColor;
    }
  }
  return covered;
}

}  // namespace

Rect LegendSize(const std::vector<LegendEntry>& entries, int scale) {
  int name_width = 0;
  for (const LegendEntry& e : entries) {
    name_width = std::max(name_width, Image::TextWidth(e.name, scale));
  }
  Rect size;
  size.w = 2 * Inset(scale) + KeyWidth(scale) + Inset(scale) + name_width;
  size.h = Inset(scale) + static_cast<int>(entries.size()) * RowHeight(scale);
  return size;
}

Rect BestLegendCorner(const Image& image, const Rect& area, Rect size,
                      int scale) {
  const int m = Inset(scale) + 1;
  const int left = area.x + m, right = area.right() - m - size.w + 1;
  const int top = area.y + m, bottom = area.bottom() - m - size.h + 1;
  // Preference order on ties: top-right, top-left, bottom-right,
  // bottom-left.
  const int xs[4] = {right, left, right, left};
  const int ys[4] = {top, top, bottom, bottom};
  Rect best = size;
  int best_covered = -1;
  for (int i = 0; i < 4; ++i) {
    Rect box = size;
    box.x = xs[i];
    box.y = ys[i];
    const int covered = CoveredPixels(image, box);
    if (best_covered < 0 || covered < best_covered) {
      best = box;
      best_covered = covered;
    }
  }
  return best;
}

void DrawLegend(Image* image, const Rect& box,
                const std::vector<LegendEntry>& entries, int scale,
                LegendStyle style) {
  image->FillRect(box.x, box.y, box.w, box.h, kWhite);
  image->DrawLine(box.x, box.y, box.right(), box.y, kLegendBorder);
  image->DrawLine(box.x, box.bottom(), box.right(), box.bottom(),
                  kLegendBorder);
  image->DrawLine(box.x, box.y, box.x, box.bottom(), kLegendBorder);
  image->DrawLine(box.right(), box.y, box.right(), box.bottom(), kLegendBorder);
  const int key_x = box.x + Inset(scale);
  for (size_t i = 0; i < entries.size(); ++i) {
    const int text_y =
        box.y + Inset(scale) + static_cast<int>(i) * RowHeight(scale);
    const int mid_y = text_y + Image::CapHeight(scale) / 2;
    const Rgb color = entries[i].color;
    if (style == LegendStyle::kLine) {
      image->DrawLine(key_x, mid_y, key_x + KeyWidth(scale) - 1, mid_y, color,
                      2 * scale);
      FillDisc(image, key_x + KeyWidth(scale) / 2, mid_y, 3 * scale, color);
    } else {
      image->FillRect(key_x + 4 * scale, text_y - scale,
                      KeyWidth(scale) - 8 * scale,
                      Image::TextHeight(scale) + 2 * scale, color);
    }
    image->DrawText(key_x + KeyWidth(scale) + Inset(scale), text_y,
                    entries[i].name, kBlack, scale);
  }
}

}  // namespace internal
}  // namespace actioncache::report
