// Prism pairs into hexes: two accepted prisms sharing a lateral quad whose union is a hex (the
// shared quad is the hex's diagonal plane), merged best first when the hex is good enough.
#pragma once

#include <cstddef>

#include "recombine_candidate.h"
#include "recombine_state.h"

namespace hc {

// Returns the number of hexes made; adds rule rejections to *rejected.
std::size_t merge_prism_pairs(RecombineState& st, const ShapeLimits& lim, std::size_t* rejected);

}  // namespace hc
