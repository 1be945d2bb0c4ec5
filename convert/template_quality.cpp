#include "convert/template_quality.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

#include "mesh/element_tables.h"
#include "mesh/geometry.h"

namespace hc {

namespace {

double angle_deg(const Vec3& a, const Vec3& b) {
  const double c = dot(a, b) / (norm(a) * norm(b));
  return std::acos(std::clamp(c, -1.0, 1.0)) * 180.0 / std::numbers::pi;
}

double quad_warp_deg(const Vec3& p0, const Vec3& p1, const Vec3& p2, const Vec3& p3) {
  const double w02 = angle_deg(cross(p1 - p0, p2 - p0), cross(p2 - p0, p3 - p0));
  const double w13 = angle_deg(cross(p2 - p1, p3 - p1), cross(p3 - p1, p0 - p1));
  return std::max(w02, w13);
}

}  // namespace

ElementSetQuality element_set_quality(std::span<const ElementBlock> blocks, std::span<const Vec3> xyz) {
  ElementSetQuality q;
  q.min_sj = std::numeric_limits<double>::infinity();
  for (const auto& blk : blocks) {
    const ElemType t = linear_type(blk.type);
    const auto& tab = element_table(t);
    const std::size_t n = blk.size();
    if (t == ElemType::Hex8) q.hexes += n;
    else if (t == ElemType::Prism6) q.prisms += n;
    else if (t == ElemType::Tet4) q.tets += n;
    else q.pyramids += n;
    for (std::size_t i = 0; i < n; ++i) {
      const auto e = blk.element(i);
      auto P = [&](int k) { return xyz[static_cast<std::size_t>(e[static_cast<std::size_t>(k)])]; };
      q.min_sj = std::min(q.min_sj, min_scaled_jacobian(t, e, xyz));
      double lo = std::numeric_limits<double>::infinity(), hi = 0;
      for (const auto& ed : tab.edges) {
        const double l = norm(P(ed[1]) - P(ed[0]));
        lo = std::min(lo, l);
        hi = std::max(hi, l);
      }
      q.max_aspect = std::max(q.max_aspect, lo > 0 ? hi / lo : std::numeric_limits<double>::infinity());
      for (const auto& f : tab.faces)
        if (f.size == 4) q.max_warp_deg = std::max(q.max_warp_deg, quad_warp_deg(P(f.v[0]), P(f.v[1]), P(f.v[2]), P(f.v[3])));
    }
  }
  return q;
}

}  // namespace hc
