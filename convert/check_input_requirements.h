// The input rules of section 4, checked on the working mesh, with local legalisation:
// - an element whose corner Jacobians are all negative is re-oriented;
// - a prism whose quad touches triangles or shares three nodes with another quad (sec. 4.2), and
//   one hex of a pair that shares three nodes but not the diagonal (Fig. 18), are split into tets
//   around their centroid, each quad along the diagonal its contacts impose (else the one through
//   its smallest node id, which a neighbour split the same way also picks);
// - a prism sharing a quad with a split cell now meets its triangles, so it is split in the same
//   round along the same diagonal (the repair spreads through quad-connected prisms);
// - what cannot be repaired (mixed-sign or zero Jacobians, non-manifold or overlapping faces) or
//   what the user asked not to repair throws hc::Error(BadInput) naming the rule and the input
//   element ids.
#pragma once

#include <string>
#include <vector>

#include "convert/assign_face_patterns.h"
#include "convert/work_mesh.h"

namespace hc::conv {

struct LegalisedCase {
  Rule rule;
  std::vector<std::int32_t> elements;  // input element ids (0-based global)
  std::string action;                  // what was done
};

// Orientation pass (run before the pyramid split): flips inside-out cells, throws on the others.
void check_orientation(WorkMesh& w, bool legalise, std::vector<LegalisedCase>& log);

// Contact rules: analyses, legalises and re-analyses until the mesh is admissible. Returns the
// final analysis of the (possibly modified) mesh.
FaceAnalysis check_input_requirements(WorkMesh& w, bool legalise, std::vector<LegalisedCase>& log,
                                      int threads = 0);

// Splits cell c into tets around its centroid (each quad face along `diag` of that face when set,
// else through its smallest node id; the diagonals used go to *used when given). Returns false,
// leaving w unchanged, if a tet would not be positive.
bool tetrahedralise_cell(WorkMesh& w, std::size_t c, const FaceAnalysis& fa, std::array<Edge, 6>* used = nullptr);

}  // namespace hc::conv
