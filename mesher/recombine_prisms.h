// Prisms made of three tets (Yamakawa and Shimada 2008): a middle tet and two of its face
// neighbours whose union is a prism.
#pragma once

#include <vector>

#include "recombine_candidate.h"
#include "tet_adjacency.h"

namespace hc {

// Every well-shaped prism made of three tets; `usable` (per tet, may be empty) leaves out tets
// already taken.
std::vector<Candidate> find_prism_candidates(const TetAdjacency& adj, const ShapeLimits& lim,
                                             const std::vector<char>& usable);

}  // namespace hc
