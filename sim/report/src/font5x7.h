// The 5x7 bitmap font behind Image::DrawText.
//
// Thread-safety: immutable data.
#ifndef ACTIONCACHE_REPORT_SRC_FONT5X7_H_
#define ACTIONCACHE_REPORT_SRC_FONT5X7_H_

#include <cstdint>
#include <string_view>
#include <vector>

namespace actioncache::report::font {

// Glyphs for ASCII 32..126 (index c - 32), then kPlusMinusGlyph.
inline constexpr int kNumGlyphs = 96;
inline constexpr int kPlusMinusGlyph = 95;
inline constexpr int kQuestionGlyph = '?' - 32;

// Five column bytes per glyph, left to right; bit r of a column is row r
// from the top: rows 0..6 hold the 5x7 glyph, row 7 the descenders.
const uint8_t* Glyph(int index);

// The glyph indices `text` (UTF-8) draws, one per code point.
std::vector<int> GlyphIndices(std::string_view text);

}  // namespace actioncache::report::font

#endif  // ACTIONCACHE_REPORT_SRC_FONT5X7_H_
