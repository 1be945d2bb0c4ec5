#include "mesher/improve_nodes.h"

#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <limits>
#include <span>

#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for_each.h>

#include "mesh/element_tables.h"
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

std::array<double, kNumElemTypes> type_minima(const Mesh& m) {
  std::array<double, kNumElemTypes> worst;
  worst.fill(1);
  for (const ElementBlock& blk : m.blocks) {
    double& w = worst[static_cast<std::size_t>(blk.type)];
    for (std::size_t i = 0; i < blk.size(); ++i) w = std::min(w, min_scaled_jacobian(blk.type, blk.element(i), m.nodes));
  }
  return worst;
}

namespace {

// One corner folded into a running minimum exactly as min_scaled_jacobian_below does it, so
// that a minimum assembled from parts of an element is bit for bit its min_scaled_jacobian.
void fold_corner(const CornerTriple& ct, const std::int32_t* n, const std::vector<Vec3>& x, double& m) {
  const Vec3& o = x[static_cast<std::size_t>(n[ct.corner])];
  const Vec3 a = x[static_cast<std::size_t>(n[ct.nbr[0]])] - o, b = x[static_cast<std::size_t>(n[ct.nbr[1]])] - o,
             d = x[static_cast<std::size_t>(n[ct.nbr[2]])] - o;
  const double tr = triple(a, b, d);
  if (ScaledJacobianBound(m).certifies(tr, norm2(a), norm2(b), norm2(d))) return;
  const double l = norm(a) * norm(b) * norm(d);
  m = std::min(m, l > 0 ? tr / l : 0.0);
}

// An element around the node being optimised: the minimum over its corners that do not involve
// the node (fixed while only that node moves) and the corners that do, so each trial position
// re-evaluates only those.
struct Around {
  std::uint32_t el;
  double fixed;
  std::uint8_t nmoving;
  std::array<std::uint8_t, 8> moving;
};

}  // namespace

ImproveStats improve_nodes(Mesh& m, const std::vector<char>& movable, const NodeConstraint& constrain,
                           const ImproveOptions& opt, std::vector<double>* q_io) {
  ImproveStats st;
  const std::vector<Elem> els = flatten(m);
  std::vector<double> q;
  if (q_io && q_io->size() == els.size()) q.swap(*q_io);
  else q = min_scaled_jacobians(els, m.nodes);
  st.min_before = st.min_after = els.empty() ? 0 : *std::min_element(q.begin(), q.end());
  if (els.empty()) {
    if (q_io) q_io->swap(q);
    return st;
  }

  // The lowest an element may fall to: the minimum around its node, and with keep_type_minima
  // also the worst of its type as it was, so that no type's worst gets worse.
  std::array<double, kNumElemTypes> type_floor;
  type_floor.fill(-std::numeric_limits<double>::infinity());
  if (opt.keep_type_minima) {
    type_floor.fill(std::numeric_limits<double>::infinity());
    for (std::size_t i = 0; i < els.size(); ++i) {
      double& f = type_floor[static_cast<std::size_t>(els[i].type)];
      f = std::min(f, q[i]);
    }
  }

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

  // The scaled Jacobian of a's element at its node's current position.
  const auto sj = [&](const Around& a) {
    const Elem& el = els[a.el];
    const auto corners = element_table(el.type).corner_triples;
    double w = a.fixed;
    for (int k = 0; k < a.nmoving; ++k) fold_corner(corners[a.moving[static_cast<std::size_t>(k)]], el.n, m.nodes, w);
    return w;
  };

  // A node is tried again only when something around it changed since its last try (it or a
  // node of one of its elements moved): the tries are deterministic, so one that failed would
  // fail again. The result is the same as retrying every candidate, in a fraction of the time.
  // Set from several threads (always to 1), hence atomic_ref.
  std::vector<char> dirty(nn, 1), next_dirty(nn, 0);
  const auto mark = [](char& c) { std::atomic_ref<char>(c).store(1, std::memory_order_relaxed); };

  struct Scratch {
    std::vector<Around> ar;            // the elements around v, in adj order
    std::vector<std::uint32_t> order;  // positions in ar, worst element first
    std::vector<double> trial;
    // The other ends of v's edges, with the least squared length each may shrink to.
    std::vector<std::pair<std::int32_t, double>> edges;
  };
  const std::vector<Vec3> initial = opt.min_edge_ratio > 0 ? m.nodes : std::vector<Vec3>{};
  tbb::enumerable_thread_specific<Scratch> scratch;
  // One try of node v (what the sequential sweep does at v); true when v moved. It reads and
  // writes only v, the elements around v and their nodes' dirty flags.
  const auto visit = [&](std::size_t v, Scratch& sc) {
    if (!std::atomic_ref<char>(dirty[v]).load(std::memory_order_relaxed)) return false;
    const std::size_t b = start[v], e = start[v + 1];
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
    if (!(len > 0) || best >= opt.target) return false;  // neighbours' moves may have fixed it
    auto& ar = sc.ar;
    auto& order = sc.order;
    auto& trial = sc.trial;
    auto& edges = sc.edges;
    ar.clear();
    order.clear();
    edges.clear();
    for (auto i = b; i < e; ++i) {
      const Elem& el = els[adj[i]];
      const auto corners = element_table(el.type).corner_triples;
      Around a{adj[i], std::numeric_limits<double>::infinity(), 0, {}};
      for (std::size_t c = 0; c < corners.size(); ++c) {
        const CornerTriple& ct = corners[c];
        const auto is_v = [&](std::uint8_t k) { return static_cast<std::size_t>(el.n[k]) == v; };
        if (is_v(ct.corner) || is_v(ct.nbr[0]) || is_v(ct.nbr[1]) || is_v(ct.nbr[2])) a.moving[a.nmoving++] = static_cast<std::uint8_t>(c);
        else fold_corner(ct, el.n, m.nodes, a.fixed);
      }
      order.push_back(static_cast<std::uint32_t>(ar.size()));
      ar.push_back(a);
      for (const auto& ed : element_table(el.type).edges) {
        if (initial.empty()) break;  // no edge bound
        const std::int32_t x = el.n[ed[0]], y = el.n[ed[1]];
        if (static_cast<std::size_t>(x) != v && static_cast<std::size_t>(y) != v) continue;
        const std::int32_t w = static_cast<std::size_t>(x) == v ? y : x;
        edges.emplace_back(w, opt.min_edge_ratio * opt.min_edge_ratio * norm2(initial[v] - initial[static_cast<std::size_t>(w)]));
      }
    }
    // The element most likely to fall below the minimum first: a trial is rejected at the first.
    std::stable_sort(order.begin(), order.end(), [&](std::uint32_t x, std::uint32_t y) { return q[ar[x].el] < q[ar[y].el]; });
    trial.resize(ar.size());
    const auto folds_around = [&]() {
      for (const Around& a : ar)
        if (const Elem& el = els[a.el]; folds_inside(el.type, {el.n, static_cast<std::size_t>(el.nc)}, m.nodes)) return true;
      return false;
    };
    const Vec3 start_pos = m.nodes[v];
    Vec3 cur = start_pos;
    bool improved = false;
    const auto try_pos = [&](const Vec3& p) {
      m.nodes[v] = constrain(v, p);
      for (const auto& [w, min_length2] : edges)
        if (norm2(m.nodes[v] - m.nodes[static_cast<std::size_t>(w)]) < min_length2) {
          m.nodes[v] = cur;
          return false;
        }
      // Better when the minimum rises, or stays while the elements below the target improve
      // (a node whose worst element cannot improve may still fix its other poor ones): never
      // when an element falls below the minimum, so the first such ends the trial.
      bool below = false;
      for (const std::uint32_t j : order)
        if ((trial[j] = sj(ar[j])) < std::max(best, type_floor[static_cast<std::size_t>(els[ar[j].el].type)])) {
          below = true;
          break;
        }
      if (!below) {
        double w = 2, pen = 0;
        for (double x : trial) w = std::min(w, x), pen += x < opt.target ? (opt.target - x) * (opt.target - x) : 0;
        if ((w > best + 1e-9 || (w >= best && pen < penalty - 1e-12)) && !folds_around()) {
          best = w, penalty = pen, cur = m.nodes[v], improved = true;
          for (std::size_t j = 0; j < ar.size(); ++j) q[ar[j].el] = trial[j];
          return true;
        }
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
      Vec3 g{};
      for (const Around& a : ar) {
        const double qa = q[a.el];
        if (!(qa < best + 0.1)) continue;
        const double w = std::exp(-kBeta * (qa - best));
        for (int d = 0; d < 3; ++d) {
          Vec3 p = cur;
          p[d] += h;
          m.nodes[v] = p;
          const double fp = sj(a);
          p[d] -= 2 * h;
          m.nodes[v] = p;
          g[d] += w * (fp - sj(a)) / (2 * h);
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
    if (improved)
      for (auto i = b; i < e; ++i)
        for (int k = 0; k < els[adj[i]].nc; ++k) {
          const auto n = static_cast<std::size_t>(els[adj[i]].n[k]);
          mark(dirty[n]), mark(next_dirty[n]);  // later in this sweep, earlier ones in the next
        }
    return improved;
  };

  // A sweep tries the candidates in ascending order, each seeing the moves of those before it.
  // Two candidates depend on each other only when they share an element (a try reads and writes
  // nothing else), so each element queues its candidates in ascending order and a candidate runs
  // once it heads the queues of all its elements; the others run alongside. The moves are those
  // of one thread in that order, whatever the thread count.
  std::vector<char> cand(nn, 0);
  std::vector<std::uint32_t> cands, chain_start(els.size() + 1, 0), chain, turn(els.size(), 0), need;
  std::vector<std::int64_t> pos(nn, -1);
  std::vector<std::atomic<std::uint32_t>> heads;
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
    cands.clear();
    for (std::size_t v = 0; v < nn; ++v)
      if (cand[v]) pos[v] = static_cast<std::int64_t>(cands.size()), cands.push_back(static_cast<std::uint32_t>(v));
    // Each element's queue: its distinct candidates, ascending.
    need.assign(cands.size(), 0);
    chain.clear();
    for (std::size_t i = 0; i < els.size(); ++i) {
      const auto first = chain.size();
      for (int k = 0; k < els[i].nc; ++k)
        if (const auto n = static_cast<std::size_t>(els[i].n[k]); cand[n]) {
          const auto c = static_cast<std::uint32_t>(pos[n]);
          if (std::find(chain.begin() + static_cast<std::ptrdiff_t>(first), chain.end(), c) == chain.end()) chain.push_back(c), ++need[c];
        }
      std::sort(chain.begin() + static_cast<std::ptrdiff_t>(first), chain.end());
      chain_start[i + 1] = static_cast<std::uint32_t>(chain.size());
      turn[i] = chain_start[i];
    }
    heads = std::vector<std::atomic<std::uint32_t>>(cands.size());
    for (std::size_t i = 0; i < els.size(); ++i)
      if (chain_start[i] < chain_start[i + 1]) heads[chain[chain_start[i]]].fetch_add(1, std::memory_order_relaxed);
    std::vector<std::uint32_t> ready;
    for (std::size_t c = 0; c < cands.size(); ++c)
      if (heads[c].load(std::memory_order_relaxed) == need[c]) ready.push_back(static_cast<std::uint32_t>(c));
    std::atomic<std::size_t> moved{0};
    const auto run = [&](std::uint32_t c, Scratch& sc, auto&& more) {
      for (;;) {
        const std::size_t v = cands[c];
        if (visit(v, sc)) moved.fetch_add(1, std::memory_order_relaxed);
        // Hand each of v's elements on to its next candidate; those now heading all their
        // queues may run (one here, the others as new tasks).
        std::int64_t next = -1;
        for (auto i = start[v]; i < start[v + 1]; ++i) {
          const std::uint32_t el = adj[i];
          if (i > start[v] && adj[i - 1] == el) continue;  // v twice in it (its entries are adjacent)
          if (++turn[el] == chain_start[el + 1]) continue;
          const std::uint32_t u = chain[turn[el]];
          if (heads[u].fetch_add(1, std::memory_order_acq_rel) + 1 == need[u]) {
            if (next < 0) next = u;
            else more(u);
          }
        }
        if (next < 0) return;
        c = static_cast<std::uint32_t>(next);
      }
    };
    tbb::parallel_for_each(ready.begin(), ready.end(), [&](std::uint32_t c, tbb::feeder<std::uint32_t>& feeder) {
      run(c, scratch.local(), [&](std::uint32_t u) { feeder.add(u); });
    });
    for (const std::uint32_t v : cands) pos[v] = -1;
    st.moves += moved.load();
    if (moved.load() == 0) break;
    dirty.swap(next_dirty);
    std::fill(next_dirty.begin(), next_dirty.end(), 0);
  }
  st.min_after = *std::min_element(q.begin(), q.end());
  if (q_io) q_io->swap(q);
  return st;
}

}  // namespace hc
