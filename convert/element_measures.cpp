#include "convert/element_measures.h"

#include <algorithm>
#include <array>
#include <limits>
#include <numbers>

#include "mesh/element_tables.h"
#include "mesh/geometry.h"

namespace hc::conv {

namespace {

// Per type: each corner triple as three edge indices and the sign of their triple product
// relative to the corner's own edge vectors.
struct CornerEdges {
  std::array<std::uint8_t, 3> edge{};
  double sign = 1;
};
struct TypeEdges {
  int num_edges = 0, num_corners = 0;
  std::array<std::array<std::uint8_t, 2>, 12> edges{};
  std::array<CornerEdges, 8> corners{};
};

template <std::size_t NE, std::size_t NC>
constexpr TypeEdges build(const std::array<std::uint8_t, 2> (&edges)[NE], const CornerTriple (&triples)[NC]) {
  TypeEdges r;
  r.num_edges = static_cast<int>(NE);
  r.num_corners = static_cast<int>(NC);
  for (std::size_t k = 0; k < NE; ++k) r.edges[k] = edges[k];
  for (std::size_t c = 0; c < NC; ++c) {
    const CornerTriple& ct = triples[c];
    CornerEdges& ce = r.corners[c];
    for (std::size_t i = 0; i < 3; ++i)
      for (std::size_t k = 0; k < NE; ++k) {
        const auto& e = edges[k];
        if (e[0] == ct.corner && e[1] == ct.nbr[i]) ce.edge[i] = static_cast<std::uint8_t>(k);
        if (e[1] == ct.corner && e[0] == ct.nbr[i]) {
          ce.edge[i] = static_cast<std::uint8_t>(k);
          ce.sign = -ce.sign;
        }
      }
  }
  return r;
}

// Compile-time tables: with constant edge and corner indices the loops below unroll into
// straight-line code (the statistics of a million output elements spend most of their time here).
constexpr TypeEdges kTet = build(tables::kTetEdges, tables::kTetCorners);
constexpr TypeEdges kPyramid = build(tables::kPyramidEdges, tables::kPyramidCorners);
constexpr TypeEdges kPrism = build(tables::kPrismEdges, tables::kPrismCorners);
constexpr TypeEdges kHex = build(tables::kHexEdges, tables::kHexCorners);

// Edge vectors of the element, and the triple product (with its corner's sign) of each corner.
template <const TypeEdges& TE>
struct Corners {
  std::array<Vec3, 12> e;
  std::array<double, 8> t;
  Corners(const std::int32_t* n, const Vec3* x) {
    for (int k = 0; k < TE.num_edges; ++k) {
      const auto& ed = TE.edges[static_cast<std::size_t>(k)];
      e[static_cast<std::size_t>(k)] = x[n[ed[1]]] - x[n[ed[0]]];
    }
    for (int c = 0; c < TE.num_corners; ++c) {
      const CornerEdges& ce = TE.corners[static_cast<std::size_t>(c)];
      t[static_cast<std::size_t>(c)] = ce.sign * triple(e[ce.edge[0]], e[ce.edge[1]], e[ce.edge[2]]);
    }
  }
  double min_sj() const {
    std::array<double, 12> inv;
    for (int k = 0; k < TE.num_edges; ++k) {
      const double l = norm(e[static_cast<std::size_t>(k)]);
      inv[static_cast<std::size_t>(k)] = l > 0 ? 1.0 / l : 0.0;  // a zero edge gives the corner 0
    }
    double m = std::numeric_limits<double>::infinity();
    for (int c = 0; c < TE.num_corners; ++c) {
      const CornerEdges& ce = TE.corners[static_cast<std::size_t>(c)];
      const auto a = ce.edge[0], b = ce.edge[1], d = ce.edge[2];
      m = std::min(m, t[static_cast<std::size_t>(c)] * (inv[a] * inv[b] * inv[d]));
    }
    return m;
  }
  // True when every corner certainly exceeds `bound` (geometry.h).
  bool all_exceed(const ScaledJacobianBound& bound) const {
    std::array<double, 12> l2;
    bool all = bound.usable();
    for (int k = 0; k < TE.num_edges; ++k) {
      l2[static_cast<std::size_t>(k)] = norm2(e[static_cast<std::size_t>(k)]);
      all = all && ScaledJacobianBound::length_ok(l2[static_cast<std::size_t>(k)]);
    }
    for (int c = 0; c < TE.num_corners; ++c) {
      const CornerEdges& ce = TE.corners[static_cast<std::size_t>(c)];
      all = all && bound.exceeded_by(t[static_cast<std::size_t>(c)], l2[ce.edge[0]], l2[ce.edge[1]], l2[ce.edge[2]]);
    }
    return all;
  }
};

template <const TypeEdges& TE>
double min_sj_impl(const std::int32_t* n, const Vec3* x) {
  return Corners<TE>(n, x).min_sj();
}

template <const TypeEdges& TE>
double min_with_impl(const std::int32_t* n, const Vec3* x, double q) {
  const Corners<TE> k(n, x);
  return k.all_exceed(ScaledJacobianBound(q)) ? q : std::min(q, k.min_sj());
}

}  // namespace

double fast_min_sj(ElemType t, const std::int32_t* n, const Vec3* x) {
  switch (t) {
    case ElemType::Hex8: return min_sj_impl<kHex>(n, x);
    case ElemType::Prism6: return min_sj_impl<kPrism>(n, x);
    case ElemType::Tet4: return min_sj_impl<kTet>(n, x);
    default: return min_sj_impl<kPyramid>(n, x);
  }
}

double min_with_fast_sj(ElemType t, const std::int32_t* n, const Vec3* x, double q) {
  switch (t) {
    case ElemType::Hex8: return min_with_impl<kHex>(n, x, q);
    case ElemType::Prism6: return min_with_impl<kPrism>(n, x, q);
    case ElemType::Tet4: return min_with_impl<kTet>(n, x, q);
    default: return min_with_impl<kPyramid>(n, x, q);
  }
}

double fast_volume(ElemType t, const std::int32_t* n, const Vec3* x) {
  if (t != ElemType::Hex8) {
    const int nc = corners_per_element(t);
    return element_volume(t, std::span<const std::int32_t>(n, static_cast<std::size_t>(nc)),
                          std::span<const Vec3>(x, static_cast<std::size_t>(*std::max_element(n, n + nc)) + 1));
  }
  // x(u,v,w) = p0 + b u + c v + d w + e uv + f vw + g uw + h uvw on [0,1]^3; det J has degree <= 2
  // per variable, so 2-point Gauss per direction is exact.
  const Vec3 &p0 = x[n[0]], &p1 = x[n[1]], &p2 = x[n[2]], &p3 = x[n[3]], &p4 = x[n[4]], &p5 = x[n[5]], &p6 = x[n[6]],
             &p7 = x[n[7]];
  const Vec3 b = p1 - p0, c = p3 - p0, d = p4 - p0;
  const Vec3 e = (p2 - p1) - (p3 - p0), f = (p7 - p3) - (p4 - p0), g = (p5 - p1) - (p4 - p0);
  const Vec3 h = ((p6 - p2) - (p5 - p1)) - ((p7 - p3) - (p4 - p0));
  static constexpr double q[2] = {0.5 - 0.5 / std::numbers::sqrt3, 0.5 + 0.5 / std::numbers::sqrt3};
  double vol = 0;
  for (double u : q)
    for (double v : q)
      for (double w : q) {
        const Vec3 xu = b + e * v + g * w + h * (v * w);
        const Vec3 xv = c + e * u + f * w + h * (u * w);
        const Vec3 xw = d + f * v + g * u + h * (u * v);
        vol += triple(xu, xv, xw);
      }
  return vol * 0.125;
}

}  // namespace hc::conv
