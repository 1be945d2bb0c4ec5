// Which elements the viewer keeps: a clipping plane removes whole elements (those entirely on its
// far side), so the elements it cuts stay whole; a quality threshold keeps only poor elements.
#pragma once

#include <cstdint>
#include <optional>
#include <span>
#include <vector>

#include "mesh/mesh.h"

namespace hc {

// Removes the elements whose corners all have dot(normal, p) > offset.
struct ClipPlane {
  Vec3 normal{1, 0, 0};
  double offset = 0;
};

struct ElementFilter {
  std::optional<ClipPlane> clip;
  std::optional<double> below_quality;  // keep only elements with min scaled Jacobian below this
};

// One entry per global element id: 1 kept, 0 removed. quality holds one min scaled Jacobian per
// element (only read when below_quality is set).
std::vector<std::uint8_t> kept_elements(const Mesh& m, std::span<const double> quality, const ElementFilter& f);

// Min and max of dot(normal, p) over the mesh nodes used by elements (the range a clip moves in).
std::pair<double, double> extent_along(const Mesh& m, const Vec3& normal);

}  // namespace hc
