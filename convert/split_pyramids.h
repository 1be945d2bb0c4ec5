// Each pyramid becomes two tets along a base diagonal, so that the quad it sat on meets two
// triangles: a T face the hex templates absorb. Pyramids sharing their base choose together.
#pragma once

#include "convert/work_mesh.h"

namespace hc::conv {

// Replaces every pyramid of w in place (the first tet takes the pyramid's slot, the second is
// appended). A base touching triangles of tets or prisms splits along their edge; otherwise the diagonal maximises the minimum scaled Jacobian of the resulting tets (over both
// pyramids when two share the base); ties take the diagonal through the smallest node id.
// Returns the number of pyramids split; adds to w.volume_change what the split adds (non-zero only
// for a non-planar base split along 1-3, since a pyramid's volume is taken along 0-2).
std::size_t split_pyramids(WorkMesh& w);

}  // namespace hc::conv
