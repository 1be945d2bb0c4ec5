// Hexes made of tets: every set of tets whose union is a hexahedron (any 5-, 6- or 7-tet
// decomposition, found from the tet faces rather than from a pattern table).
#pragma once

#include <vector>

#include "recombine_candidate.h"
#include "tet_adjacency.h"

namespace hc {

// Candidate faces are pairs of mesh triangles sharing an edge that pass quad_shape_ok; a hex is
// six candidate faces closing a cube graph whose enclosed tets fill it exactly (bind_candidate).
// Each hex appears once, with its quality.
std::vector<Candidate> find_hex_candidates(const TetAdjacency& adj, const ShapeLimits& lim);

}  // namespace hc
