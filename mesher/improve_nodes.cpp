#include "mesher/improve_nodes.h"

#include <algorithm>
#include <cmath>
#include <span>

#include "mesh/geometry.h"
#include "util/parallel_chunks.h"

namespace hc {

namespace {

struct Elem {
  ElemType type;
  const std::int32_t* n;
  int nc;
};

std::vector<Elem> flatten(const Mesh& m) {
  std::vector<Elem> els;
  els.reserve(m.num_elements());
  for (const auto& b : m.blocks) {
    const int npe = nodes_per_element(b.type), nc = corners_per_element(b.type);
    for (std::size_t i = 0; i < b.size(); ++i) els.push_back({b.type, b.conn.data() + i * static_cast<std::size_t>(npe), nc});
  }
  return els;
}

// Each element's minimum scaled Jacobian, on every core (each value is computed alone, so the
// result does not depend on the thread count).
std::vector<double> min_scaled_jacobians(const std::vector<Elem>& els, const std::vector<Vec3>& nodes) {
  std::vector<double> q(els.size());
  parallel_chunks(els.size(), 8192, [&](std::size_t, std::size_t b, std::size_t e) {
    for (std::size_t i = b; i < e; ++i)
      q[i] = min_scaled_jacobian(els[i].type, std::span<const std::int32_t>(els[i].n, static_cast<std::size_t>(els[i].nc)), nodes);
  });
  return q;
}

}  // namespace

std::vector<double> element_min_scaled_jacobians(const Mesh& m) { return min_scaled_jacobians(flatten(m), m.nodes); }

ImproveStats improve_nodes(Mesh& m, const std::vector<char>& movable, const NodeConstraint& constrain,
                           const ImproveOptions& opt) {
  ImproveStats st;
  const std::vector<Elem> els = flatten(m);
  const auto sj = [&](const Elem& e) {
    return min_scaled_jacobian(e.type, std::span<const std::int32_t>(e.n, static_cast<std::size_t>(e.nc)), m.nodes);
  };
  std::vector<double> q = min_scaled_jacobians(els, m.nodes);
  st.min_before = st.min_after = els.empty() ? 0 : *std::min_element(q.begin(), q.end());
  if (els.empty()) return st;

  // Node -> elements (CSR).
  const std::size_t nn = m.nodes.size();
  std::vector<std::uint32_t> start(nn + 1, 0);
  for (const auto& e : els)
    for (int k = 0; k < e.nc; ++k) ++start[static_cast<std::size_t>(e.n[k]) + 1];
  for (std::size_t i = 0; i < nn; ++i) start[i + 1] += start[i];
  std::vector<std::uint32_t> adj(start.back());
  {
    std::vector<std::uint32_t> fill(start.begin(), start.end() - 1);
    for (std::size_t i = 0; i < els.size(); ++i)
      for (int k = 0; k < els[i].nc; ++k) adj[fill[static_cast<std::size_t>(els[i].n[k])]++] = static_cast<std::uint32_t>(i);
  }

  std::vector<double> trial;
  std::vector<std::uint32_t> active;
  std::size_t v = 0, b = 0, e = 0;
  // Minimum around v at its current position; the per-element values land in `trial`.
  const auto around = [&]() {
    trial.clear();
    double w = 2;
    for (auto i = b; i < e; ++i) {
      trial.push_back(sj(els[adj[i]]));
      w = std::min(w, trial.back());
    }
    return w;
  };
  // Better corners must not fold an element between them.
  const auto folds_around = [&]() {
    for (auto i = b; i < e; ++i)
      if (const Elem& el = els[adj[i]]; folds_inside(el.type, {el.n, static_cast<std::size_t>(el.nc)}, m.nodes)) return true;
    return false;
  };
  const auto commit = [&]() {
    for (auto i = b; i < e; ++i) q[adj[i]] = trial[i - b];
  };

  std::vector<char> cand(nn, 0);
  // A node is tried again only when something around it changed since its last try (it or a
  // node of one of its elements moved): the tries are deterministic, so one that failed would
  // fail again. The result is the same as retrying every candidate, in a fraction of the time.
  std::vector<char> dirty(nn, 1), next_dirty(nn, 0);
  for (int s = 0; s < opt.sweeps; ++s) {
    std::fill(cand.begin(), cand.end(), 0);
    std::size_t ncand = 0;
    for (std::size_t i = 0; i < els.size(); ++i)
      if (q[i] < opt.target)
        for (int k = 0; k < els[i].nc; ++k) {
          const auto n = static_cast<std::size_t>(els[i].n[k]);
          if (movable[n] && !cand[n]) cand[n] = 1, ++ncand;
        }
    if (s == 0) st.candidates = ncand;
    std::size_t moved = 0;
    for (v = 0; v < nn; ++v) {
      if (!cand[v] || !dirty[v]) continue;
      b = start[v], e = start[v + 1];
      double best = 2;
      double len = 0;  // mean length of the edges from v to the other corners of its elements
      Vec3 centroid{};
      int nlen = 0;
      double penalty = 0;
      for (auto i = b; i < e; ++i) {
        best = std::min(best, q[adj[i]]);
        if (q[adj[i]] < opt.target) penalty += (opt.target - q[adj[i]]) * (opt.target - q[adj[i]]);
        const Elem& el = els[adj[i]];
        Vec3 c{};
        for (int k = 0; k < el.nc; ++k) {
          const Vec3& p = m.nodes[static_cast<std::size_t>(el.n[k])];
          c += p;
          if (static_cast<std::size_t>(el.n[k]) != v) len += norm(p - m.nodes[v]), ++nlen;
        }
        centroid += c / el.nc;
      }
      centroid /= static_cast<double>(e - b);
      len /= std::max(nlen, 1);
      if (!(len > 0) || best >= opt.target) continue;  // neighbours' moves may have fixed it
      const Vec3 start_pos = m.nodes[v];
      Vec3 cur = start_pos;
      bool improved = false;
      const auto try_pos = [&](const Vec3& p) {
        m.nodes[v] = constrain(v, p);
        const double w = around();
        // Better when the minimum rises, or stays while the elements below the target improve
        // (a node whose worst element cannot improve may still fix its other poor ones).
        double pen = 0;
        for (double x : trial) pen += x < opt.target ? (opt.target - x) * (opt.target - x) : 0;
        if ((w > best + 1e-9 || (w >= best && pen < penalty - 1e-12)) && !folds_around()) {
          best = w, penalty = pen, cur = m.nodes[v], improved = true;
          commit();
          return true;
        }
        m.nodes[v] = cur;
        return false;
      };
      for (double t : {1.0, 0.5, 0.25})
        if (try_pos(lerp(start_pos, centroid, t))) break;
      // Steepest ascent of the (non-smooth) minimum. Its gradient alone stalls where elements
      // tie for the minimum, so the direction is that of a soft minimum of the elements near it
      // (central differences), each weighted by exp(-beta (q - min)); backtracking on the hard one.
      const double h = 1e-4 * len;
      constexpr double kBeta = 40;
      for (int it = 0; it < opt.ascent_steps; ++it) {
        active.clear();
        for (auto i = b; i < e; ++i)
          if (q[adj[i]] < best + 0.1) active.push_back(adj[i]);
        Vec3 g{};
        for (auto i : active) {
          const double w = std::exp(-kBeta * (q[i] - best));
          for (int d = 0; d < 3; ++d) {
            Vec3 p = cur;
            p[d] += h;
            m.nodes[v] = p;
            const double fp = sj(els[i]);
            p[d] -= 2 * h;
            m.nodes[v] = p;
            g[d] += w * (fp - sj(els[i])) / (2 * h);
          }
        }
        m.nodes[v] = cur;
        const double gn = norm(g);
        if (!(gn > 0) || !std::isfinite(gn)) break;
        bool step_ok = false;
        for (double step = 0.2 * len; step > 1e-3 * len; step *= 0.5)
          if (try_pos(cur + g * (step / gn))) {
            step_ok = true;
            break;
          }
        if (!step_ok) break;
      }
      m.nodes[v] = cur;
      if (improved) {
        ++moved;
        for (auto i = b; i < e; ++i)
          for (int k = 0; k < els[adj[i]].nc; ++k) {
            const auto n = static_cast<std::size_t>(els[adj[i]].n[k]);
            dirty[n] = next_dirty[n] = 1;  // later in this sweep, earlier ones in the next
          }
      }
    }
    st.moves += moved;
    if (moved == 0) break;
    dirty.swap(next_dirty);
    std::fill(next_dirty.begin(), next_dirty.end(), 0);
  }
  st.min_after = *std::min_element(q.begin(), q.end());
  return st;
}

}  // namespace hc
