// Interior-node optimisation for small element sets (one template): raise the minimum scaled
// Jacobian (the paper's per-corner measure) while never letting any corner Jacobian drop to <= 0.
#pragma once

#include <array>
#include <cstdint>
#include <span>
#include <vector>

#include "mesh/mesh.h"

namespace hc {

// One element corner: the corner node and its three neighbours in corner-triple order.
using CornerIds = std::array<std::int32_t, 4>;

std::vector<CornerIds> element_corners(std::span<const ElementBlock> blocks);

// For each node the corners that use it, in CSR form: corners of node i are
// items[begin[i] .. begin[i+1]).
struct NodeCorners {
  std::vector<std::int32_t> begin, items;
};
NodeCorners node_corners(std::span<const CornerIds> corners, std::size_t num_nodes);

double corner_sj(const CornerIds& c, std::span<const Vec3> x);
double min_corner_sj(std::span<const CornerIds> corners, std::span<const Vec3> x);

// Local sweeps: each free node whose corners fall below `target` moves along the gradient of a
// soft minimum of its corners' scaled Jacobians; a move is kept only when it raises the true
// minimum over those corners. So the global minimum never decreases, and a valid set stays valid
// (an invalid one is untangled as far as the moves allow). Returns the final minimum.
double improve_nodes_local(std::vector<Vec3>& x, std::span<const CornerIds> corners, const NodeCorners& nc,
                           std::span<const char> is_free, double target, int max_sweeps);

// Offline optimisation of a reference template: soft-min continuation with L-BFGS and a line
// search that rejects any step making a corner Jacobian <= 0, then local polishing of the true
// minimum. x must be valid on entry. Returns the final minimum scaled Jacobian.
double maximise_min_sj(std::vector<Vec3>& x, std::span<const CornerIds> corners, std::span<const char> is_free);

}  // namespace hc
