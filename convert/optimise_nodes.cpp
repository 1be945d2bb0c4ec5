#include "convert/optimise_nodes.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <deque>
#include <limits>

#include "mesh/element_tables.h"

namespace hc {

std::vector<CornerIds> element_corners(std::span<const ElementBlock> blocks) {
  std::vector<CornerIds> out;
  for (const auto& blk : blocks) {
    const auto& tab = element_table(blk.type);
    for (std::size_t i = 0; i < blk.size(); ++i) {
      const auto e = blk.element(i);
      for (const auto& ct : tab.corner_triples)
        out.push_back({e[ct.corner], e[ct.nbr[0]], e[ct.nbr[1]], e[ct.nbr[2]]});
    }
  }
  return out;
}

NodeCorners node_corners(std::span<const CornerIds> corners, std::size_t num_nodes) {
  NodeCorners nc;
  nc.begin.assign(num_nodes + 1, 0);
  for (const auto& c : corners)
    for (auto n : c) ++nc.begin[static_cast<std::size_t>(n) + 1];
  for (std::size_t i = 0; i < num_nodes; ++i) nc.begin[i + 1] += nc.begin[i];
  nc.items.resize(static_cast<std::size_t>(nc.begin.back()));
  std::vector<std::int32_t> fill(nc.begin.begin(), nc.begin.end() - 1);
  for (std::size_t j = 0; j < corners.size(); ++j)
    for (auto n : corners[j]) nc.items[static_cast<std::size_t>(fill[static_cast<std::size_t>(n)]++)] = static_cast<std::int32_t>(j);
  return nc;
}

namespace {

const Vec3& at(std::span<const Vec3> x, std::int32_t i) { return x[static_cast<std::size_t>(i)]; }

// Scaled Jacobian of a corner and its gradient with respect to the four nodes.
double sj_and_grad(const CornerIds& c, std::span<const Vec3> x, Vec3 g[4]) {
  const Vec3 o = at(x, c[0]);
  const Vec3 e1 = at(x, c[1]) - o, e2 = at(x, c[2]) - o, e3 = at(x, c[3]) - o;
  const double l1 = norm(e1), l2 = norm(e2), l3 = norm(e3);
  if (!(l1 > 0 && l2 > 0 && l3 > 0)) {
    for (int k = 0; k < 4; ++k) g[k] = {};
    return 0;
  }
  const double inv = 1.0 / (l1 * l2 * l3);
  const double s = triple(e1, e2, e3) * inv;
  g[1] = cross(e2, e3) * inv - e1 * (s / (l1 * l1));
  g[2] = cross(e3, e1) * inv - e2 * (s / (l2 * l2));
  g[3] = cross(e1, e2) * inv - e3 * (s / (l3 * l3));
  g[0] = -(g[1] + g[2] + g[3]);
  return s;
}

}  // namespace

double corner_sj(const CornerIds& c, std::span<const Vec3> x) {
  const Vec3 o = at(x, c[0]);
  const Vec3 e1 = at(x, c[1]) - o, e2 = at(x, c[2]) - o, e3 = at(x, c[3]) - o;
  const double l = norm(e1) * norm(e2) * norm(e3);
  return l > 0 ? triple(e1, e2, e3) / l : 0.0;
}

double min_corner_sj(std::span<const CornerIds> corners, std::span<const Vec3> x) {
  double m = std::numeric_limits<double>::infinity();
  for (const auto& c : corners) m = std::min(m, corner_sj(c, x));
  return m;
}

double improve_nodes_local(std::vector<Vec3>& x, std::span<const CornerIds> corners, const NodeCorners& nc,
                           std::span<const char> is_free, double target, int max_sweeps) {
  constexpr double kSoft = 40;  // soft-min sharpness, in scaled-Jacobian units
  std::vector<double> step(x.size(), 0.0);
  for (int sweep = 0; sweep < max_sweeps; ++sweep) {
    bool moved = false;
    for (std::size_t i = 0; i < x.size(); ++i) {
      if (!is_free[i]) continue;
      const auto b = static_cast<std::size_t>(nc.begin[i]), e = static_cast<std::size_t>(nc.begin[i + 1]);
      if (b == e) continue;
      double m = std::numeric_limits<double>::infinity(), lmin = std::numeric_limits<double>::infinity();
      for (std::size_t j = b; j < e; ++j) {
        const CornerIds& c = corners[static_cast<std::size_t>(nc.items[j])];
        m = std::min(m, corner_sj(c, x));
        for (int k = 1; k < 4; ++k) lmin = std::min(lmin, norm2(at(x, c[static_cast<std::size_t>(k)]) - at(x, c[0])));
      }
      if (m >= target) continue;
      Vec3 grad{};
      double wsum = 0;
      for (std::size_t j = b; j < e; ++j) {
        const CornerIds& c = corners[static_cast<std::size_t>(nc.items[j])];
        Vec3 g[4];
        const double s = sj_and_grad(c, x, g);
        const double w = std::exp(-kSoft * (s - m));
        for (int k = 0; k < 4; ++k)
          if (c[static_cast<std::size_t>(k)] == static_cast<std::int32_t>(i)) grad += g[k] * w;
        wsum += w;
      }
      grad /= wsum;
      const double gn = norm(grad);
      if (!(gn > 0)) continue;
      if (step[i] == 0) step[i] = 0.1 * std::sqrt(lmin);
      const Vec3 dir = grad / gn, old = x[i];
      bool ok = false;
      for (int t = 0; t < 6 && !ok; ++t) {
        x[i] = old + dir * step[i];
        double nm = std::numeric_limits<double>::infinity();
        for (std::size_t j = b; j < e; ++j) nm = std::min(nm, corner_sj(corners[static_cast<std::size_t>(nc.items[j])], x));
        if (nm > m + 1e-12) ok = true;
        else step[i] *= 0.5;
      }
      if (ok) {
        moved = true;
        step[i] *= 1.5;
      } else {
        x[i] = old;
      }
    }
    if (!moved) break;
  }
  return min_corner_sj(corners, x);
}

namespace {

// Soft minimum of all corners' scaled Jacobians and its gradient over the free variables.
struct SoftMin {
  std::span<const CornerIds> corners;
  std::span<const std::int32_t> var_of_node;  // -1 for fixed nodes
  double p = 10;

  // Returns -softmin (to minimise); min_out gets the true minimum.
  double eval(std::span<const Vec3> x, Eigen::VectorXd* grad, double* min_out) const {
    std::vector<double> s(corners.size());
    double m = std::numeric_limits<double>::infinity();
    for (std::size_t j = 0; j < corners.size(); ++j) m = std::min(m, s[j] = corner_sj(corners[j], x));
    if (min_out) *min_out = m;
    double sum = 0;
    for (double v : s) sum += std::exp(-p * (v - m));
    const double f = -(m - std::log(sum) / p);
    if (grad) {
      grad->setZero();
      for (std::size_t j = 0; j < corners.size(); ++j) {
        const double w = std::exp(-p * (s[j] - m)) / sum;
        if (w < 1e-14) continue;
        Vec3 g[4];
        sj_and_grad(corners[j], x, g);
        for (int k = 0; k < 4; ++k) {
          const auto v = var_of_node[static_cast<std::size_t>(corners[j][static_cast<std::size_t>(k)])];
          if (v < 0) continue;
          for (int d = 0; d < 3; ++d) (*grad)[3 * v + d] -= w * g[k][d];
        }
      }
    }
    return f;
  }
};

}  // namespace

double maximise_min_sj(std::vector<Vec3>& x, std::span<const CornerIds> corners, std::span<const char> is_free) {
  std::vector<std::int32_t> var(x.size(), -1);
  std::vector<std::size_t> free_nodes;
  for (std::size_t i = 0; i < x.size(); ++i)
    if (is_free[i]) {
      var[i] = static_cast<std::int32_t>(free_nodes.size());
      free_nodes.push_back(i);
    }
  const auto n = static_cast<Eigen::Index>(3 * free_nodes.size());
  auto pack = [&](const std::vector<Vec3>& pos) {
    Eigen::VectorXd v(n);
    for (std::size_t k = 0; k < free_nodes.size(); ++k)
      for (int d = 0; d < 3; ++d) v[static_cast<Eigen::Index>(3 * k) + d] = pos[free_nodes[k]][d];
    return v;
  };
  auto unpack = [&](const Eigen::VectorXd& v, std::vector<Vec3>& pos) {
    for (std::size_t k = 0; k < free_nodes.size(); ++k)
      for (int d = 0; d < 3; ++d) pos[free_nodes[k]][d] = v[static_cast<Eigen::Index>(3 * k) + d];
  };
  if (n > 0) {
    std::vector<Vec3> trial = x;
    for (double p : {10.0, 20.0, 40.0, 80.0, 160.0, 320.0}) {
      const SoftMin obj{corners, var, p};
      Eigen::VectorXd v = pack(x), g(n), gnew(n);
      double mcur = 0;
      double f = obj.eval(x, &g, &mcur);
      std::deque<std::pair<Eigen::VectorXd, Eigen::VectorXd>> hist;  // (s, y) pairs, L-BFGS memory
      for (int it = 0; it < 300; ++it) {
        // L-BFGS two-loop recursion.
        Eigen::VectorXd q = g;
        std::vector<double> alpha(hist.size());
        for (std::size_t h = hist.size(); h-- > 0;) {
          alpha[h] = hist[h].first.dot(q) / hist[h].second.dot(hist[h].first);
          q -= alpha[h] * hist[h].second;
        }
        if (!hist.empty()) q *= hist.back().first.dot(hist.back().second) / hist.back().second.squaredNorm();
        else q *= 0.01 / std::max(g.norm(), 1e-12);
        for (std::size_t h = 0; h < hist.size(); ++h) {
          const double beta = hist[h].second.dot(q) / hist[h].second.dot(hist[h].first);
          q += (alpha[h] - beta) * hist[h].first;
        }
        Eigen::VectorXd d = -q;
        double slope = g.dot(d);
        if (!(slope < 0)) {
          hist.clear();
          d = -g * (0.01 / std::max(g.norm(), 1e-12));
          slope = g.dot(d);
        }
        double a = 1, fnew = 0, mnew = 0;
        bool ok = false;
        for (int ls = 0; ls < 30; ++ls, a *= 0.5) {
          unpack(v + a * d, trial);
          fnew = obj.eval(trial, &gnew, &mnew);
          if (mnew > 0 && fnew <= f + 1e-4 * a * slope) {
            ok = true;
            break;
          }
        }
        if (!ok) break;
        const Eigen::VectorXd s = a * d, y = gnew - g;
        v += s;
        x = trial;
        const bool converged = f - fnew < 1e-10;
        f = fnew;
        g = gnew;
        if (s.dot(y) > 1e-16) {
          hist.emplace_back(s, y);
          if (hist.size() > 8) hist.pop_front();
        }
        if (converged) break;
      }
    }
  }
  const NodeCorners nc = node_corners(corners, x.size());
  return improve_nodes_local(x, corners, nc, is_free, 2.0, 400);
}

}  // namespace hc
