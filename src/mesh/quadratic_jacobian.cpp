#include "mesh/quadratic_jacobian.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <vector>

#include "util/error.h"

namespace hc {
namespace {

using Ref = std::array<double, 3>;

// Shape functions in Abaqus node order at reference point (r, s, t).
// Tet: r, s, t barycentric-like on the unit tet; prism: (r, s) on the unit triangle, t in [-1, 1];
// hex: [-1, 1]^3.
void shape(ElemType t, const Ref& p, double* N) {
  const double r = p[0], s = p[1], z = p[2];
  switch (t) {
    case ElemType::Tet4: N[0] = 1 - r - s - z; N[1] = r; N[2] = s; N[3] = z; return;
    case ElemType::Tet10: {
      const double L[4] = {1 - r - s - z, r, s, z};
      for (int i = 0; i < 4; ++i) N[i] = L[i] * (2 * L[i] - 1);
      N[4] = 4 * L[0] * L[1]; N[5] = 4 * L[1] * L[2]; N[6] = 4 * L[2] * L[0];
      N[7] = 4 * L[0] * L[3]; N[8] = 4 * L[1] * L[3]; N[9] = 4 * L[2] * L[3];
      return;
    }
    case ElemType::Prism6: {
      const double L[3] = {1 - r - s, r, s};
      for (int i = 0; i < 3; ++i) {
        N[i] = 0.5 * L[i] * (1 - z);
        N[i + 3] = 0.5 * L[i] * (1 + z);
      }
      return;
    }
    case ElemType::Prism15: {
      const double L[3] = {1 - r - s, r, s};
      for (int i = 0; i < 3; ++i) {
        N[i] = 0.5 * L[i] * (2 * L[i] - 1) * (1 - z) - 0.5 * L[i] * (1 - z * z);
        N[i + 3] = 0.5 * L[i] * (2 * L[i] - 1) * (1 + z) - 0.5 * L[i] * (1 - z * z);
      }
      static constexpr int e[3][2] = {{0, 1}, {1, 2}, {2, 0}};
      for (int k = 0; k < 3; ++k) {
        N[6 + k] = 2 * L[e[k][0]] * L[e[k][1]] * (1 - z);
        N[9 + k] = 2 * L[e[k][0]] * L[e[k][1]] * (1 + z);
        N[12 + k] = L[k] * (1 - z * z);
      }
      return;
    }
    case ElemType::Hex8:
    case ElemType::Hex20: {
      static constexpr double c[8][3] = {{-1, -1, -1}, {1, -1, -1}, {1, 1, -1}, {-1, 1, -1},
                                         {-1, -1, 1},  {1, -1, 1},  {1, 1, 1},  {-1, 1, 1}};
      for (int i = 0; i < 8; ++i) {
        const double a = 1 + r * c[i][0], b = 1 + s * c[i][1], d = 1 + z * c[i][2];
        N[i] = t == ElemType::Hex8 ? 0.125 * a * b * d : 0.125 * a * b * d * (r * c[i][0] + s * c[i][1] + z * c[i][2] - 2);
      }
      if (t == ElemType::Hex8) return;
      static constexpr int e[12][2] = {{0, 1}, {1, 2}, {2, 3}, {3, 0}, {4, 5}, {5, 6},
                                       {6, 7}, {7, 4}, {0, 4}, {1, 5}, {2, 6}, {3, 7}};
      for (int k = 0; k < 12; ++k) {
        double m[3];  // mid-edge node position: 0 along the edge's axis
        for (int d = 0; d < 3; ++d) m[d] = 0.5 * (c[e[k][0]][d] + c[e[k][1]][d]);
        double v = 0.25;
        for (int d = 0; d < 3; ++d) {
          const double x = d == 0 ? r : d == 1 ? s : z;
          v *= m[d] == 0 ? (1 - x * x) : (1 + x * m[d]);
        }
        N[8 + k] = v;
      }
      return;
    }
    case ElemType::Pyramid5: break;
  }
  throw Error(ErrorKind::Internal, "jacobian_ratio: no shape functions for pyramids");
}

// Sample points: the reference coordinates of the nodes and the centroid, and the integration
// points CalculiX uses for the type (full and reduced), where it stops on a non-positive det J.
std::vector<Ref> samples(ElemType t) {
  std::vector<Ref> out;
  const double g2 = 1 / std::sqrt(3.0), g3 = std::sqrt(0.6);
  switch (linear_type(t)) {
    case ElemType::Tet4: {
      out = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}, {0.5, 0, 0}, {0.5, 0.5, 0}, {0, 0.5, 0},
             {0, 0, 0.5}, {0.5, 0, 0.5}, {0, 0.5, 0.5}, {0.25, 0.25, 0.25}};
      const double a = 0.1381966011250105, b = 0.5854101966249685;  // 4-point rule (C3D10)
      for (const Ref& p : {Ref{a, a, a}, Ref{b, a, a}, Ref{a, b, a}, Ref{a, a, b}}) out.push_back(p);
      break;
    }
    case ElemType::Prism6:
      for (double z : {-1.0, 0.0, 1.0})
        for (const auto& rs : {std::array<double, 2>{0, 0}, {1, 0}, {0, 1}, {0.5, 0}, {0.5, 0.5}, {0, 0.5}, {1.0 / 3, 1.0 / 3}})
          out.push_back({rs[0], rs[1], z});
      for (double z : {-g3, g3, -g2, g2})  // 3-point triangle x 3 (C3D15) and centroid x 2 (C3D6)
        for (const auto& rs : {std::array<double, 2>{1.0 / 6, 1.0 / 6}, {2.0 / 3, 1.0 / 6}, {1.0 / 6, 2.0 / 3}, {1.0 / 3, 1.0 / 3}})
          out.push_back({rs[0], rs[1], z});
      for (const auto& rs : {std::array<double, 2>{1.0 / 6, 1.0 / 6}, {2.0 / 3, 1.0 / 6}, {1.0 / 6, 2.0 / 3}}) out.push_back({rs[0], rs[1], 0});
      break;
    default:
      for (double z : {-1.0, 0.0, 1.0})
        for (double s : {-1.0, 0.0, 1.0})
          for (double r : {-1.0, 0.0, 1.0}) out.push_back({r, s, z});
      for (double g : {g2, g3})  // 2x2x2 (C3D8, C3D20R) and the outer points of 3x3x3 (C3D20)
        for (double z : {-g, g})
          for (double s : {-g, g})
            for (double r : {-g, g}) out.push_back({r, s, z});
      for (double z : {-g3, 0.0, g3})
        for (double s : {-g3, 0.0, g3})
          for (double r : {-g3, 0.0, g3})
            if (r == 0 || s == 0 || z == 0) out.push_back({r, s, z});
      break;
  }
  return out;
}

}  // namespace

double jacobian_ratio(ElemType t, std::span<const std::int32_t> nodes, std::span<const Vec3> xyz) {
  static const std::vector<Ref> kSamples[kNumElemTypes] = {
      samples(ElemType::Tet4),  {}, samples(ElemType::Prism6), samples(ElemType::Hex8),
      samples(ElemType::Tet10), samples(ElemType::Prism15), samples(ElemType::Hex20)};
  const int n = nodes_per_element(t);
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  double N[20];
  auto x_at = [&](const Ref& p) {
    shape(t, p, N);
    Vec3 x{};
    for (int i = 0; i < n; ++i) x += xyz[nodes[i]] * N[i];
    return x;
  };
  // Central differences of the map: exact enough for a sign and a ratio.
  const double h = 1e-6;
  for (const Ref& p : kSamples[static_cast<int>(t)]) {
    Vec3 d[3];
    for (int k = 0; k < 3; ++k) {
      Ref a = p, b = p;
      a[k] += h;
      b[k] -= h;
      d[k] = (x_at(a) - x_at(b)) / (2 * h);
    }
    const double j = triple(d[0], d[1], d[2]);
    lo = std::min(lo, j);
    hi = std::max(hi, j);
  }
  if (!(hi > 0)) return lo < 0 ? -1.0 : 0.0;
  return lo / hi;
}

}  // namespace hc
