// Guarded smoothing of the converted mesh: only nodes off the boundary move, each move is kept only
// if it raises the minimum scaled Jacobian of the elements around the node, so no element inverts
// and the mesh minimum never drops. Nodes whose elements are already good are left alone. The
// sweep is sequential in node order, so the result does not depend on the thread count.
#pragma once

#include <cstddef>

#include "mesh/mesh.h"

namespace hc::conv {

struct SmoothOptions {
  int sweeps = 4;
  double target = 0.5;  // nodes with an incident element below this scaled Jacobian are smoothed
};

struct SmoothStats {
  std::size_t candidates = 0, moves = 0;
  double min_sj_before = 1, min_sj_after = 1;
};

SmoothStats smooth_interior(Mesh& m, const SmoothOptions& opt = {});

}  // namespace hc::conv
