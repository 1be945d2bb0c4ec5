// The section-4 rules that depend on the final neighbourhood of prisms, enforced by breaking
// prisms back into their tets: every prism quad wholly shared with one hex/prism quad or wholly
// exposed, and no prism chain whose two ends sit on hex quads with different carried diagonals.
#pragma once

#include <cstddef>

#include "recombine_state.h"

namespace hc {

// Returns the number of prisms broken.
std::size_t enforce_prism_requirements(RecombineState& st);

}  // namespace hc
