// Guarded local optimisation of node positions: each candidate node moves to raise the minimum
// scaled Jacobian of the elements around it (centroid step, then steepest ascent of that minimum
// with backtracking), and a move is kept only when that minimum rises. So no element gets worse
// than the worst element around the moved node was, and inverted elements are untangled where a
// single node can do it. Nodes on a surface stay on it through a caller-given constraint.
#pragma once

#include <array>
#include <cstddef>
#include <functional>
#include <vector>

#include "mesh/mesh.h"

namespace hc {

struct ImproveOptions {
  int sweeps = 6;
  // Nodes with an element below this scaled Jacobian are optimised.
  double target = 0.35;
  int ascent_steps = 3;  // steepest-ascent iterations per node and sweep
  // No element type's worst gets worse: a move may lower an element only while it stays above
  // the worst of its type at the start (else a hex may fall below every other hex while the tet
  // that is the node's worst rises).
  bool keep_type_minima = false;
  // No edge may get shorter than this fraction of its length at the start (0: no bound). The
  // scaled Jacobian does not see edge lengths: left to it, the moves may shrink an edge towards
  // zero and leave a flat element with good corners.
  double min_edge_ratio = 0;
};

struct ImproveStats {
  std::size_t candidates = 0, moves = 0;  // candidates of the first sweep; accepted moves of all
  double min_before = 0, min_after = 0;   // mesh minimum scaled Jacobian
};

// Maps a trial position of node v onto where v may be (its surface, its feature curve, or v's
// current position for a fixed node); the identity for free interior nodes. Called from several
// threads at once (for nodes that share no element), so it must not write shared state.
using NodeConstraint = std::function<Vec3(std::size_t v, const Vec3& p)>;

// movable[v]: whether v may move at all. Linear elements only (corner nodes are all nodes).
// Runs on every core; the moves are those of one thread sweeping the nodes in ascending order.
// q: when given and of one value per element, the elements' minimum scaled Jacobians as they
// stand (element_min_scaled_jacobians(m), saving that pass), else they are computed; on return,
// those after the moves, bit for bit what element_min_scaled_jacobians would give.
ImproveStats improve_nodes(Mesh& m, const std::vector<char>& movable, const NodeConstraint& constrain,
                           const ImproveOptions& opt = {}, std::vector<double>* q = nullptr);

// Minimum scaled Jacobian of each element (global id order).
std::vector<double> element_min_scaled_jacobians(const Mesh& m);

// The worst scaled Jacobian of each element type (1 where there is none).
std::array<double, kNumElemTypes> type_minima(const Mesh& m);

}  // namespace hc
