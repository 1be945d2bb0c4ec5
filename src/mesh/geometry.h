// Element geometry shared by quality, checking and conversion: corner Jacobians, volumes,
// bounding boxes.
#pragma once

#include <span>

#include "mesh/mesh.h"

namespace hc {

struct BoundingBox {
  Vec3 min{}, max{};
  bool empty = true;
  void add(const Vec3& p);
  double diagonal() const;
};
BoundingBox bounding_box(std::span<const Vec3> points);

// Triple product of the three edge vectors at corner c (table's corner triple order).
double corner_jacobian(ElemType t, std::span<const std::int32_t> nodes, std::span<const Vec3> xyz, int c);
// Same divided by the three edge lengths (the paper's scaled Jacobian at that corner); 0 when an
// edge has zero length.
double corner_scaled_jacobian(ElemType t, std::span<const std::int32_t> nodes, std::span<const Vec3> xyz,
                              int c);
// Minimum over the corners where three edges meet.
double min_scaled_jacobian(ElemType t, std::span<const std::int32_t> nodes, std::span<const Vec3> xyz);
double min_corner_jacobian(ElemType t, std::span<const std::int32_t> nodes, std::span<const Vec3> xyz);

// The element's (multi)linear map inside, not only at its corners: a warped hex or prism can be
// positive at every corner and fold between them, and a solver integrating at Gauss points then
// stops ("nonpositive jacobian"). Returns a value <= 0 exactly when det J <= 0 somewhere in the
// element (same scale as corner_jacobian): exact for tets and prisms (det J is linear across the
// triangle and quadratic along the axis); for hexes det J is triquadratic, settled by its
// Bernstein coefficients with adaptive subdivision (an element whose det J only touches zero
// within 1/64 of its size counts as folded). When positive, the value is the smallest one found
// (at least the true minimum). Pyramids: corners only. Quadratic types: their corner element.
double min_interior_jacobian(ElemType t, std::span<const std::int32_t> nodes, std::span<const Vec3> xyz);

// Exact volume of the linear (corner) element: det J integrated with a rule exact for the
// trilinear / bilinear-linear maps (2x2x2 Gauss for hexes; 3-point triangle x 2-point Gauss for
// prisms; closed form for tets; pyramid split along its base diagonal 0-2 into two tets).
double element_volume(ElemType t, std::span<const std::int32_t> nodes, std::span<const Vec3> xyz);

// Signed volume of a tet given its four points.
double tet_volume(const Vec3& a, const Vec3& b, const Vec3& c, const Vec3& d);

}  // namespace hc
