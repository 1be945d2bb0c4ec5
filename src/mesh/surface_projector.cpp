#include "mesh/surface_projector.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "mesh/geometry.h"
#include "util/error.h"

namespace hc {

Vec3 closest_point_on_triangle(const Vec3& p, const Vec3& a, const Vec3& b, const Vec3& c) {
  // Voronoi-region walk (Ericson, Real-Time Collision Detection, 5.1.5).
  const Vec3 ab = b - a, ac = c - a, ap = p - a;
  const double d1 = dot(ab, ap), d2 = dot(ac, ap);
  if (d1 <= 0 && d2 <= 0) return a;
  const Vec3 bp = p - b;
  const double d3 = dot(ab, bp), d4 = dot(ac, bp);
  if (d3 >= 0 && d4 <= d3) return b;
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) return a + ab * (d1 / (d1 - d3));
  const Vec3 cp = p - c;
  const double d5 = dot(ab, cp), d6 = dot(ac, cp);
  if (d6 >= 0 && d5 <= d6) return c;
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) return a + ac * (d2 / (d2 - d6));
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0) return b + (c - b) * ((d4 - d3) / ((d4 - d3) + (d5 - d6)));
  const double denom = va + vb + vc;
  if (!(std::abs(denom) > 0)) return a;  // degenerate triangle
  return a + ab * (vb / denom) + ac * (vc / denom);
}

SurfaceProjector::SurfaceProjector(const Surface& s) : s_(s) {
  if (s.triangles.empty()) throw Error(ErrorKind::BadInput, "surface projection: the surface has no triangles");
  const BoundingBox bb = bounding_box(s.vertices);
  const Vec3 ext = bb.max - bb.min;
  // About one triangle per cell on average for a surface spread over the box.
  const double diag = std::max(bb.diagonal(), 1e-300);
  const double target_cells = std::max<double>(1, static_cast<double>(s.triangles.size()));
  double area = ext.x * ext.y + ext.y * ext.z + ext.z * ext.x;
  cell_ = area > 0 ? std::sqrt(2 * area / target_cells) : diag;
  cell_ = std::max(cell_, diag * 1e-3);
  lo_ = bb.min;
  for (int a = 0; a < 3; ++a) n_[a] = std::clamp(static_cast<int>(std::ceil(ext[a] / cell_)), 1, 512);
  const std::size_t ncell = static_cast<std::size_t>(n_[0]) * n_[1] * n_[2];
  std::vector<std::uint32_t> count(ncell + 1, 0);
  auto for_cells = [&](std::size_t t, auto&& f) {
    const auto& tri = s.triangles[t];
    Vec3 lo = s.vertices[tri[0]], hi = lo;
    for (int k = 1; k < 3; ++k) {
      lo = vmin(lo, s.vertices[tri[k]]);
      hi = vmax(hi, s.vertices[tri[k]]);
    }
    const int i0 = cell_of(lo.x, 0), i1 = cell_of(hi.x, 0), j0 = cell_of(lo.y, 1), j1 = cell_of(hi.y, 1);
    const int k0 = cell_of(lo.z, 2), k1 = cell_of(hi.z, 2);
    for (int k = k0; k <= k1; ++k)
      for (int j = j0; j <= j1; ++j)
        for (int i = i0; i <= i1; ++i) f(static_cast<std::size_t>(i + n_[0] * (j + n_[1] * k)));
  };
  for (std::size_t t = 0; t < s.triangles.size(); ++t) for_cells(t, [&](std::size_t c) { ++count[c + 1]; });
  for (std::size_t c = 0; c < ncell; ++c) count[c + 1] += count[c];
  cell_begin_ = count;
  tris_.resize(count[ncell]);
  for (std::size_t t = 0; t < s.triangles.size(); ++t)
    for_cells(t, [&](std::size_t c) { tris_[count[c]++] = static_cast<std::int32_t>(t); });
}

int SurfaceProjector::cell_of(double v, int axis) const {
  return std::clamp(static_cast<int>(std::floor((v - lo_[axis]) / cell_)), 0, n_[axis] - 1);
}

SurfacePoint SurfaceProjector::nearest(const Vec3& p) const { return search(p, nullptr); }

SurfacePoint SurfaceProjector::nearest(const Vec3& p, const std::function<bool(std::int32_t)>& keep) const {
  return search(p, &keep);
}

SurfacePoint SurfaceProjector::search(const Vec3& p, const std::function<bool(std::int32_t)>* keep) const {
  SurfacePoint best;
  double best_d2 = std::numeric_limits<double>::infinity();
  const int ci = cell_of(p.x, 0), cj = cell_of(p.y, 1), ck = cell_of(p.z, 2);
  const int max_ring = std::max({n_[0], n_[1], n_[2]});
  for (int r = 0; r <= max_ring; ++r) {
    for (int k = ck - r; k <= ck + r; ++k) {
      if (k < 0 || k >= n_[2]) continue;
      for (int j = cj - r; j <= cj + r; ++j) {
        if (j < 0 || j >= n_[1]) continue;
        for (int i = ci - r; i <= ci + r; ++i) {
          if (i < 0 || i >= n_[0]) continue;
          if (std::max({std::abs(i - ci), std::abs(j - cj), std::abs(k - ck)}) != r) continue;  // shell only
          const std::size_t c = static_cast<std::size_t>(i + n_[0] * (j + n_[1] * k));
          for (std::uint32_t q = cell_begin_[c]; q < cell_begin_[c + 1]; ++q) {
            const std::int32_t t = tris_[q];
            if (keep && !(*keep)(t)) continue;
            const auto& tri = s_.triangles[t];
            const Vec3 x = closest_point_on_triangle(p, s_.vertices[tri[0]], s_.vertices[tri[1]], s_.vertices[tri[2]]);
            const double d2 = norm2(x - p);
            if (d2 < best_d2 || (d2 == best_d2 && t < best.triangle)) {
              best_d2 = d2;
              best.triangle = t;
              best.point = x;
            }
          }
        }
      }
    }
    // A triangle not yet seen lies only in cells beyond ring r, at least r cells from p (p is in,
    // or clamped to, the centre cell).
    const double reach = r * cell_;
    if (best.triangle >= 0 && best_d2 <= reach * reach) break;
  }
  best.distance = std::sqrt(best_d2);
  return best;
}

}  // namespace hc
