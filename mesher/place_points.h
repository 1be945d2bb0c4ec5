// Where the tetrahedralizer's interior vertices go, so that recombination finds hexes: a cubic
// grid turned to the part's axes and shifted against its planar faces (lattice_frame.h), kept a
// fraction of a cell from the surface, and optionally layers offset inward from the surface
// along its normals between the two (after Baudouin, Remacle et al. 2014, "A frontal approach
// to hex-dominant mesh generation"). Measured on the samples, the offset layers lower the hex
// ratio (their points break the grid's cells and rarely make prisms that pair into hexes), so
// none are placed by default.
#pragma once

#include <array>
#include <cstddef>
#include <functional>
#include <optional>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "mesh/mesh.h"
#include "mesher/lattice_frame.h"

namespace hc {

struct PointOptions {
  double spacing = 0;          // edge length of the lattice (absolute, > 0)
  int layers = 0;              // offset layers inside the surface
  double min_separation = 0.7; // x spacing: no two inserted points closer than this
  // x spacing: no grid point closer than this to a surface vertex (a smaller gap gives flatter
  // tets between the surface and the grid, a larger one more of them).
  double surface_separation = 0.5;
  // A layer point is kept only where it stays this fraction of its intended depth from the
  // surface (else it sits in a thin part or a concave corner).
  double min_depth_fraction = 0.75;
  // Grid points keep at least (layers + grid_clearance) x spacing from the surface triangles;
  // those between push_depth x spacing and that are moved inward onto the clearance.
  double grid_clearance = 0.5;
  double push_depth = 0.2;
  // Grid along the part's axes and shifted against its planar faces (else the coordinate axes,
  // centred in the bounding box).
  bool align_grid = true;
  // The grid to place (else surface_lattice of the surface with the options above).
  std::optional<Lattice> lattice;
  std::function<void(double)> progress;  // may be empty
};

struct PointReport {
  std::size_t surface_points = 0;
  std::vector<std::size_t> layer_points;  // kept per layer
  std::size_t layer_rejected = 0;
  std::size_t grid_candidates = 0, grid_points = 0;  // inside the core / kept
  std::size_t grid_pushed = 0;  // kept after a move inward to the clearance
  std::array<Vec3, 3> grid_axes{};
  Vec3 grid_offset;          // the lattice offset along each axis, in units of the spacing
  double grid_alignment = 0; // frame_alignment of the axes (1: every face normal on an axis)
  nlohmann::json to_json() const;
};

// surface: closed, outward oriented (prepare_surface's output). Returns interior points only
// (the surface vertices are not repeated), each strictly inside.
std::vector<Vec3> place_points(const Surface& surface, const PointOptions& opt, PointReport* report = nullptr);

}  // namespace hc
