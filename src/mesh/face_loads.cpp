#include "mesh/face_loads.h"

#include <array>
#include <cmath>

#include "mesh/element_tables.h"
#include "util/error.h"

namespace hc {
namespace {

struct GaussPoint {
  double u, v, w;
};

// Shape functions and their (u, v) derivatives of a face with n nodes (3, 4, 6 or 8).
void face_shape(int n, double u, double v, double* N, double* Nu, double* Nv) {
  switch (n) {
    case 3:
      N[0] = 1 - u - v; N[1] = u; N[2] = v;
      Nu[0] = -1; Nu[1] = 1; Nu[2] = 0;
      Nv[0] = -1; Nv[1] = 0; Nv[2] = 1;
      return;
    case 6: {
      const double l0 = 1 - u - v, l1 = u, l2 = v;
      N[0] = l0 * (2 * l0 - 1); N[1] = l1 * (2 * l1 - 1); N[2] = l2 * (2 * l2 - 1);
      N[3] = 4 * l0 * l1; N[4] = 4 * l1 * l2; N[5] = 4 * l2 * l0;
      Nu[0] = -(4 * l0 - 1); Nu[1] = 4 * l1 - 1; Nu[2] = 0;
      Nu[3] = 4 * (l0 - l1); Nu[4] = 4 * l2; Nu[5] = -4 * l2;
      Nv[0] = -(4 * l0 - 1); Nv[1] = 0; Nv[2] = 4 * l2 - 1;
      Nv[3] = -4 * l1; Nv[4] = 4 * l1; Nv[5] = 4 * (l0 - l2);
      return;
    }
    case 4:
    case 8: {
      static constexpr double cu[4] = {-1, 1, 1, -1}, cv[4] = {-1, -1, 1, 1};
      for (int i = 0; i < 4; ++i) {
        if (n == 4) {
          N[i] = 0.25 * (1 + u * cu[i]) * (1 + v * cv[i]);
          Nu[i] = 0.25 * cu[i] * (1 + v * cv[i]);
          Nv[i] = 0.25 * cv[i] * (1 + u * cu[i]);
        } else {
          const double a = 1 + u * cu[i], b = 1 + v * cv[i], s = u * cu[i] + v * cv[i] - 1;
          N[i] = 0.25 * a * b * s;
          Nu[i] = 0.25 * cu[i] * b * (s + a);
          Nv[i] = 0.25 * cv[i] * a * (s + b);
        }
      }
      if (n == 4) return;
      // Mid-edge nodes 4..7 on edges 0-1 (v=-1), 1-2 (u=1), 2-3 (v=1), 3-0 (u=-1).
      N[4] = 0.5 * (1 - u * u) * (1 - v); Nu[4] = -u * (1 - v); Nv[4] = -0.5 * (1 - u * u);
      N[5] = 0.5 * (1 + u) * (1 - v * v); Nu[5] = 0.5 * (1 - v * v); Nv[5] = -v * (1 + u);
      N[6] = 0.5 * (1 - u * u) * (1 + v); Nu[6] = -u * (1 + v); Nv[6] = 0.5 * (1 - u * u);
      N[7] = 0.5 * (1 - u) * (1 - v * v); Nu[7] = -0.5 * (1 - v * v); Nv[7] = -v * (1 - u);
      return;
    }
  }
  throw Error(ErrorKind::Internal, "face_shape: unsupported face with " + std::to_string(n) + " nodes");
}

// Rules exact for the integrands of flat faces and ample for mildly curved ones.
const std::vector<GaussPoint>& face_rule(int n) {
  // Triangle: 7-point Dunavant rule (degree 5) on the unit triangle, weights sum to 1/2.
  static const std::vector<GaussPoint> tri = [] {
    const double a1 = 0.059715871789770, b1 = 0.470142064105115, a2 = 0.797426985353087, b2 = 0.101286507323456;
    const double w0 = 0.225 / 2, w1 = 0.132394152788506 / 2, w2 = 0.125939180544827 / 2;
    return std::vector<GaussPoint>{{1.0 / 3, 1.0 / 3, w0}, {a1, b1, w1}, {b1, a1, w1}, {b1, b1, w1},
                                   {a2, b2, w2}, {b2, a2, w2}, {b2, b2, w2}};
  }();
  // Quadrilateral: 3x3 Gauss-Legendre.
  static const std::vector<GaussPoint> quad = [] {
    const double x[3] = {-std::sqrt(0.6), 0, std::sqrt(0.6)}, w[3] = {5.0 / 9, 8.0 / 9, 5.0 / 9};
    std::vector<GaussPoint> r;
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) r.push_back({x[i], x[j], w[i] * w[j]});
    return r;
  }();
  return (n == 3 || n == 6) ? tri : quad;
}

}  // namespace

std::vector<std::int32_t> face_all_nodes(const Mesh& m, const ElementFace& f) {
  std::vector<std::int32_t> out(f.nodes.begin(), f.nodes.begin() + f.size);
  const ElemType t = m.type(f.elem);
  if (!is_quadratic(t)) return out;
  const auto e = m.element(f.elem);
  const auto& tab = element_table(t);
  const LocalFace& lf = tab.faces[f.local];
  const int nc = corners_per_element(t);
  for (int i = 0; i < lf.size; ++i) {
    const std::uint8_t a = lf.v[i], b = lf.v[(i + 1) % lf.size];
    for (std::size_t k = 0; k < tab.edges.size(); ++k)
      if ((tab.edges[k][0] == a && tab.edges[k][1] == b) || (tab.edges[k][0] == b && tab.edges[k][1] == a)) {
        out.push_back(e[nc + k]);
        break;
      }
  }
  if (out.size() != static_cast<std::size_t>(2 * f.size))
    throw Error(ErrorKind::Internal, "face_all_nodes: a face edge is not an element edge");
  return out;
}

std::vector<double> face_node_weights(const Mesh& m, const ElementFace& f) {
  const std::vector<std::int32_t> nodes = face_all_nodes(m, f);
  const int n = static_cast<int>(nodes.size());
  std::vector<double> w(n, 0.0);
  double N[8], Nu[8], Nv[8];
  for (const GaussPoint& g : face_rule(n)) {
    face_shape(n, g.u, g.v, N, Nu, Nv);
    Vec3 xu{}, xv{};
    for (int i = 0; i < n; ++i) {
      xu += m.nodes[nodes[i]] * Nu[i];
      xv += m.nodes[nodes[i]] * Nv[i];
    }
    const double da = norm(cross(xu, xv)) * g.w;
    for (int i = 0; i < n; ++i) w[i] += N[i] * da;
  }
  return w;
}

std::map<std::int32_t, Vec3> consistent_nodal_forces(const Mesh& m, const std::vector<ElementFace>& faces,
                                                      const Vec3& total) {
  std::map<std::int32_t, double> weight;
  double area = 0;
  for (const ElementFace& f : faces) {
    const auto nodes = face_all_nodes(m, f);
    const auto w = face_node_weights(m, f);
    for (std::size_t i = 0; i < nodes.size(); ++i) {
      weight[nodes[i]] += w[i];
      area += w[i];
    }
  }
  if (!(area > 0)) throw Error(ErrorKind::BadInput, "force load: the surface has no area");
  std::map<std::int32_t, Vec3> out;
  for (const auto& [node, w] : weight) out[node] = total * (w / area);
  return out;
}

}  // namespace hc
