// A tiny built-in 5x9 bitmap font (printable ASCII) for on-screen text; no font dependency.
#pragma once

#include <array>
#include <cstdint>
#include <string_view>

namespace hc {

inline constexpr int kGlyphWidth = 5;    // pixels of a glyph's bitmap
inline constexpr int kGlyphRows = 9;     // rows 0..6 body, 7..8 descenders
inline constexpr int kGlyphAdvance = 6;  // horizontal step per character
inline constexpr int kLineHeight = 11;   // vertical step per line

// Rows of the glyph for c, top to bottom; bit 4 is the leftmost column. Unknown characters get '?'.
const std::array<std::uint8_t, kGlyphRows>& glyph(char c);

// Width in font pixels of the longest line of s (lines split at '\n').
int text_width(std::string_view s);

}  // namespace hc
