// Edge splits for the tets that flips, contraction and node moves leave poor (the vertex
// insertion of Klingner and Shewchuk's tet mesh improvement, for edges only): a new node on an
// edge of the tet takes the edge's place in every tet around it, each of which becomes two.
//
// Why: the worst tets left have all four nodes on the surface, where the part is about one
// element thick (a tip, a thin wall). No flip changes their faces on the surface, and no move of
// the nodes they have can unflatten them; a node in the middle of their longest edge can: off
// the boundary it is free to move out of the sliver's plane, and on a boundary edge it goes onto
// the input surface, off the chord the edge cuts across it.
//
// A split is taken only when it raises the worst scaled Jacobian of the tets around the edge by
// min_gain and leaves no more of them below the target than there were. Only edges with nothing
// but tets around them are split, so no prism or hex changes and the mesh stays conformal; a
// boundary edge only when the input surface is given, not where the boundary is sharp, and only
// onto a part of the input that faces the way the edge's boundary faces do.
#pragma once

#include <cstddef>

#include "mesh/mesh.h"

namespace hc {

class TriangleSearch;

struct SplitOptions {
  double target = 0.2;  // tets below this scaled Jacobian are worked on
  double min_gain = 1e-3;
  // Boundary edges whose two faces turn more than this (degrees) are sharp and not split.
  double feature_angle_deg = 60;
  // Where a boundary edge's new node goes (its closest point on surface, searched by input);
  // boundary edges are split only when both are given.
  const Surface* surface = nullptr;
  const TriangleSearch* input = nullptr;
};

struct SplitReport {
  std::size_t splits = 0, boundary_splits = 0;
  double min_tet_before = 1, min_tet_after = 1;  // worst tet scaled Jacobian (1 when there is no tet)
};

// Splits in place: new nodes are appended; each tet around a split edge keeps its slot as one
// half and its other half is appended to its block with its region.
void split_edges(Mesh& m, const SplitOptions& opt = {}, SplitReport* report = nullptr);

}  // namespace hc
