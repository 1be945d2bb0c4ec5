// Colours of the viewer: one per element type, and a quality scale for the scaled Jacobian.
#pragma once

#include <array>
#include <cstdint>

#include "mesh/mesh.h"

namespace hc {

using Rgb = std::array<std::uint8_t, 3>;

enum class ColourBy { Type, Quality };

// Hex blue, prism orange, tet green, pyramid magenta (quadratic types as their linear type).
Rgb type_colour(ElemType t);

// Scaled Jacobian 0 (red) .. 0.5 (yellow) .. 1 (blue); at or below 0 (inverted) dark purple.
Rgb quality_colour(double scaled_jacobian);
inline constexpr Rgb kInvertedColour{90, 20, 110};

}  // namespace hc
