// Joint optimisation of the nodes around each of the worst elements. Why: improve_nodes moves
// one node at a time and stops where every node of a poor element holds some corner at the
// minimum (a template's cap child whose four worst corners sit at different nodes); only a
// move of several nodes together can raise them all. Here the free nodes of a poor element
// (and of the elements around it, `rings` deep) move together along the steepest ascent of the
// lowest corners' minimum (the shortest vector in the convex hull of their gradients). A step is
// kept only when every corner that moves ends above the patch's minimum, no element falls below
// the worst of its type (or what it was, if lower) and no hex or prism folds inside, so no
// type's worst gets worse and nothing inverts. A patch stops a little above the target.
#pragma once

#include <cstddef>
#include <vector>

#include "mesh/mesh.h"

namespace hc {

struct OptimisePatchOptions {
  double target = 0.2;  // elements below this scaled Jacobian are worked on, worst first
  int rings = 1;        // free nodes: the element's, then this many rings of elements around
  int steps = 200;      // gradient steps per patch
  // Corners this close to the patch minimum count as at it (0.01-0.03 stalled sooner on the
  // samples: the wider active set blocks steps that the corners near the minimum allow).
  double band = 0.005;
};

struct PatchStats {
  std::size_t patches = 0, improved = 0;
  double min_before = 0, min_after = 0;  // mesh minimum scaled Jacobian
};

// movable[v]: whether node v may move (boundary nodes do not). Linear elements only. Serial
// and deterministic (the elements are taken worst first, ties in element order).
// q: as for improve_nodes, the elements' minimum scaled Jacobians as they stand, if of one value
// per element (else computed); on return, those after the moves.
PatchStats optimise_patches(Mesh& m, const std::vector<char>& movable, const OptimisePatchOptions& opt = {},
                            std::vector<double>* q = nullptr);

}  // namespace hc
