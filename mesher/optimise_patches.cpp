#include "mesher/optimise_patches.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <span>

#include <Eigen/Dense>

#include "convert/optimise_nodes.h"
#include "mesh/element_tables.h"
#include "mesh/geometry.h"
#include "mesh/topology.h"

namespace hc {

namespace {

// The weights lambda (on the simplex) of the shortest vector in the convex hull of n vectors
// given by their Gram matrix: Wolfe's min-norm-point algorithm, exact in a finite number of
// steps (Frank-Wolfe variants zig-zag for thousands of iterations on these patches). At the
// optimum every vector's dot product with the shortest one is at least its squared length.
void min_norm_combination(const std::vector<double>& gram, std::size_t n, std::vector<double>& lambda) {
  lambda.assign(n, 0.0);
  if (n == 0) return;
  const auto G = [&](std::size_t i, std::size_t j) { return gram[i * n + j]; };
  double scale = 0;
  std::size_t first = 0;
  for (std::size_t i = 0; i < n; ++i) {
    scale = std::max(scale, G(i, i));
    if (G(i, i) < G(first, first)) first = i;
  }
  std::vector<std::size_t> support = {first};
  lambda[first] = 1;
  std::vector<double> glam(n);
  for (int major = 0; major < 4 * static_cast<int>(n) + 10; ++major) {
    for (std::size_t i = 0; i < n; ++i) {
      glam[i] = 0;
      for (const std::size_t j : support) glam[i] += G(i, j) * lambda[j];
    }
    double ll = 0;
    for (const std::size_t j : support) ll += lambda[j] * glam[j];
    const std::size_t add = static_cast<std::size_t>(std::min_element(glam.begin(), glam.end()) - glam.begin());
    if (ll - glam[add] <= 1e-12 * scale || std::find(support.begin(), support.end(), add) != support.end()) return;
    support.push_back(add);
    for (int minor = 0; minor < static_cast<int>(n) + 2; ++minor) {
      // The affine minimiser over the support: [G 1; 1' 0] [mu; nu] = [0; 1].
      const std::size_t k = support.size();
      const auto ki = static_cast<Eigen::Index>(k);
      Eigen::MatrixXd a = Eigen::MatrixXd::Zero(ki + 1, ki + 1);
      Eigen::VectorXd b = Eigen::VectorXd::Zero(ki + 1);
      for (std::size_t i = 0; i < k; ++i) {
        const auto ii = static_cast<Eigen::Index>(i);
        for (std::size_t j = 0; j < k; ++j) a(ii, static_cast<Eigen::Index>(j)) = G(support[i], support[j]);
        a(ii, ii) += 1e-14 * scale;  // keeps nearly dependent supports solvable
        a(ii, ki) = a(ki, ii) = 1;
      }
      b(ki) = 1;
      const Eigen::VectorXd solution = a.partialPivLu().solve(b);
      if (!solution.allFinite()) return;
      const std::span<const double> mu(solution.data(), k);
      bool inside = true;
      for (std::size_t i = 0; i < k; ++i) inside = inside && mu[i] > 1e-15;
      if (inside) {
        for (std::size_t i = 0; i < k; ++i) lambda[support[i]] = mu[i];
        break;
      }
      // Move toward the affine minimiser until a weight reaches zero, and drop it.
      double theta = 1;
      for (std::size_t i = 0; i < k; ++i)
        if (mu[i] <= 1e-15) {
          const double l = lambda[support[i]];
          if (l - mu[i] > 0) theta = std::min(theta, l / (l - mu[i]));
        }
      for (std::size_t i = 0; i < k; ++i) lambda[support[i]] += theta * (mu[i] - lambda[support[i]]);
      std::erase_if(support, [&](std::size_t j) {
        if (lambda[j] > 1e-15) return false;
        lambda[j] = 0;
        return true;
      });
      if (support.empty()) {  // cannot happen in exact arithmetic; restart from the best vertex
        support = {add};
        lambda[add] = 1;
        break;
      }
    }
  }
}

// Raise the lowest corners by this much per step, to first order (halved until it holds).
constexpr double kGain = 0.01;
// A patch stops once its minimum is this far above the target.
constexpr double kHeadroom = 0.02;
// A patch stops when its minimum rose by less than kStallGain over the last kStall steps.
constexpr int kStall = 20;
constexpr double kStallGain = 1e-4;
// No edge may shrink below this fraction of its length before the patches.
constexpr double kMinEdgeRatio = 0.5;

}  // namespace

PatchStats optimise_patches(Mesh& m, const std::vector<char>& movable, const OptimisePatchOptions& opt,
                            std::vector<double>* q_io) {
  PatchStats st;
  // Elements by global id (block order, as node_to_elements numbers them).
  std::vector<ElemRef> els;
  els.reserve(m.num_elements());
  for (std::uint32_t b = 0; b < m.blocks.size(); ++b)
    for (std::uint32_t i = 0; i < m.blocks[b].size(); ++i) els.push_back({b, i});
  if (els.empty()) return st;
  const auto type = [&](std::uint32_t x) { return m.type(els[x]); };
  const auto nodes = [&](std::uint32_t x) { return m.element(els[x]); };
  std::vector<double> q;
  if (q_io && q_io->size() == els.size()) {
    q = std::move(*q_io);
  } else {
    q.resize(els.size());
    for (std::uint32_t i = 0; i < els.size(); ++i) q[i] = min_scaled_jacobian(type(i), nodes(i), m.nodes);
  }
  st.min_before = st.min_after = *std::min_element(q.begin(), q.end());

  // No type's worst may get worse.
  std::array<double, kNumElemTypes> type_floor;
  type_floor.fill(std::numeric_limits<double>::infinity());
  for (std::uint32_t i = 0; i < els.size(); ++i) {
    double& f = type_floor[static_cast<std::size_t>(type(i))];
    f = std::min(f, q[i]);
  }

  const std::size_t nn = m.nodes.size();
  const std::vector<std::vector<std::uint32_t>> n2e = node_to_elements(m);  // global ids, as els
  const auto elements_of = [&](std::int32_t v) -> const std::vector<std::uint32_t>& { return n2e[static_cast<std::size_t>(v)]; };

  std::vector<std::uint32_t> worst;
  for (std::size_t i = 0; i < els.size(); ++i)
    if (q[i] < opt.target) worst.push_back(static_cast<std::uint32_t>(i));
  std::stable_sort(worst.begin(), worst.end(), [&](std::uint32_t a, std::uint32_t b) { return q[a] < q[b]; });

  std::vector<std::int32_t> local(nn, -1);  // free node -> index in the patch
  std::vector<char> in_patch(els.size(), 0);
  std::vector<std::int32_t> free_nodes;
  std::vector<std::uint32_t> patch;
  // The corners a free node belongs to: only these change.
  struct MovingCorner {
    std::uint32_t k;                     // patch element
    CornerIds node;                      // corner node, then its three neighbours
    std::array<std::int32_t, 4> free;    // their patch-local ids, -1 for a fixed node
    bool active;
  };
  std::vector<MovingCorner> moving;
  // Edges a free node belongs to (each once per element), with the least squared length they may
  // shrink to (a fraction of their length before any patch moved, so that patches one after the
  // other do not shrink an edge again and again): the scaled Jacobian does not see edge lengths,
  // and the steps would otherwise shrink edges towards zero (a prism's side edge to 1e-9 of its
  // length, on pillow_block).
  struct MovingEdge {
    std::int32_t a, b;
    double min_length2;
  };
  std::vector<MovingEdge> moving_edges;
  const std::vector<Vec3> initial = m.nodes;
  std::vector<std::array<Vec3, 4>> active_grad;
  std::vector<std::size_t> active_ids;
  std::vector<Vec3> dir, start_pos;
  std::vector<double> gram, lambda, bound, value;

  for (const std::uint32_t e : worst) {
    if (q[e] >= opt.target) continue;  // raised by an earlier patch
    // Free nodes: the element's movable nodes, then those of the elements around them.
    free_nodes.clear();
    const auto add_free = [&](std::int32_t v) {
      if (movable[static_cast<std::size_t>(v)] && local[static_cast<std::size_t>(v)] < 0) {
        local[static_cast<std::size_t>(v)] = static_cast<std::int32_t>(free_nodes.size());
        free_nodes.push_back(v);
      }
    };
    for (const std::int32_t v : nodes(e)) add_free(v);
    for (int ring = 0; ring < opt.rings; ++ring) {
      const std::size_t n0 = free_nodes.size();
      for (std::size_t i = 0; i < n0; ++i)
        for (const std::uint32_t x : elements_of(free_nodes[i]))
          for (const std::int32_t v : nodes(x)) add_free(v);
    }
    if (free_nodes.empty()) continue;
    ++st.patches;
    patch.clear();
    for (const std::int32_t v : free_nodes)
      for (const std::uint32_t x : elements_of(v))
        if (!in_patch[x]) in_patch[x] = 1, patch.push_back(x);
    // The lowest each patch element may go: what it is, or the worst of its type if lower.
    bound.resize(patch.size());
    moving.clear();
    moving_edges.clear();
    double shortest = std::numeric_limits<double>::infinity();
    for (std::size_t k = 0; k < patch.size(); ++k) {
      const ElemType t = type(patch[k]);
      const auto n = nodes(patch[k]);
      bound[k] = std::min(q[patch[k]], type_floor[static_cast<std::size_t>(t)]);
      const ElementTable& tab = element_table(t);
      for (const CornerTriple& ct : tab.corner_triples) {
        MovingCorner mc{static_cast<std::uint32_t>(k), {n[ct.corner], n[ct.nbr[0]], n[ct.nbr[1]], n[ct.nbr[2]]}, {}, false};
        bool any = false;
        for (std::size_t j = 0; j < 4; ++j) any |= (mc.free[j] = local[static_cast<std::size_t>(mc.node[j])]) >= 0;
        if (any) moving.push_back(mc);
      }
      for (const auto& ed : tab.edges) {
        const std::int32_t a = n[ed[0]], b = n[ed[1]];
        shortest = std::min(shortest, norm(m.nodes[static_cast<std::size_t>(a)] - m.nodes[static_cast<std::size_t>(b)]));
        if (local[static_cast<std::size_t>(a)] >= 0 || local[static_cast<std::size_t>(b)] >= 0)
          moving_edges.push_back({a, b, kMinEdgeRatio * kMinEdgeRatio * norm2(initial[static_cast<std::size_t>(a)] - initial[static_cast<std::size_t>(b)])});
      }
    }
    const auto x = [&](std::int32_t v) -> const Vec3& { return m.nodes[static_cast<std::size_t>(v)]; };
    const auto corner_value = [&](const MovingCorner& mc) { return corner_sj(mc.node, m.nodes); };
    value.resize(moving.size());
    double current = std::numeric_limits<double>::infinity();  // the lowest moving corner
    for (std::size_t i = 0; i < moving.size(); ++i) current = std::min(current, value[i] = corner_value(moving[i]));
    const double first = current;
    double recent = current;  // the minimum kStall steps ago
    for (int it = 0; it < opt.steps && current < opt.target + kHeadroom; ++it) {
      if (it % kStall == kStall - 1) {
        if (current - recent < kStallGain) break;
        recent = current;
      }
      // Ascent direction of the minimum: the shortest vector in the convex hull of the
      // gradients of the active corners (within `band` of it, or that stopped an earlier
      // step), the steepest ascent of a max-min function; a plain or soft sum of the gradients
      // lowers some of the lowest corners while raising others.
      active_ids.clear();
      active_grad.clear();
      for (std::size_t i = 0; i < moving.size(); ++i) {
        const MovingCorner& mc = moving[i];
        if (value[i] > current + opt.band && !mc.active) continue;
        std::array<Vec3, 4> g;
        corner_sj_and_grad(mc.node, m.nodes, g.data());
        active_ids.push_back(i);
        active_grad.push_back(g);
      }
      const std::size_t na = active_ids.size();
      gram.assign(na * na, 0.0);
      for (std::size_t i = 0; i < na; ++i)
        for (std::size_t j = i; j < na; ++j) {
          const MovingCorner &ci = moving[active_ids[i]], &cj = moving[active_ids[j]];
          double d = 0;
          for (std::size_t k = 0; k < 4; ++k)
            for (std::size_t l = 0; l < 4; ++l)
              if (ci.free[k] >= 0 && ci.free[k] == cj.free[l]) d += dot(active_grad[i][k], active_grad[j][l]);
          gram[i * na + j] = gram[j * na + i] = d;
        }
      min_norm_combination(gram, na, lambda);
      dir.assign(free_nodes.size(), Vec3{0, 0, 0});
      for (std::size_t i = 0; i < na; ++i)
        for (std::size_t k = 0; k < 4; ++k)
          if (const std::int32_t j = moving[active_ids[i]].free[k]; j >= 0) dir[static_cast<std::size_t>(j)] += active_grad[i][k] * lambda[i];
      // Along it every active corner rises at rate >= |d|^2 to first order: try the step that
      // would raise them by kGain, at most a tenth of the patch's shortest edge per node, and
      // halve it until every moving corner rises above the lowest (by a tenth of the predicted
      // rise) and stays above its element's bound, and nothing folds.
      double dmax = 0, d2 = 0;
      for (const Vec3& g : dir) dmax = std::max(dmax, norm(g)), d2 += norm2(g);
      if (!(d2 > 1e-24)) break;  // stationary: no direction raises every lowest corner
      const double t0 = std::min(kGain / d2, 0.1 * shortest / dmax);
      start_pos.resize(free_nodes.size());
      for (std::size_t i = 0; i < free_nodes.size(); ++i) start_pos[i] = x(free_nodes[i]);
      const auto move_to = [&](double t) {
        for (std::size_t i = 0; i < free_nodes.size(); ++i) m.nodes[static_cast<std::size_t>(free_nodes[i])] = start_pos[i] + dir[i] * t;
      };
      bool ok = false;
      double t = t0, trial = 0;
      for (int half = 0; half < 16 && !ok; ++half, t *= 0.5) {
        move_to(t);
        trial = std::numeric_limits<double>::infinity();
        ok = true;
        for (std::size_t i = 0; i < moving.size() && ok; ++i) {
          const double s = corner_value(moving[i]);
          trial = std::min(trial, s);
          ok = s > current + 0.1 * t * d2 && s >= bound[moving[i].k];
        }
        for (std::size_t i = 0; i < moving_edges.size() && ok; ++i)
          ok = norm2(x(moving_edges[i].a) - x(moving_edges[i].b)) >= moving_edges[i].min_length2;
        // A hex or prism may fold between positive corners (the check refuses it).
        for (std::size_t k = 0; k < patch.size() && ok; ++k) ok = !folds_inside(type(patch[k]), nodes(patch[k]), m.nodes);
      }
      if (ok) {
        current = trial;
        for (std::size_t i = 0; i < moving.size(); ++i) value[i] = corner_value(moving[i]);
        continue;
      }
      // The corners that stopped the largest step join the active ones.
      move_to(t0);
      bool added = false;
      for (MovingCorner& mc : moving) {
        const double s = corner_value(mc);
        if (!mc.active && (s <= current || s < bound[mc.k])) mc.active = added = true;
      }
      move_to(0);
      if (!added) break;
    }
    if (current > first) {
      ++st.improved;
      for (const std::uint32_t y : patch) q[y] = min_scaled_jacobian(type(y), nodes(y), m.nodes);
    }
    for (const std::uint32_t y : patch) in_patch[y] = 0;
    for (const std::int32_t v : free_nodes) local[static_cast<std::size_t>(v)] = -1;
  }
  st.min_after = *std::min_element(q.begin(), q.end());
  if (q_io) *q_io = std::move(q);
  return st;
}

}  // namespace hc
