// How far a volume mesh's boundary is from a surface: the boundary as triangles, and the
// approximate two-sided Hausdorff distance between two closed triangulated surfaces (CGAL).
#pragma once

#include <vector>

#include "mesh/mesh.h"
#include "mesh/topology.h"

namespace hc {

// Boundary faces of a volume mesh (corner nodes only), outward; each quad split into two
// triangles along its 0-2 diagonal. Vertices are the mesh's nodes used by the boundary.
Surface boundary_surface(const Mesh& m);
// The same of the given faces (boundary_faces(m), or CheckOptions::boundary's).
Surface boundary_surface(const Mesh& m, const std::vector<ElementFace>& faces);

struct SurfaceDistance {
  double a_to_b = 0;  // farthest sample of a from b
  double b_to_a = 0;
  Vec3 a_farthest, b_farthest;  // where those samples lie (on a, on b)
  double max() const { return a_to_b > b_to_a ? a_to_b : b_to_a; }
  const Vec3& farthest() const { return a_to_b > b_to_a ? a_farthest : b_farthest; }
};

class TriangleSearch;

// Random samples about `spacing` apart on each surface (capped at a few hundred thousand).
// a_search: a search over a already built (any piece length), else one is built here.
SurfaceDistance hausdorff_distance(const Surface& a, const Surface& b, double spacing,
                                   const TriangleSearch* a_search = nullptr);

}  // namespace hc
