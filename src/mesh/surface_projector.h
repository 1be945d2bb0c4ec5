// Nearest point on a triangulated surface, through a uniform grid of triangle bounding boxes.
// Used to put mid-edge nodes of quadratic elements on the input surface and to map boundary
// faces of a volume mesh to the STL triangles (and so patches / solids) they lie on.
#pragma once

#include <cstdint>
#include <functional>
#include <vector>

#include "mesh/mesh.h"

namespace hc {

struct SurfacePoint {
  std::int32_t triangle = -1;  // index into Surface::triangles
  Vec3 point{};                // closest point on that triangle
  double distance = 0;
};

class SurfaceProjector {
 public:
  // Keeps a reference to s: s must outlive the projector. Throws BadInput for an empty surface.
  explicit SurfaceProjector(const Surface& s);
  // The closest point of the whole surface to p (ties: lowest triangle index).
  SurfacePoint nearest(const Vec3& p) const;
  // The closest point among the triangles t for which keep(t); triangle = -1 when none is kept.
  SurfacePoint nearest(const Vec3& p, const std::function<bool(std::int32_t)>& keep) const;
  const Surface& surface() const { return s_; }

 private:
  const Surface& s_;
  Vec3 lo_{};
  double cell_ = 1;
  int n_[3] = {1, 1, 1};
  std::vector<std::uint32_t> cell_begin_;  // CSR: cell c holds tris_[cell_begin_[c] .. cell_begin_[c+1])
  std::vector<std::int32_t> tris_;
  int cell_of(double v, int axis) const;
  SurfacePoint search(const Vec3& p, const std::function<bool(std::int32_t)>* keep) const;
};

// Closest point to p on triangle (a, b, c).
Vec3 closest_point_on_triangle(const Vec3& p, const Vec3& a, const Vec3& b, const Vec3& c);

}  // namespace hc
