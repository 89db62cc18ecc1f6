// A 5 x 9 bitmap font for ASCII 32-126 and six symbols (our own design, see bitmap_font.cpp), used by the plotting
// code. Cell: kGlyphWidth columns, kGlyphHeight rows; row 0 is the top, capitals fill rows 0-6 and
// the baseline lies under row 6; rows 7-8 are descenders. Characters are advanced by kGlyphAdvance
// columns. Thread safety: the table is built once (thread-safe static) and read-only.
#pragma once

#include <cstdint>

namespace weft::plot {

inline constexpr int kGlyphWidth = 5;
inline constexpr int kGlyphHeight = 9;
inline constexpr int kGlyphCapHeight = 7;
inline constexpr int kGlyphAdvance = 6;

// Symbols beyond ASCII, reached from UTF-8 text by the plot code (U+00B0, U+03B8, U+03C6, U+03C0,
// U+00B5, U+03BB).
inline constexpr int kGlyphDegree = 127, kGlyphTheta = 128, kGlyphPhi = 129, kGlyphPi = 130,
                     kGlyphMu = 131, kGlyphLambda = 132, kGlyphLast = 132;

// Whether cell (x, y) of glyph code c is ink; codes outside 32..kGlyphLast draw as '?'.
bool GlyphPixel(int c, int x, int y);

// The glyph code of a Unicode code point: ASCII as is, the symbols above, anything else '?'.
int GlyphForCodePoint(uint32_t cp);

}  // namespace weft::plot
