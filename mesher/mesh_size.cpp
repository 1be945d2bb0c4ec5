#include "mesher/mesh_size.h"

#include <algorithm>
#include <cmath>

#include "mesh/geometry.h"
#include "util/error.h"

namespace hc {

double enclosed_volume(const Surface& s, const Vec3& apex) {
  double v = 0;
  for (const auto& t : s.triangles)
    v += triple(s.vertices[static_cast<std::size_t>(t[0])] - apex, s.vertices[static_cast<std::size_t>(t[1])] - apex,
                s.vertices[static_cast<std::size_t>(t[2])] - apex);
  return v / 6.0;
}

double default_mesh_size(const Surface& s, std::size_t target_elements) {
  // The magnitude: an inward-oriented input (repaired later) encloses the same volume.
  const double vol = std::abs(enclosed_volume(s));
  if (!(vol > 0) || target_elements == 0)
    throw Error(ErrorKind::BadInput, "the surface encloses no volume: no mesh size can be derived from it");
  const BoundingBox bb = bounding_box(s.vertices);
  const Vec3 ext = bb.max - bb.min;
  const double h = std::cbrt(kElementsPerCubicSize * vol / static_cast<double>(target_elements));
  return std::min(h, 0.25 * std::min({ext.x, ext.y, ext.z}));
}

}  // namespace hc
