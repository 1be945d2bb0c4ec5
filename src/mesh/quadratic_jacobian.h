// Validity of curved quadratic elements (tet10, prism15, hex20): the Jacobian determinant of the
// isoparametric map sampled at every node, the centroid and CalculiX's integration points for the
// type (it stops at a non-positive one).
#pragma once

#include <span>

#include "mesh/mesh.h"

namespace hc {

// min det J / max det J over the samples: 1 for a straight-sided tet10, below 0 when the element
// folds. Linear types: the same for their (multi)linear map.
double jacobian_ratio(ElemType t, std::span<const std::int32_t> nodes, std::span<const Vec3> xyz);

}  // namespace hc
