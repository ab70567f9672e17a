// An RGB8 raster with the drawing primitives the charts need: pixels,
// filled rectangles, thick Bresenham lines and text in a built-in 5x7
// bitmap font with one-row descenders (printable ASCII 32..126 and U+00B1
// '±'; any other character draws as '?'), optionally scaled and rotated for
// y-axis labels. Drawing clips silently to the image, so callers may draw
// partly outside.
//
//   report::Image img(200, 100);               // white
//   img.DrawLine(10, 90, 190, 10, {214, 39, 40}, /*thickness=*/2);
//   img.DrawText(10, 5, "hit rate (%)", report::kBlack);
//   RETURN_IF_ERROR(report::WritePng("out.png", img));
#ifndef ACTIONCACHE_REPORT_IMAGE_H_
#define ACTIONCACHE_REPORT_IMAGE_H_

#include <cstdint>
#include <string_view>
#include <vector>

namespace actioncache::report {

struct Rgb {
  uint8_t r = 0, g = 0, b = 0;
  bool operator==(const Rgb& o) const {
    return r == o.r && g == o.g && b == o.b;
  }
  bool operator!=(const Rgb& o) const { return !(*this == o); }
};

inline constexpr Rgb kWhite{255, 255, 255};
inline constexpr Rgb kBlack{0, 0, 0};

// Thread-safety: none internal. Const methods may run concurrently with
// each other; drawing needs exclusive access. Owns its pixels.
class Image {
 public:
  // Font at scale 1: 5 pixels wide, 7 tall plus a descender row, and one
  // column of spacing after each glyph.
  static constexpr int kGlyphWidth = 5, kGlyphHeight = 8, kAdvance = 6;

  // A negative size counts as 0.
  Image(int width, int height, Rgb background = kWhite);

  int width() const { return width_; }
  int height() const { return height_; }
  // Row-major, 3 bytes (R, G, B) per pixel, no padding.
  const std::vector<uint8_t>& pixels() const { return pixels_; }

  // Out-of-bounds writes are ignored.
  void Set(int x, int y, Rgb color);
  // REQUIRES: 0 <= x < width, 0 <= y < height.
  Rgb Get(int x, int y) const;

  void FillRect(int x, int y, int w, int h, Rgb color);
  // Both endpoints included; a thickness t > 1 stamps a t x t square at
  // each Bresenham step, centred on the line.
  void DrawLine(int x0, int y0, int x1, int y1, Rgb color, int thickness = 1);
  // Draws `text` (UTF-8) with its top-left corner at (x, y), each font
  // pixel a scale x scale square. Vertical text reads bottom to top (turned
  // 90 degrees counter-clockwise) and occupies TextHeight wide and
  // TextWidth tall, starting at (x, y) as its top-left corner.
  void DrawText(int x, int y, std::string_view text, Rgb color, int scale = 1,
                bool vertical = false);

  // Extent of `text` drawn horizontally at `scale`, in pixels.
  static int TextWidth(std::string_view text, int scale = 1);
  static int TextHeight(int scale = 1) { return kGlyphHeight * scale; }
  // Height of capitals and digits, without the descender row.
  static int CapHeight(int scale = 1) { return (kGlyphHeight - 1) * scale; }

 private:
  void DrawGlyph(int x, int y, int index, Rgb color, int scale, bool vertical);

  int width_;
  int height_;
  std::vector<uint8_t> pixels_;
};

}  // namespace actioncache::report

#endif  // ACTIONCACHE_REPORT_IMAGE_H_
