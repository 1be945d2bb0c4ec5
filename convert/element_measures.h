// Minimum scaled Jacobian and exact volume of a linear element, as mesh/geometry.h defines them,
// computed for the conversion's hot loops (statistics of millions of output elements, smoothing):
// each edge vector and length once per element instead of once per corner, and the hex volume
// from the monomial form of the trilinear map. Equal to the geometry.h values up to rounding.
#pragma once

#include <cstdint>

#include "mesh/mesh.h"

namespace hc::conv {

// Tet4, Prism6, Hex8 or Pyramid5 corners (nodes[0..corners)).
double fast_min_sj(ElemType t, const std::int32_t* nodes, const Vec3* xyz);
// std::min(q, fast_min_sj(...)), bit for bit, without the square roots and divisions when every
// corner is certainly above q (most elements of a mesh, once q is its running minimum).
double min_with_fast_sj(ElemType t, const std::int32_t* nodes, const Vec3* xyz, double q);
double fast_volume(ElemType t, const std::int32_t* nodes, const Vec3* xyz);

}  // namespace hc::conv
