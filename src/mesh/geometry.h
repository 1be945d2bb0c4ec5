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

// Exact volume of the linear (corner) element: det J integrated with a rule exact for the
// trilinear / bilinear-linear maps (2x2x2 Gauss for hexes; 3-point triangle x 2-point Gauss for
// prisms; closed form for tets; pyramid split along its base diagonal 0-2 into two tets).
double element_volume(ElemType t, std::span<const std::int32_t> nodes, std::span<const Vec3> xyz);

// Signed volume of a tet given its four points.
double tet_volume(const Vec3& a, const Vec3& b, const Vec3& c, const Vec3& d);

}  // namespace hc
