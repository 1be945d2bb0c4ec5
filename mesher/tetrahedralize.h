// Constrained Delaunay tetrahedralization of a closed surface with TetGen (library interface),
// keeping the surface triangles exactly (no Steiner point on the boundary), with given interior
// points as vertices, then quality refinement.
#pragma once

#include <cstddef>
#include <span>
#include <string>
#include <vector>

#include "mesh/mesh.h"

namespace hc {

struct TetgenOptions {
  // Radius-edge ratio bound of TetGen's quality refinement (-q); 0 turns refinement off.
  double radius_edge = 1.6;
  // Minimum dihedral angle in degrees for the refinement (-q<ratio>/<angle>); 0 leaves TetGen's.
  double min_dihedral_deg = 0;
  // Maximum tet volume (-a); 0 = no bound.
  double max_volume = 0;
};

struct TetgenReport {
  std::size_t surface_points = 0, surface_triangles = 0;
  std::size_t inserted_points = 0;  // interior points offered
  std::size_t nodes = 0, tets = 0;
  std::size_t interior_nodes = 0;   // inserted points kept plus TetGen's Steiner points
  std::size_t unused_points = 0;    // points TetGen output but no tet uses (dropped)
  std::string switches;
};

// surface: closed, manifold, outward oriented, free of self-intersections. holes: one point
// inside each enclosed void (those regions are removed). Returns a Tet4-only mesh, every tet
// positively oriented, the surface vertices first in their order (all of them are kept).
// Throws hc::Error: BadInput for what TetGen finds wrong with the input (self-intersection,
// features below its tolerance), Internal for out of memory or a TetGen failure.
Mesh tetrahedralize(const Surface& surface, std::span<const Vec3> interior_points,
                    std::span<const Vec3> holes = {}, const TetgenOptions& opt = {},
                    TetgenReport* report = nullptr);

}  // namespace hc
