// Linear -> quadratic elements (tet4 -> tet10, prism6 -> prism15, hex8 -> hex20): one new node
// per unique edge, shared by every element around it, so neighbours stay conforming. Mid-edge
// nodes of boundary edges can be moved onto the input surface by a callback.
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>

#include "mesh/mesh.h"
#include "mesh/surface_projector.h"

namespace hc {

// Position of the mid-edge node of the boundary edge between nodes a and b (at pa, pb).
using EdgeMidpointFn = std::function<Vec3(std::int32_t a, std::int32_t b, const Vec3& pa, const Vec3& pb)>;

struct QuadraticOptions {
  EdgeMidpointFn boundary_midpoint;  // empty: every mid-edge node at the straight midpoint
  // A boundary mid-edge node moved farther than this x edge length stays straight (the callback
  // found a far piece of surface, e.g. across a thin wall: curving would fold the element).
  double max_relative_move = 0.25;
  // After moving, an element whose Jacobian ratio (quadratic_jacobian.h) falls below
  // min(min_jacobian_ratio, half its straight-sided ratio) gets its moved mid-edge nodes back
  // on the straight edges (a coarse element on a tight curve would fold: CalculiX stops there).
  double min_jacobian_ratio = 0.1;
};

struct QuadraticReport {
  std::size_t new_nodes = 0;        // = unique edges of the linear elements
  std::size_t boundary_edges = 0;
  std::size_t moved = 0;            // boundary mid-edge nodes moved by the callback
  std::size_t kept_straight = 0;    // rejected by max_relative_move
  std::size_t reverted = 0;         // moved, then put back straight to keep an element valid
  double max_move = 0;              // largest accepted move, absolute
};

// Returns the quadratic mesh: the same nodes first (same ids), then one node per unique edge.
// Blocks keep their order and regions. Already quadratic blocks are kept and their mid-edge nodes
// reused by linear neighbours. Throws BadInput for pyramids (no quadratic pyramid here or in CalculiX).
Mesh make_quadratic(const Mesh& m, const QuadraticOptions& opt = {}, QuadraticReport* report = nullptr);

// A boundary_midpoint for the boundary edges of `linear` on the projector's surface. Each boundary
// face belongs to the STL patch (surface_patch_labels) it lies on; the mid-edge node of an edge
// inside one patch goes to the closest point of that patch, and of an edge between two patches (a
// feature edge: a rim, a fillet boundary) to their common curve, by alternating projections. A
// plain nearest point would leave a rim edge's midpoint on the flat side, straight.
// The projector must outlive the returned function.
EdgeMidpointFn project_to_surface(const Mesh& linear, const SurfaceProjector& projector,
                                  double feature_angle_deg = 30);

}  // namespace hc
