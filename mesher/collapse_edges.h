// Edge contraction for the tets that flips and node moves leave poor: one node of an edge of
// the tet is merged into the other, so the tets around the edge vanish and the other elements
// around the removed node take the kept node instead (Klingner and Shewchuk's edge contraction).
//
// Why: the worst tets left after flipping have all four nodes on the surface, often with a short
// edge where the boundary turns sharply (a thin ridge, a fold the boundary layer stays out of).
// No flip may change their boundary faces and no boundary node may leave the surface; merging a
// node along a boundary edge removes such a tet while the boundary stays on the surface.
//
// A contraction is taken only when it raises the worst scaled Jacobian of the elements it
// changes, lowers no element type's worst, inverts or folds nothing, and keeps the mesh
// conformal and manifold (the link condition); a boundary node is merged only along a boundary
// edge, a node on a sharp boundary edge only along that edge, a corner never, and the removed
// boundary node must lie within max_boundary_move of the new boundary.
#pragma once

#include <cstddef>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "mesh/mesh.h"

namespace hc {

class TriangleSearch;

struct CollapseOptions {
  // Tets below this scaled Jacobian are worked on.
  double target = 0.25;
  // Boundary edges whose faces' normals differ by more than this (degrees) are sharp.
  double feature_angle_deg = 60;
  // A boundary node is removed only if its position is within this distance of the boundary
  // without it (0: boundary nodes are never removed).
  double max_boundary_move = 0;
  // The surface the boundary stands for. When given, the boundary faces a boundary node's
  // removal makes must also lie within max_boundary_move of it (at their centres and edge
  // midpoints): the removed node is on the input, the faces that replace its own need not be.
  const Surface* input = nullptr;
  // A search over input built by the caller (and shared with other stages); else built here
  // when first needed.
  const TriangleSearch* input_search = nullptr;
  // A contraction must raise the worst scaled Jacobian of the elements it changes by this.
  double min_gain = 1e-3;
  int passes = 3;
};

struct CollapseReport {
  std::size_t candidates = 0;  // tets below the target at the start
  std::size_t collapses = 0, boundary_collapses = 0;
  std::size_t elements_removed = 0;
  std::size_t prisms_hexes_changed = 0;  // times a prism or hex took the kept node
  double min_tet_before = 1, min_tet_after = 1;  // worst tet scaled Jacobian (1 when there is no tet)
  nlohmann::json to_json() const;
};

// A conformal linear mesh without pyramids. Contracts in place: removed nodes are dropped and
// the others renumbered in order; each block keeps the order of its surviving elements.
// q: when given, on return the elements' minimum scaled Jacobians (global id order), bit for bit
// what element_min_scaled_jacobians would give (for improve_nodes, saving that pass).
void collapse_edges(Mesh& m, const CollapseOptions& opt = {}, CollapseReport* report = nullptr,
                    std::vector<double>* q = nullptr);

}  // namespace hc
