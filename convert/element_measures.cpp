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
  std::array<std::uint8_t, 3> edge;
  double sign;
};
struct TypeEdges {
  int num_edges = 0, num_corners = 0;
  std::array<std::array<std::uint8_t, 2>, 12> edges{};
  std::array<CornerEdges, 8> corners{};
};

TypeEdges build(ElemType t) {
  const ElementTable& tab = element_table(t);
  TypeEdges r;
  r.num_edges = static_cast<int>(tab.edges.size());
  r.num_corners = static_cast<int>(tab.corner_triples.size());
  for (int k = 0; k < r.num_edges; ++k) r.edges[static_cast<std::size_t>(k)] = tab.edges[static_cast<std::size_t>(k)];
  for (int c = 0; c < r.num_corners; ++c) {
    const CornerTriple& ct = tab.corner_triples[static_cast<std::size_t>(c)];
    CornerEdges& ce = r.corners[static_cast<std::size_t>(c)];
    ce.sign = 1;
    for (int i = 0; i < 3; ++i)
      for (int k = 0; k < r.num_edges; ++k) {
        const auto& e = tab.edges[static_cast<std::size_t>(k)];
        if (e[0] == ct.corner && e[1] == ct.nbr[i]) ce.edge[static_cast<std::size_t>(i)] = static_cast<std::uint8_t>(k);
        if (e[1] == ct.corner && e[0] == ct.nbr[i]) {
          ce.edge[static_cast<std::size_t>(i)] = static_cast<std::uint8_t>(k);
          ce.sign = -ce.sign;
        }
      }
  }
  return r;
}

const TypeEdges& type_edges(ElemType t) {
  static const TypeEdges tet = build(ElemType::Tet4), pyr = build(ElemType::Pyramid5), pri = build(ElemType::Prism6),
                         hex = build(ElemType::Hex8);
  switch (t) {
    case ElemType::Tet4: return tet;
    case ElemType::Pyramid5: return pyr;
    case ElemType::Prism6: return pri;
    default: return hex;
  }
}

// Edge and corner counts as template arguments: the loops unroll for the common types (the
// statistics of a million output elements spend most of their time here).
template <int NE, int NC>
double min_sj_impl(const TypeEdges& te, const std::int32_t* n, const Vec3* x) {
  std::array<Vec3, 12> e;
  std::array<double, 12> inv;
  for (int k = 0; k < NE; ++k) {
    const auto& ed = te.edges[static_cast<std::size_t>(k)];
    e[static_cast<std::size_t>(k)] = x[n[ed[1]]] - x[n[ed[0]]];
    const double l = norm(e[static_cast<std::size_t>(k)]);
    inv[static_cast<std::size_t>(k)] = l > 0 ? 1.0 / l : 0.0;  // a zero edge gives the corner 0
  }
  double m = std::numeric_limits<double>::infinity();
  for (int c = 0; c < NC; ++c) {
    const CornerEdges& ce = te.corners[static_cast<std::size_t>(c)];
    const auto a = ce.edge[0], b = ce.edge[1], d = ce.edge[2];
    m = std::min(m, ce.sign * triple(e[a], e[b], e[d]) * (inv[a] * inv[b] * inv[d]));
  }
  return m;
}

}  // namespace

double fast_min_sj(ElemType t, const std::int32_t* n, const Vec3* x) {
  const TypeEdges& te = type_edges(t);
  switch (t) {
    case ElemType::Hex8: return min_sj_impl<12, 8>(te, n, x);
    case ElemType::Prism6: return min_sj_impl<9, 6>(te, n, x);
    case ElemType::Tet4: return min_sj_impl<6, 4>(te, n, x);
    default: break;
  }
  std::array<Vec3, 12> e;
  std::array<double, 12> inv;
  for (int k = 0; k < te.num_edges; ++k) {
    const auto& ed = te.edges[static_cast<std::size_t>(k)];
    e[static_cast<std::size_t>(k)] = x[n[ed[1]]] - x[n[ed[0]]];
    const double l = norm(e[static_cast<std::size_t>(k)]);
    inv[static_cast<std::size_t>(k)] = l > 0 ? 1.0 / l : 0.0;  // a zero edge gives the corner 0
  }
  double m = std::numeric_limits<double>::infinity();
  for (int c = 0; c < te.num_corners; ++c) {
    const CornerEdges& ce = te.corners[static_cast<std::size_t>(c)];
    const auto a = ce.edge[0], b = ce.edge[1], d = ce.edge[2];
    m = std::min(m, ce.sign * triple(e[a], e[b], e[d]) * (inv[a] * inv[b] * inv[d]));
  }
  return m;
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
