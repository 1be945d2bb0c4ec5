#include "mesh/geometry.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

#include "mesh/element_tables.h"

namespace hc {

void BoundingBox::add(const Vec3& p) {
  if (empty) {
    min = max = p;
    empty = false;
  } else {
    min = vmin(min, p);
    max = vmax(max, p);
  }
}

double BoundingBox::diagonal() const { return empty ? 0.0 : norm(max - min); }

BoundingBox bounding_box(std::span<const Vec3> points) {
  BoundingBox b;
  for (const auto& p : points) b.add(p);
  return b;
}

static const Vec3& P(std::span<const std::int32_t> nodes, std::span<const Vec3> xyz, int i) {
  return xyz[static_cast<std::size_t>(nodes[static_cast<std::size_t>(i)])];
}

double corner_jacobian(ElemType t, std::span<const std::int32_t> nodes, std::span<const Vec3> xyz, int c) {
  const CornerTriple& ct = element_table(t).corner_triples[static_cast<std::size_t>(c)];
  const Vec3& o = P(nodes, xyz, ct.corner);
  return triple(P(nodes, xyz, ct.nbr[0]) - o, P(nodes, xyz, ct.nbr[1]) - o, P(nodes, xyz, ct.nbr[2]) - o);
}

double corner_scaled_jacobian(ElemType t, std::span<const std::int32_t> nodes, std::span<const Vec3> xyz,
                              int c) {
  const CornerTriple& ct = element_table(t).corner_triples[static_cast<std::size_t>(c)];
  const Vec3& o = P(nodes, xyz, ct.corner);
  const Vec3 a = P(nodes, xyz, ct.nbr[0]) - o, b = P(nodes, xyz, ct.nbr[1]) - o,
             d = P(nodes, xyz, ct.nbr[2]) - o;
  const double l = norm(a) * norm(b) * norm(d);
  if (!(l > 0)) return 0.0;
  return triple(a, b, d) / l;
}

double min_scaled_jacobian(ElemType t, std::span<const std::int32_t> nodes, std::span<const Vec3> xyz) {
  double m = std::numeric_limits<double>::infinity();
  const auto n = static_cast<int>(element_table(t).corner_triples.size());
  for (int c = 0; c < n; ++c) m = std::min(m, corner_scaled_jacobian(t, nodes, xyz, c));
  return m;
}

double min_corner_jacobian(ElemType t, std::span<const std::int32_t> nodes, std::span<const Vec3> xyz) {
  double m = std::numeric_limits<double>::infinity();
  const auto n = static_cast<int>(element_table(t).corner_triples.size());
  for (int c = 0; c < n; ++c) m = std::min(m, corner_jacobian(t, nodes, xyz, c));
  return m;
}

double tet_volume(const Vec3& a, const Vec3& b, const Vec3& c, const Vec3& d) {
  return triple(b - a, c - a, d - a) / 6.0;
}

namespace {

double det3(const Vec3& a, const Vec3& b, const Vec3& c) { return triple(a, b, c); }

double hex_volume(std::span<const std::int32_t> n, std::span<const Vec3> x) {
  // Trilinear map on [0,1]^3 with corners in hex order; det J has degree <= 2 per variable,
  // so 2-point Gauss per direction is exact.
  static constexpr double g[2] = {0.5 - 0.5 / std::numbers::sqrt3, 0.5 + 0.5 / std::numbers::sqrt3};
  static constexpr int cr[8][3] = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0},
                                   {0, 0, 1}, {1, 0, 1}, {1, 1, 1}, {0, 1, 1}};
  double vol = 0;
  for (double u : g)
    for (double v : g)
      for (double w : g) {
        Vec3 du{}, dv{}, dw{};
        for (int i = 0; i < 8; ++i) {
          const double fu = cr[i][0] ? u : 1 - u, fv = cr[i][1] ? v : 1 - v, fw = cr[i][2] ? w : 1 - w;
          const double su = cr[i][0] ? 1 : -1, sv = cr[i][1] ? 1 : -1, sw = cr[i][2] ? 1 : -1;
          const Vec3& p = P(n, x, i);
          du += p * (su * fv * fw);
          dv += p * (fu * sv * fw);
          dw += p * (fu * fv * sw);
        }
        vol += det3(du, dv, dw) * 0.125;
      }
  return vol;
}

double prism_volume(std::span<const std::int32_t> n, std::span<const Vec3> x) {
  // Linear triangle (r,s) x linear t in [0,1]; det J has degree <= 2 in (r,s) and <= 2 in t.
  static constexpr double tri[3][2] = {{1.0 / 6, 1.0 / 6}, {2.0 / 3, 1.0 / 6}, {1.0 / 6, 2.0 / 3}};
  static constexpr double g[2] = {0.5 - 0.5 / std::numbers::sqrt3, 0.5 + 0.5 / std::numbers::sqrt3};
  const Vec3 &p0 = P(n, x, 0), &p1 = P(n, x, 1), &p2 = P(n, x, 2), &q0 = P(n, x, 3), &q1 = P(n, x, 4),
             &q2 = P(n, x, 5);
  double vol = 0;
  for (const auto& rs : tri)
    for (double t : g) {
      const double r = rs[0], s = rs[1];
      const Vec3 dr = (p1 - p0) * (1 - t) + (q1 - q0) * t;
      const Vec3 ds = (p2 - p0) * (1 - t) + (q2 - q0) * t;
      const Vec3 bot = p0 * (1 - r - s) + p1 * r + p2 * s;
      const Vec3 top = q0 * (1 - r - s) + q1 * r + q2 * s;
      vol += det3(dr, ds, top - bot) * (1.0 / 6.0) * 0.5;  // weights: triangle area 1/2 / 3 pts, Gauss 1/2
    }
  return vol;
}

}  // namespace

double element_volume(ElemType t, std::span<const std::int32_t> n, std::span<const Vec3> x) {
  switch (linear_type(t)) {
    case ElemType::Tet4: return tet_volume(P(n, x, 0), P(n, x, 1), P(n, x, 2), P(n, x, 3));
    case ElemType::Pyramid5:
      return tet_volume(P(n, x, 0), P(n, x, 1), P(n, x, 2), P(n, x, 4)) +
             tet_volume(P(n, x, 0), P(n, x, 2), P(n, x, 3), P(n, x, 4));
    case ElemType::Prism6: return prism_volume(n, x);
    default: return hex_volume(n, x);
  }
}

}  // namespace hc
