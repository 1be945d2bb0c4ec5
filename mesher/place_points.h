// Where the tetrahedralizer's interior vertices go, so that recombination finds hexes: layers
// offset inward from the surface along its normals (the surface vertices are the outer layer)
// and an axis-aligned cubic grid in the core, kept away from the layers (after Baudouin,
// Remacle et al. 2014, "A frontal approach to hex-dominant mesh generation").
#pragma once

#include <cstddef>
#include <functional>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "mesh/mesh.h"

namespace hc {

struct PointOptions {
  double spacing = 0;          // edge length of the lattice (absolute, > 0)
  int layers = 2;              // offset layers inside the surface
  double min_separation = 0.7; // x spacing: no two points closer than this
  // A layer point is kept only where it stays this fraction of its intended depth from the
  // surface (else it sits in a thin part or a concave corner).
  double min_depth_fraction = 0.75;
  // Grid points keep at least (layers + grid_clearance) x spacing from the surface.
  double grid_clearance = 0.75;
  std::function<void(double)> progress;  // may be empty
};

struct PointReport {
  std::size_t surface_points = 0;
  std::vector<std::size_t> layer_points;  // kept per layer
  std::size_t layer_rejected = 0;
  std::size_t grid_candidates = 0, grid_points = 0;  // inside the core / kept
  nlohmann::json to_json() const;
};

// surface: closed, outward oriented (prepare_surface's output). Returns interior points only
// (the surface vertices are not repeated), each strictly inside.
std::vector<Vec3> place_points(const Surface& surface, const PointOptions& opt, PointReport* report = nullptr);

}  // namespace hc
