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
// Certifies corners above a bound without square roots or division, so that loops after a
// minimum can skip most corners and evaluate only the few that may be lower: the result stays
// bit-identical. A corner's scaled Jacobian is the triple product t of its edge vectors over the
// product of their lengths, computed in floating point either as t / (|a| |b| |c|) or as
// t * (1/|a|) (1/|b|) (1/|c|); l2a.. are the squared lengths as dot(a, a). The 1e-9 margin
// dwarfs the rounding of either formula (a few ulps); bounds below 1e-3 (where cancellation in t
// would matter) and lengths near underflow or overflow are never certified.
class ScaledJacobianBound {
 public:
  explicit ScaledJacobianBound(double bound) : usable_(bound >= 1e-3 && bound <= 2), b2_(bound * bound * (1 + 1e-9)) {}
  bool usable() const { return usable_; }
  static bool length_ok(double l2) { return l2 >= 1e-60 && l2 <= 1e60; }
  // True only when the corner certainly exceeds the bound; needs usable() and length_ok() of
  // all three squared lengths.
  bool exceeded_by(double t, double l2a, double l2b, double l2c) const { return t > 0 && t * t > b2_ * (l2a * l2b * l2c); }
  // The same with every check, for one corner.
  bool certifies(double t, double l2a, double l2b, double l2c) const {
    return usable_ && length_ok(l2a) && length_ok(l2b) && length_ok(l2c) && exceeded_by(t, l2a, l2b, l2c);
  }

 private:
  bool usable_;
  double b2_;
};

// Minimum over the corners where three edges meet.
double min_scaled_jacobian(ElemType t, std::span<const std::int32_t> nodes, std::span<const Vec3> xyz);
// std::min(bound, min_scaled_jacobian(t, nodes, xyz)), bit for bit, dividing out only the corners
// not certainly above the running minimum: for loops after the minimum over many elements.
double min_scaled_jacobian_below(ElemType t, std::span<const std::int32_t> nodes, std::span<const Vec3> xyz,
                                 double bound);
double min_corner_jacobian(ElemType t, std::span<const std::int32_t> nodes, std::span<const Vec3> xyz);

// The element's (multi)linear map inside, not only at its corners: a warped hex or prism can be
// positive at every corner and fold between them, and a solver integrating at Gauss points then
// stops ("nonpositive jacobian"). Returns a value <= 0 exactly when det J <= 0 somewhere in the
// element (same scale as corner_jacobian): exact for tets and prisms (det J is linear across the
// triangle and quadratic along the axis); for hexes det J is triquadratic, settled by its
// Bernstein coefficients with adaptive subdivision (an element whose det J only touches zero
// within 1/64 of its size counts as folded), after a cheap sufficient test that settles most
// hexes (all 64 triple products of the derivatives' control points positive). When positive,
// the value is the smallest one found (a value of det J, so at least the true minimum).
// Pyramids: corners only. Quadratic types: their corner element.
double min_interior_jacobian(ElemType t, std::span<const std::int32_t> nodes, std::span<const Vec3> xyz);
// True for a hex or prism whose map folds somewhere inside (min_interior_jacobian <= 0); false
// for tets and pyramids, whose corners already decide. What moves of nodes must not cause.
bool folds_inside(ElemType t, std::span<const std::int32_t> nodes, std::span<const Vec3> xyz);

// Exact volume of the linear (corner) element: det J integrated with a rule exact for the
// trilinear / bilinear-linear maps (2x2x2 Gauss for hexes; 3-point triangle x 2-point Gauss for
// prisms; closed form for tets; pyramid split along its base diagonal 0-2 into two tets).
double element_volume(ElemType t, std::span<const std::int32_t> nodes, std::span<const Vec3> xyz);

// Signed volume of a tet given its four points.
double tet_volume(const Vec3& a, const Vec3& b, const Vec3& c, const Vec3& d);

// Unit normal of triangle t of s, by its winding (outward on an outward surface).
Vec3 triangle_normal(const Surface& s, std::size_t t);

}  // namespace hc
