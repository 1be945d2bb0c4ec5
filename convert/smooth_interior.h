// Guarded smoothing of the converted mesh: only interior nodes move (a node is interior when every
// face around it is shared by two of its elements), and each move is kept only if it raises the
// minimum scaled Jacobian of the elements around the node, so no element inverts and the mesh
// minimum never drops. Only nodes with a poor incident element are touched (see SmoothOptions).
// Each try is a step up the gradient of a soft minimum of the node's worst corners' scaled
// Jacobians, halved until the minimum rises (a Laplacian move, tried too at first, raised the
// mesh minimum less on the samples for the same time).
//
// The candidates are coloured greedily (no two of one colour share an element), and the nodes of
// one colour move in parallel: their moves are independent, so the result is the same for any
// thread count.
#pragma once

#include <cstddef>

#include "mesh/mesh.h"

namespace hc::conv {

struct SmoothOptions {
  int sweeps = 6;
  // Nodes with an incident element below min(cap, max(target, mesh minimum + focus)) scaled
  // Jacobian are smoothed: the mesh minimum is what matters. On the samples a target of 0.25
  // reaches the same minimum as 0.5 in a third of the time; focus keeps a mesh whose minimum is
  // already above the target improving.
  double target = 0.25, focus = 0.2, cap = 0.5;
};

struct SmoothStats {
  std::size_t candidates = 0, moves = 0;
  double min_sj_before = 1, min_sj_after = 1;
};

SmoothStats smooth_interior(Mesh& m, const SmoothOptions& opt = {});

}  // namespace hc::conv
