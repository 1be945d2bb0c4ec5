#include "mesh/geometry.h"

#include <algorithm>
#include <array>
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
  return min_scaled_jacobian_below(t, nodes, xyz, std::numeric_limits<double>::infinity());
}

double min_scaled_jacobian_below(ElemType t, std::span<const std::int32_t> nodes, std::span<const Vec3> xyz,
                                 double bound) {
  // Folding the corners into `bound` (std::min keeps the first of equal values) is the same as
  // std::min(bound, fold from infinity): both give the first corner, in order, with the smallest
  // value when it is below bound, else bound.
  double m = bound;
  ScaledJacobianBound above(m);
  for (const CornerTriple& ct : element_table(t).corner_triples) {
    // A corner certainly above the minimum so far cannot change it: only the others are divided
    // out (the same value, in the same order, as evaluating every corner).
    const Vec3& o = P(nodes, xyz, ct.corner);
    const Vec3 a = P(nodes, xyz, ct.nbr[0]) - o, b = P(nodes, xyz, ct.nbr[1]) - o, d = P(nodes, xyz, ct.nbr[2]) - o;
    const double tr = triple(a, b, d), la = norm2(a), lb = norm2(b), ld = norm2(d);
    if (above.certifies(tr, la, lb, ld)) continue;
    const double l = norm(a) * norm(b) * norm(d);  // as corner_scaled_jacobian()
    m = std::min(m, l > 0 ? tr / l : 0.0);
    above = ScaledJacobianBound(m);
  }
  return m;
}

double min_corner_jacobian(ElemType t, std::span<const std::int32_t> nodes, std::span<const Vec3> xyz) {
  double m = std::numeric_limits<double>::infinity();
  for (const CornerTriple& ct : element_table(t).corner_triples) {
    const Vec3& o = P(nodes, xyz, ct.corner);
    m = std::min(m, triple(P(nodes, xyz, ct.nbr[0]) - o, P(nodes, xyz, ct.nbr[1]) - o, P(nodes, xyz, ct.nbr[2]) - o));
  }
  return m;
}

namespace {

// 27 coefficients of a triquadratic polynomial, index (i * 3 + j) * 3 + k for axes u, v, w.
using Tri27 = std::array<double, 27>;

// Quadratic Bernstein coefficients (b0, b1, b2) of each axis line split at its middle: the
// coefficients of the lower (hi = false) or upper half.
Tri27 split_half(const Tri27& b, int axis, bool hi) {
  static constexpr int stride[3] = {9, 3, 1};
  const int s = stride[axis];
  Tri27 out{};
  for (int a = 0; a < 27; ++a) {
    if ((a / s) % 3 != 0) continue;  // line starts
    const double b0 = b[a], b1 = b[a + s], b2 = b[a + 2 * s];
    const double mid = 0.25 * (b0 + 2 * b1 + b2);
    if (hi) out[a] = mid, out[a + s] = 0.5 * (b1 + b2), out[a + 2 * s] = b2;
    else out[a] = b0, out[a + s] = 0.5 * (b0 + b1), out[a + 2 * s] = mid;
  }
  return out;
}

// Smallest exact value found (corner coefficients of the sub-boxes are values of det J), or,
// when still undecided at depth 0, the smallest coefficient (<= 0).
double bernstein_min(const Tri27& b, int depth) {
  double corner = std::numeric_limits<double>::infinity();
  for (int i : {0, 2})
    for (int j : {0, 2})
      for (int k : {0, 2}) corner = std::min(corner, b[(i * 3 + j) * 3 + k]);
  if (!(corner > 0)) return corner;
  const double lo = *std::min_element(b.begin(), b.end());
  if (lo > 0) return corner;
  if (depth == 0) return lo;
  const int axis = depth % 3;
  return std::min(bernstein_min(split_half(b, axis, false), depth - 1), bernstein_min(split_half(b, axis, true), depth - 1));
}

double hex_min_jacobian(std::span<const std::int32_t> n, std::span<const Vec3> x) {
  const Vec3 *p[8];
  for (int i = 0; i < 8; ++i) p[i] = &P(n, x, i);
  // Derivatives of the trilinear map on [0,1]^3: each is bilinear in the other two parameters.
  const Vec3 du[4] = {*p[1] - *p[0], *p[2] - *p[3], *p[5] - *p[4], *p[6] - *p[7]};  // (v,w) = 00 10 01 11
  const Vec3 dv[4] = {*p[3] - *p[0], *p[2] - *p[1], *p[7] - *p[4], *p[6] - *p[5]};  // (u,w)
  const Vec3 dw[4] = {*p[4] - *p[0], *p[5] - *p[1], *p[7] - *p[3], *p[6] - *p[2]};  // (u,v)
  // Cheap sufficient test first. Each derivative is bilinear with these corner vectors as its
  // control points, so every Bernstein coefficient of det J is a weighted mean of the 64 triple
  // products du[a] . (dv[b] x dw[c]). All of them clearly positive (the margin dwarfs the
  // rounding of the coefficients computed below): det J > 0 in the whole element, and the
  // subdivision would find so at its first level. Most elements of a usable mesh pass, at a
  // quarter of the cost; the value returned is then the smallest corner Jacobian (a value of
  // det J, so at least its minimum).
  {
    double tmin = std::numeric_limits<double>::infinity(), su = 0, sv = 0, sw = 0;
    for (int a = 0; a < 4; ++a) su = std::max(su, norm2(du[a])), sv = std::max(sv, norm2(dv[a])), sw = std::max(sw, norm2(dw[a]));
    Vec3 vw[4][4];
    for (int b = 0; b < 4; ++b)
      for (int c = 0; c < 4; ++c) vw[b][c] = cross(dv[b], dw[c]);
    for (int a = 0; a < 4; ++a)
      for (int b = 0; b < 4; ++b)
        for (int c = 0; c < 4; ++c) tmin = std::min(tmin, dot(du[a], vw[b][c]));
    if (tmin > 0 && tmin * tmin > 1e-18 * (su * sv * sw)) {
      double corner = std::numeric_limits<double>::infinity();
      for (int u = 0; u < 2; ++u)
        for (int v = 0; v < 2; ++v)
          for (int w = 0; w < 2; ++w) corner = std::min(corner, dot(du[v + 2 * w], vw[u + 2 * w][u + 2 * v]));
      return corner;
    }
  }
  auto bil = [](const Vec3* e, double a, double b) {
    return e[0] * ((1 - a) * (1 - b)) + e[1] * (a * (1 - b)) + e[2] * ((1 - a) * b) + e[3] * (a * b);
  };
  static constexpr double t[3] = {0, 0.5, 1};
  Tri27 f;
  double smallest = std::numeric_limits<double>::infinity();
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      for (int k = 0; k < 3; ++k) {
        const double u = t[i], v = t[j], w = t[k];
        f[(i * 3 + j) * 3 + k] = triple(bil(du, v, w), bil(dv, u, w), bil(dw, u, v));
        smallest = std::min(smallest, f[(i * 3 + j) * 3 + k]);
      }
  if (!(smallest > 0)) return smallest;
  // Values at 0, 1/2, 1 -> Bernstein coefficients, axis by axis: b1 = 2 f(1/2) - (f0 + f1) / 2.
  for (int s : {9, 3, 1})
    for (int a = 0; a < 27; ++a)
      if ((a / s) % 3 == 0) f[a + s] = 2 * f[a + s] - 0.5 * (f[a] + f[a + 2 * s]);
  const double m = bernstein_min(f, 18);
  return m > 0 ? smallest : m;
}

double prism_min_jacobian(std::span<const std::int32_t> n, std::span<const Vec3> x) {
  // det J is linear in (r, s) for a fixed height z, so its minimum lies on a vertical edge,
  // where it is quadratic in z.
  const Vec3 &p0 = P(n, x, 0), &p1 = P(n, x, 1), &p2 = P(n, x, 2), &q0 = P(n, x, 3), &q1 = P(n, x, 4),
             &q2 = P(n, x, 5);
  const Vec3 up[3] = {q0 - p0, q1 - p1, q2 - p2};
  double m = std::numeric_limits<double>::infinity();
  for (const Vec3& a : up) {
    auto f = [&](double z) { return triple((p1 - p0) * (1 - z) + (q1 - q0) * z, (p2 - p0) * (1 - z) + (q2 - q0) * z, a); };
    const double f0 = f(0), fh = f(0.5), f1 = f(1);
    m = std::min({m, f0, f1});
    const double qa = 2 * (f0 + f1) - 4 * fh, qb = f1 - f0 - qa;
    if (qa > 0) {
      const double z = -qb / (2 * qa);
      if (z > 0 && z < 1) m = std::min(m, f0 - qb * qb / (4 * qa));
    }
  }
  return m;
}

}  // namespace

double min_interior_jacobian(ElemType t, std::span<const std::int32_t> nodes, std::span<const Vec3> xyz) {
  switch (linear_type(t)) {
    case ElemType::Prism6: return prism_min_jacobian(nodes, xyz);
    case ElemType::Hex8: return hex_min_jacobian(nodes, xyz);
    default: return min_corner_jacobian(linear_type(t), nodes, xyz);
  }
}

bool folds_inside(ElemType t, std::span<const std::int32_t> nodes, std::span<const Vec3> xyz) {
  const ElemType lt = linear_type(t);
  return (lt == ElemType::Hex8 || lt == ElemType::Prism6) && !(min_interior_jacobian(t, nodes, xyz) > 0);
}

double tet_volume(const Vec3& a, const Vec3& b, const Vec3& c, const Vec3& d) {
  return triple(b - a, c - a, d - a) / 6.0;
}

Vec3 triangle_normal(const Surface& s, std::size_t t) {
  const auto& tri = s.triangles[t];
  const auto at = [&](int k) -> const Vec3& { return s.vertices[static_cast<std::size_t>(tri[static_cast<std::size_t>(k)])]; };
  return normalized(cross(at(1) - at(0), at(2) - at(0)));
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
