// Planar faces of the surface that face along a lattice axis are triangulated again through the
// lattice's own points projected onto them. Why: between an isotropic surface triangulation and
// the grid, TetGen can only make a layer of tets, whatever the grid does; with the face's
// vertices below the grid's columns, the cells between the face and the first lattice plane
// inside are boxes (0.5 to 1.5 cells high, which the scaled Jacobian does not mind) and
// recombine into hexes that reach the surface.
#pragma once

#include <cstddef>

#include <nlohmann/json_fwd.hpp>

#include "mesh/mesh.h"
#include "mesher/lattice_frame.h"

namespace hc {

struct PlanarGridOptions {
  double angle_deg = 1.0;          // a triangle faces an axis when its normal is this close to it
  double plane_tolerance = 1e-3;   // x spacing: a face's vertices lie this close to one plane
  double edge_clearance = 0.5;     // x spacing: grid points keep this far from the face's outline
  double min_area = 2.0;           // x spacing^2: smaller faces keep their triangles
  // Triangles at the outline whose circumradius exceeds fill_radius x spacing and whose smallest
  // angle is below fill_angle_deg get a vertex at their centroid, at most fill_rounds times,
  // where it keeps fill_clearance x spacing from the outline and every other vertex.
  double fill_radius = 0.5;
  double fill_angle_deg = 25;
  int fill_rounds = 4;
  double fill_clearance = 0.3;
};

struct PlanarGridReport {
  std::size_t faces = 0;            // planar faces triangulated through the grid
  std::size_t grid_vertices = 0;    // lattice points added on them
  std::size_t removed_vertices = 0; // the faces' former inner vertices
  std::size_t triangles_before = 0, triangles_after = 0;
  double area_fraction = 0;         // of the surface's area, on those faces
  nlohmann::json to_json() const;
};

// s: closed, consistently oriented (prepare_surface's output). The outline of every face it
// changes stays as it was (its vertices and edges), so the enclosed volume and every other
// triangle stay the same; the new vertices lie on the face's plane.
void grid_planar_faces(Surface& s, const Lattice& lattice, const PlanarGridOptions& opt = {},
                       PlanarGridReport* report = nullptr);

}  // namespace hc
