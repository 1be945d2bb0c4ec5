#include "convert/optimise_nodes.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <deque>
#include <limits>

#include "mesh/element_tables.h"
#include "mesh/geometry.h"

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
}  // namespace

double corner_sj_and_grad(const CornerIds& c, std::span<const Vec3> x, Vec3 g[4]) {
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

double corner_sj(const CornerIds& c, std::span<const Vec3> x) {
  const Vec3 o = at(x, c[0]);
  const Vec3 e1 = at(x, c[1]) - o, e2 = at(x, c[2]) - o, e3 = at(x, c[3]) - o;
  const double l = norm(e1) * norm(e2) * norm(e3);
  return l > 0 ? triple(e1, e2, e3) / l : 0.0;
}

double min_corner_sj(std::span<const CornerIds> corners, std::span<const Vec3> x) {
  double m = std::numeric_limits<double>::infinity();
  ScaledJacobianBound bound(m);
  for (const auto& c : corners) {
    // Corners certainly above the minimum so far are skipped without a square root: the same
    // minimum as evaluating all (geometry.h).
    const Vec3 o = at(x, c[0]);
    const Vec3 e1 = at(x, c[1]) - o, e2 = at(x, c[2]) - o, e3 = at(x, c[3]) - o;
    const double t = triple(e1, e2, e3), l1 = norm2(e1), l2 = norm2(e2), l3 = norm2(e3);
    if (bound.certifies(t, l1, l2, l3)) continue;
    const double l = norm(e1) * norm(e2) * norm(e3);  // as corner_sj()
    m = std::min(m, l > 0 ? t / l : 0.0);
    bound = ScaledJacobianBound(m);
  }
  return m;
}

namespace {

// Local sweeps over free nodes for any set of "quality terms" (value(j), grad(j, node)); a move
// is kept only when it raises the minimum of the node's terms. nt: node -> terms (CSR). Each
// sweep only visits nodes whose terms fall below min(target, global minimum + focus), so the
// work goes where the minimum is.
template <class Value, class Grad>
double local_sweeps(std::vector<Vec3>& x, NodeCornersView nt, std::size_t num_terms, std::span<const char> is_free,
                    double target, double focus, int max_sweeps, const Value& value, const Grad& grad_of) {
  constexpr double kSoft = 40;  // soft-min sharpness, in quality units
  // Every term's value, kept current: a move changes only the terms of the moved node.
  std::vector<double> cur(num_terms);
  for (std::size_t j = 0; j < num_terms; ++j) cur[j] = value(static_cast<std::int32_t>(j), x);
  auto global_min = [&] {
    double m = std::numeric_limits<double>::infinity();
    for (double v : cur) m = std::min(m, v);
    return m;
  };
  std::vector<double> step(x.size(), 0.0), trial;
  double gmin = global_min();
  for (int sweep = 0; sweep < max_sweeps; ++sweep) {
    const double bar = std::min(target, gmin + focus);
    bool moved = false;
    for (std::size_t i = 0; i < x.size(); ++i) {
      if (!is_free[i]) continue;
      const auto b = static_cast<std::size_t>(nt.begin[i]), e = static_cast<std::size_t>(nt.begin[i + 1]);
      if (b == e) continue;
      double m = std::numeric_limits<double>::infinity();
      for (std::size_t j = b; j < e; ++j) m = std::min(m, cur[static_cast<std::size_t>(nt.items[j])]);
      if (m >= bar) continue;
      Vec3 grad{};
      double wsum = 0;
      for (std::size_t j = b; j < e; ++j) {
        const double w = std::exp(-kSoft * (cur[static_cast<std::size_t>(nt.items[j])] - m));
        if (w > 1e-4) grad += grad_of(nt.items[j], x, static_cast<std::int32_t>(i)) * w;
        wsum += w;
      }
      grad /= wsum;
      const double gn = norm(grad);
      if (!(gn > 0)) continue;
      if (step[i] == 0) step[i] = 0.05 / gn;  // a first move worth about 0.05 in quality
      const Vec3 dir = grad / gn, old = x[i];
      bool ok = false;
      trial.resize(e - b);
      for (int t = 0; t < 6 && !ok; ++t) {
        x[i] = old + dir * step[i];
        double nm = std::numeric_limits<double>::infinity();
        for (std::size_t j = b; j < e && nm > m; ++j) nm = std::min(nm, trial[j - b] = value(nt.items[j], x));
        if (nm > m + 1e-12) ok = true;  // then every trial value was computed
        else step[i] *= 0.5;
      }
      if (ok) {
        moved = true;
        step[i] *= 1.5;
        for (std::size_t j = b; j < e; ++j) cur[static_cast<std::size_t>(nt.items[j])] = trial[j - b];
      } else {
        x[i] = old;
      }
    }
    gmin = global_min();
    if (!moved) break;
  }
  return gmin;
}

}  // namespace

double improve_nodes_local(std::vector<Vec3>& x, std::span<const CornerIds> corners, NodeCornersView nc,
                           std::span<const char> is_free, double target, double focus, int max_sweeps) {
  auto value = [&](std::int32_t j, std::span<const Vec3> p) { return corner_sj(corners[static_cast<std::size_t>(j)], p); };
  auto grad = [&](std::int32_t j, std::span<const Vec3> p, std::int32_t node) {
    const CornerIds& c = corners[static_cast<std::size_t>(j)];
    Vec3 g[4], r{};
    corner_sj_and_grad(c, p, g);
    for (int k = 0; k < 4; ++k)
      if (c[static_cast<std::size_t>(k)] == node) r += g[k];
    return r;
  };
  return local_sweeps(x, nc, corners.size(), is_free, target, focus, max_sweeps, value, grad);
}

namespace {

// A quality term of the reference optimisation (ReferenceTargets): a corner scaled Jacobian, a
// corner edge-ratio, or one diagonal split of a quad's warp.
enum class TermKind : std::uint8_t { CornerSJ, CornerRatio, WarpSplit02, WarpSplit13 };
struct Term {
  TermKind kind;
  CornerIds n;
};

struct Terms {
  std::vector<Term> terms;
  ReferenceTargets tg;

  double value(std::size_t j, std::span<const Vec3> x) const {
    const Term& t = terms[j];
    switch (t.kind) {
      case TermKind::CornerSJ: return corner_sj(t.n, x);
      case TermKind::CornerRatio: {
        const Vec3& o = at(x, t.n[0]);
        const double l1 = norm(at(x, t.n[1]) - o), l2 = norm(at(x, t.n[2]) - o), l3 = norm(at(x, t.n[3]) - o);
        const double hi = std::max({l1, l2, l3});
        return hi > 0 ? tg.ratio_weight * std::min({l1, l2, l3}) / hi : 0.0;
      }
      default: {
        const int s = t.kind == TermKind::WarpSplit02 ? 0 : 1;
        const Vec3 &a = at(x, t.n[static_cast<std::size_t>(s)]), &b = at(x, t.n[static_cast<std::size_t>(s + 1)]),
                   &c = at(x, t.n[static_cast<std::size_t>(s + 2)]), &d = at(x, t.n[static_cast<std::size_t>((s + 3) % 4)]);
        const Vec3 n1 = cross(b - a, c - a), n2 = cross(c - a, d - a);
        const double cs = dot(n1, n2) / std::max(norm(n1) * norm(n2), 1e-300);
        const double deg = std::acos(std::clamp(cs, -1.0, 1.0)) * (180.0 / 3.14159265358979323846);
        return tg.warp_level - tg.warp_slope * std::max(0.0, deg - tg.warp_start_deg);
      }
    }
  }

  // Gradient with respect to one node: analytic for the scaled Jacobian, central differences
  // for the others (a handful of evaluations; offline only).
  Vec3 grad(std::size_t j, std::vector<Vec3>& x, std::int32_t node) const {
    const Term& t = terms[j];
    Vec3 r{};
    if (t.kind == TermKind::CornerSJ) {
      Vec3 g[4];
      corner_sj_and_grad(t.n, x, g);
      for (int k = 0; k < 4; ++k)
        if (t.n[static_cast<std::size_t>(k)] == node) r += g[k];
      return r;
    }
    Vec3& p = x[static_cast<std::size_t>(node)];
    for (int d = 0; d < 3; ++d) {
      const double keep = p[d], h = 1e-7;
      p[d] = keep + h;
      const double vp = value(j, x);
      p[d] = keep - h;
      const double vm = value(j, x);
      p[d] = keep;
      r[d] = (vp - vm) / (2 * h);
    }
    return r;
  }
};

}  // namespace

double maximise_min_sj(std::vector<Vec3>& x, std::span<const ElementBlock> blocks, std::span<const char> is_free,
                       const ReferenceTargets& targets) {
  Terms T;
  T.tg = targets;
  const auto corners = element_corners(blocks);
  for (const auto& c : corners) T.terms.push_back({TermKind::CornerSJ, c});
  if (targets.ratio_weight > 0)
    for (const auto& c : corners) T.terms.push_back({TermKind::CornerRatio, c});
  if (targets.warp_slope > 0) {
    std::vector<std::array<std::int32_t, 4>> seen;
    for (const auto& blk : blocks)
      for (std::size_t i = 0; i < blk.size(); ++i) {
        const auto e = blk.element(i);
        for (const auto& f : element_table(blk.type).faces) {
          if (f.size != 4) continue;
          CornerIds q{e[f.v[0]], e[f.v[1]], e[f.v[2]], e[f.v[3]]};
          if (std::none_of(q.begin(), q.end(), [&](std::int32_t n) { return is_free[static_cast<std::size_t>(n)]; }))
            continue;
          auto key = q;
          std::sort(key.begin(), key.end());
          if (std::find(seen.begin(), seen.end(), key) != seen.end()) continue;
          seen.push_back(key);
          T.terms.push_back({TermKind::WarpSplit02, q});
          T.terms.push_back({TermKind::WarpSplit13, q});
        }
      }
  }
  std::vector<CornerIds> term_nodes;
  for (const auto& t : T.terms) term_nodes.push_back(t.n);
  const NodeCorners nt = node_corners(term_nodes, x.size());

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
  // -softmin_p of all terms and its gradient; mjac gets the minimum corner scaled Jacobian
  // (the validity guard).
  std::vector<double> val(T.terms.size());
  auto eval = [&](std::vector<Vec3>& pos, double p, Eigen::VectorXd& g, double& mjac) {
    double m = std::numeric_limits<double>::infinity();
    mjac = std::numeric_limits<double>::infinity();
    for (std::size_t j = 0; j < T.terms.size(); ++j) {
      val[j] = T.value(j, pos);
      m = std::min(m, val[j]);
      if (T.terms[j].kind == TermKind::CornerSJ) mjac = std::min(mjac, val[j]);
    }
    double sum = 0;
    for (double v : val) sum += std::exp(-p * (v - m));
    g.setZero();
    for (std::size_t j = 0; j < T.terms.size(); ++j) {
      const double w = std::exp(-p * (val[j] - m)) / sum;
      if (w < 1e-14) continue;
      for (std::int32_t node : T.terms[j].n) {
        const auto v = var[static_cast<std::size_t>(node)];
        if (v < 0) continue;
        const Vec3 gr = T.grad(j, pos, node);
        for (int d = 0; d < 3; ++d) g[3 * v + d] -= w * gr[d];
      }
    }
    return -(m - std::log(sum) / p);
  };
  auto min_all = [&](std::span<const Vec3> pos) {
    double m = std::numeric_limits<double>::infinity();
    for (std::size_t j = 0; j < T.terms.size(); ++j) m = std::min(m, T.value(j, pos));
    return m;
  };
  const std::vector<Vec3> start = x;
  const double start_min = min_all(x);
  if (n > 0) {
    std::vector<Vec3> trial = x;
    for (double p : {10.0, 20.0, 40.0, 80.0, 160.0, 320.0}) {
      Eigen::VectorXd v = pack(x), g(n), gnew(n);
      double mjac = 0;
      double f = eval(x, p, g, mjac);
      std::deque<std::pair<Eigen::VectorXd, Eigen::VectorXd>> hist;  // (s, y) pairs, L-BFGS memory
      for (int it = 0; it < targets.iterations; ++it) {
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
          fnew = eval(trial, p, gnew, mnew);
          // Valid stays valid; a tangled set may never get more tangled.
          if ((mnew > 0 || mnew >= mjac) && fnew <= f + 1e-4 * a * slope) {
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
        mjac = mnew;
        g = gnew;
        if (s.dot(y) > 1e-16) {
          hist.emplace_back(s, y);
          if (hist.size() > 8) hist.pop_front();
        }
        if (converged) break;
      }
    }
  }
  // Polish the true minimum of all terms; a corner scaled Jacobian is a term, so validity holds.
  auto value = [&](std::int32_t j, std::span<const Vec3>) { return T.value(static_cast<std::size_t>(j), x); };
  auto grad = [&](std::int32_t j, std::span<const Vec3>, std::int32_t node) { return T.grad(static_cast<std::size_t>(j), x, node); };
  local_sweeps(x, nt, T.terms.size(), is_free, 2.0, 2.0, targets.polish_sweeps, value, grad);
  // The soft-min phase may trade the true minimum for the rest; never end below the start.
  if (min_all(x) < start_min) x = start;
  return min_corner_sj(corners, x);
}

}  // namespace hc
