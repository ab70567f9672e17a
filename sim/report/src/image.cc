#include "actioncache/report/image.h"

#include <algorithm>
#include <cstdlib>

#include "font5x7.h"

namespace actioncache::report {

Image::Image(int width, int height, Rgb background)
    : width_(std::max(0, width)), height_(std::max(0, height)) {
  pixels_.resize(static_cast<size_t>(width_) * height_ * 3);
  for (size_t i = 0; i < pixels_.size(); i += 3) {
    pixels_[i] = background.r;
    pixels_[i + 1] = background.g;
    pixels_[i + 2] = background.b;
  }
}

void Image::Set(int x, int y, Rgb color) {
  if (x < 0 || y < 0 || x >= width_ || y >= height_) return;
  uint8_t* p = &pixels_[(static_cast<size_t>(y) * width_ + x) * 3];
  p[0] = color.r;
  p[1] = color.g;
  p[2] = color.b;
}

Rgb Image::Get(int x, int y) const {
  const uint8_t* p = &pixels_[(static_cast<size_t>(y) * width_ + x) * 3];
  return {p[0], p[1], p[2]};
}

void Image::FillRect(int x, int y, int w, int h, Rgb color) {
  const int x0 = std::max(x, 0), x1 = std::min(x + w, width_);
  const int y0 = std::max(y, 0), y1 = std::min(y + h, height_);
  for (int yy = y0; yy < y1; ++yy) {
    for (int xx = x0; xx < x1; ++xx) Set(xx, yy, color);
  }
}

void Image::DrawLine(int x0, int y0, int x1, int y1, Rgb color, int thickness) {
  const int t = std::max(1, thickness);
  const int offset = (t - 1) / 2;
  const int dx = std::abs(x1 - x0), sx = x0 < x1 ? 1 : -1;
  const int dy = -std::abs(y1 - y0), sy = y0 < y1 ? 1 : -1;
  int err = dx + dy;
  while (true) {
    if (t == 1) {
      Set(x0, y0, color);
    } else {
      FillRect(x0 - offset, y0 - offset, t, t, color);
    }
    if (x0 == x1 && y0 == y1) break;
    const int e2 = 2 * err;
    if (e2 >= dy) {
      err += dy;
      x0 += sx;
    }
    if (e2 <= dx) {
      err += dx;
      y0 += sy;
    }
  }
}

void Image::DrawGlyph(int x, int y, int index, Rgb color, int scale,
                      bool vertical) {
  const uint8_t* columns = font::Glyph(index);
  for (int col = 0; col < kGlyphWidth; ++col) {
    for (int row = 0; row < kGlyphHeight; ++row) {
      if (((columns[col] >> row) & 1) == 0) continue;
      // Turned counter-clockwise: glyph columns run upwards from (x, y),
      // glyph rows run rightwards.
      const int px = vertical ? x + row * scale : x + col * scale;
      const int py = vertical ? y - (col + 1) * scale : y + row * scale;
      FillRect(px, py, scale, scale, color);
    }
  }
}

void Image::DrawText(int x, int y, std::string_view text, Rgb color, int scale,
                     bool vertical) {
  const int s = std::max(1, scale);
  const std::vector<int> glyphs = font::GlyphIndices(text);
  // Vertical text starts at the bottom of its box.
  int pen = vertical ? y + TextWidth(text, s) : x;
  for (int g : glyphs) {
    if (vertical) {
      DrawGlyph(x, pen, g, color, s, true);
      pen -= kAdvance * s;
    } else {
      DrawGlyph(pen, y, g, color, s, false);
      pen += kAdvance * s;
    }
  }
}

int Image::TextWidth(std::string_view text, int scale) {
  const int n = static_cast<int>(font::GlyphIndices(text).size());
  // The trailing spacing column of the last glyph is not part of the text.
  return n == 0 ? 0 : (n * kAdvance - 1) * std::max(1, scale);
}

}  // namespace actioncache::report
