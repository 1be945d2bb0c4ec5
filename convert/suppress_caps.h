// Cap suppression (paper section 5, design note templates.md 6.7): where two face-adjacent hexes
// both put a cap module on their shared face and their core axes are parallel (so the two 2x4
// core slots and the cap F-faces line up), both caps are deleted and the interior B-face and
// F-face nodes of one cap are identified with their mirror nodes in the other (same position
// relative to the shared face), placed at the pair's mean. The two cores then meet in the 2x4
// slot, the neighbouring caps meet in their F-faces, and the two hoops fuse: 10 hexes per R cap
// (16 prisms + 2 hexes per T cap) and the face centre and pipe nodes disappear. The nodes on the
// shared face's edges stay what they are, so the cells around those edges are untouched.
//
// A pair is suppressed only when every corner Jacobian of the two hexes' remaining elements stays
// positive and their minimum scaled Jacobian stays >= 0.1 (or >= what the caps had, if lower); within one hex, caps on adjacent faces (which share an F-face) are never both
// suppressed, so every F-face is merged at most once. Pairs are processed in cell order, so the
// result does not depend on the thread count.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "convert/assign_face_patterns.h"
#include "convert/work_mesh.h"
#include "mesh/mesh.h"

namespace hc::conv {

// m and parent as subdivide_cells() made them (blocks hex, prism, tet; parent per element in that
// order). Removes the suppressed caps' elements from m (and parent), renumbers the merged nodes
// in their elements, moves them; nodes no element uses any more stay in m.nodes. Returns the
// number of cap pairs removed.
std::size_t suppress_caps(Mesh& m, std::vector<std::uint32_t>& parent, const WorkMesh& w, const FaceAnalysis& fa);

}  // namespace hc::conv
