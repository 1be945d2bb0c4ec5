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
struct NodeCornersView {
  std::span<const std::int32_t> begin, items;
  NodeCornersView(std::span<const std::int32_t> b, std::span<const std::int32_t> i) : begin(b), items(i) {}
  NodeCornersView(const NodeCorners& nc) : begin(nc.begin), items(nc.items) {}  // NOLINT: implicit by design
};
NodeCorners node_corners(std::span<const CornerIds> corners, std::size_t num_nodes);

double corner_sj(const CornerIds& c, std::span<const Vec3> x);
// The same and its gradient with respect to each of the four nodes (g[k] for node c[k]).
double corner_sj_and_grad(const CornerIds& c, std::span<const Vec3> x, Vec3 g[4]);
double min_corner_sj(std::span<const CornerIds> corners, std::span<const Vec3> x);

// Local sweeps: each free node whose corners fall below min(target, current global minimum +
// focus) moves along the gradient of a
// soft minimum of its corners' scaled Jacobians; a move is kept only when it raises the true
// minimum over those corners. So the global minimum never decreases, and a valid set stays valid
// (an invalid one is untangled as far as the moves allow). Returns the final minimum.
double improve_nodes_local(std::vector<Vec3>& x, std::span<const CornerIds> corners, NodeCornersView nc,
                           std::span<const char> is_free, double target, double focus, int max_sweeps);

// What the reference optimisation balances against the scaled Jacobian: every term below is a
// "quality" compared with corner scaled Jacobians, and the minimum of all of them is maximised.
struct ReferenceTargets {
  // Corner edge-length ratio term: ratio_weight * (shortest / longest edge at the corner);
  // keeps edges from collapsing (the scaled Jacobian alone is blind to edge lengths).
  double ratio_weight = 1.6;
  // Quad warp term, for each diagonal split of each quad face with a free node:
  // warp_level - warp_slope * (angle_deg - warp_start_deg), so it binds only past warp_start_deg.
  double warp_start_deg = 22, warp_slope = 0.02, warp_level = 0.5;
  // L-BFGS iterations per soft-min sharpness stage, and polishing sweeps.
  int iterations = 300, polish_sweeps = 400;
};

// Offline optimisation of a reference template: soft-min continuation with L-BFGS and a line
// search that rejects any step making a corner Jacobian <= 0, then local polishing of the true
// minimum. On a tangled x (some corner <= 0) no step lowers the minimum scaled Jacobian, so it
// untangles as far as it can. Returns the final minimum scaled Jacobian.
double maximise_min_sj(std::vector<Vec3>& x, std::span<const ElementBlock> blocks, std::span<const char> is_free,
                       const ReferenceTargets& targets = {});

}  // namespace hc
