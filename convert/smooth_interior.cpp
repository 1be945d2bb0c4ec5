#include "convert/smooth_interior.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <vector>

#include <tbb/parallel_for.h>

#include "convert/element_measures.h"
#include "convert/optimise_nodes.h"
#include "mesh/element_tables.h"
#include "mesh/geometry.h"

namespace hc::conv {

namespace {

struct El {
  ElemType type;
  const std::int32_t* n;
};

// True when every face of v's elements that contains v is shared by two of them. faces: scratch.
bool is_interior(std::int32_t v, std::span<const std::uint32_t> inc, const std::vector<El>& els,
                 std::vector<std::array<std::int32_t, 4>>& faces) {
  faces.clear();
  for (auto i : inc) {
    const El& e = els[i];
    for (const auto& f : element_table(e.type).faces) {
      std::array<std::int32_t, 4> k{-1, -1, -1, -1};
      const int size = std::min<int>(f.size, 4);  // faces have 3 or 4 nodes; bounds it for GCC
      bool with_v = false;
      for (int j = 0; j < size; ++j) {
        k[static_cast<std::size_t>(j)] = e.n[f.v[j]];
        with_v = with_v || k[static_cast<std::size_t>(j)] == v;
      }
      if (!with_v) continue;
      std::sort(k.begin(), k.begin() + size);
      faces.push_back(k);
    }
  }
  std::sort(faces.begin(), faces.end());
  for (std::size_t i = 0; i < faces.size();) {
    std::size_t j = i + 1;
    while (j < faces.size() && faces[j] == faces[i]) ++j;
    if (j - i != 2) return false;
    i = j;
  }
  return !faces.empty();
}

}  // namespace

SmoothStats smooth_interior(Mesh& m, const SmoothOptions& opt) {
  SmoothStats st;
  std::vector<El> els;
  els.reserve(m.num_elements());
  for (const auto& b : m.blocks) {
    const auto npe = static_cast<std::size_t>(nodes_per_element(b.type));
    for (std::size_t i = 0; i < b.size(); ++i) els.push_back({linear_type(b.type), b.conn.data() + i * npe});
  }
  if (els.empty()) return st;
  auto sj = [&](const El& e) { return fast_min_sj(e.type, e.n, m.nodes.data()); };
  std::vector<double> q(els.size());
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, els.size(), 4096), [&](const auto& r) {
    for (std::size_t i = r.begin(); i != r.end(); ++i) q[i] = sj(els[i]);
  });
  st.min_sj_before = st.min_sj_after = *std::min_element(q.begin(), q.end());
  const double bar = std::min(opt.cap, std::max(opt.target, st.min_sj_before + opt.focus));

  // Candidates: the nodes of elements below the target; their incident elements (CSR).
  std::vector<std::int32_t> cand_of(m.nodes.size(), -1), cand;
  for (std::size_t i = 0; i < els.size(); ++i) {
    if (q[i] >= bar) continue;
    for (int k = 0, nc = corners_per_element(els[i].type); k < nc; ++k) {
      const auto v = static_cast<std::size_t>(els[i].n[k]);
      if (cand_of[v] < 0) {
        cand_of[v] = 0;
        cand.push_back(static_cast<std::int32_t>(v));
      }
    }
  }
  if (cand.empty()) return st;
  std::sort(cand.begin(), cand.end());
  for (std::size_t c = 0; c < cand.size(); ++c) cand_of[static_cast<std::size_t>(cand[c])] = static_cast<std::int32_t>(c);
  std::vector<std::uint32_t> start(cand.size() + 1, 0), adj;
  for (const auto& e : els)
    for (int k = 0, nc = corners_per_element(e.type); k < nc; ++k)
      if (const auto c = cand_of[static_cast<std::size_t>(e.n[k])]; c >= 0) ++start[static_cast<std::size_t>(c) + 1];
  for (std::size_t c = 0; c < cand.size(); ++c) start[c + 1] += start[c];
  adj.resize(start.back());
  {
    std::vector<std::uint32_t> fill(start.begin(), start.end() - 1);
    for (std::size_t i = 0; i < els.size(); ++i)
      for (int k = 0, nc = corners_per_element(els[i].type); k < nc; ++k)
        if (const auto c = cand_of[static_cast<std::size_t>(els[i].n[k])]; c >= 0)
          adj[fill[static_cast<std::size_t>(c)]++] = static_cast<std::uint32_t>(i);
  }
  auto incident = [&](std::size_t c) { return std::span<const std::uint32_t>(adj.data() + start[c], start[c + 1] - start[c]); };

  // Boundary nodes never move.
  std::vector<char> movable(cand.size(), 0);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, cand.size(), 256), [&](const auto& r) {
    std::vector<std::array<std::int32_t, 4>> faces;
    for (std::size_t c = r.begin(); c != r.end(); ++c) movable[c] = is_interior(cand[c], incident(c), els, faces);
  });

  // Greedy colouring in node order: no two nodes of a colour share an element.
  std::vector<int> colour(cand.size(), -1);
  std::vector<std::vector<std::uint32_t>> by_colour;
  std::vector<char> taken;
  for (std::size_t c = 0; c < cand.size(); ++c) {
    if (!movable[c]) continue;
    taken.assign(by_colour.size() + 1, 0);
    for (auto i : incident(c))
      for (int k = 0, nc = corners_per_element(els[i].type); k < nc; ++k)
        if (const auto o = cand_of[static_cast<std::size_t>(els[i].n[k])]; o >= 0 && colour[static_cast<std::size_t>(o)] >= 0)
          taken[static_cast<std::size_t>(colour[static_cast<std::size_t>(o)])] = 1;
    const auto col = static_cast<std::size_t>(std::find(taken.begin(), taken.end(), 0) - taken.begin());
    if (col == by_colour.size()) by_colour.emplace_back();
    colour[c] = static_cast<int>(col);
    by_colour[col].push_back(static_cast<std::uint32_t>(c));
    ++st.candidates;
  }

  // Step scale per node: half the largest distance to the nodes of its elements (about the longest
  // edge at the node), taken once: the moves are small against it.
  std::vector<double> reach(cand.size(), 0.0);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, cand.size(), 256), [&](const auto& r) {
    for (std::size_t c = r.begin(); c != r.end(); ++c) {
      const Vec3& p = m.nodes[static_cast<std::size_t>(cand[c])];
      double d = 0;
      for (auto i : incident(c))
        for (int k = 0, nc = corners_per_element(els[i].type); k < nc; ++k)
          d = std::max(d, norm(m.nodes[static_cast<std::size_t>(els[i].n[k])] - p));
      reach[c] = 0.5 * d;
    }
  });

  // One node's move; touches only the node and its elements' q.
  auto try_move = [&](std::size_t c, std::vector<double>& trial) {
    const auto inc = incident(c);
    const auto v = static_cast<std::size_t>(cand[c]);
    double q0 = 2;
    for (auto i : inc) q0 = std::min(q0, q[i]);
    if (q0 >= bar) return false;
    const Vec3 old = m.nodes[v];
    auto accept_at = [&](const Vec3& p) {
      m.nodes[v] = p;
      trial.clear();
      double q1 = 2;
      for (auto i : inc) {
        trial.push_back(sj(els[i]));
        q1 = std::min(q1, trial.back());
        if (q1 <= q0 + 1e-9) break;
      }
      if (q1 <= q0 + 1e-9) return false;
      // Better corners must not fold the element between them.
      for (auto i : inc)
        if (folds_inside(els[i].type, {els[i].n, static_cast<std::size_t>(corners_per_element(els[i].type))}, m.nodes)) return false;
      for (std::size_t k = 0; k < inc.size(); ++k) q[inc[k]] = trial[k];
      return true;
    };
    // Up the gradient of a soft minimum of the corners at v or around it that are near the
    // worst (weight exp(-40 (sj - min)); beyond 0.1 above it the weights are negligible).
    constexpr double kBand = 0.1;
    Vec3 grad{};
    double wsum = 0;
    for (auto i : inc) {
      const El& e = els[i];
      if (q[i] > q0 + kBand) continue;
      for (const auto& ct : element_table(e.type).corner_triples) {
        const CornerIds ids{e.n[ct.corner], e.n[ct.nbr[0]], e.n[ct.nbr[1]], e.n[ct.nbr[2]]};
        const auto at = std::find(ids.begin(), ids.end(), static_cast<std::int32_t>(v)) - ids.begin();
        if (at == 4) continue;
        Vec3 g[4];
        const double s = corner_sj_and_grad(ids, m.nodes, g);
        if (s > q0 + kBand) continue;
        const double w = std::exp(-40 * (s - q0));
        grad += g[at] * w;
        wsum += w;
      }
    }
    const double gn = norm(grad);
    if (!(gn > 0) || !(wsum > 0)) {
      m.nodes[v] = old;
      return false;
    }
    const Vec3 dir = grad / gn;
    double h = 0.1 * reach[c];  // then 0.05, 0.025, 0.0125 of it
    for (int k = 0; k < 4; ++k, h *= 0.5)
      if (accept_at(old + dir * h)) return true;
    m.nodes[v] = old;
    return false;
  };

  // A node is tried again only when it or a node sharing an element with it moved in the last
  // sweep (otherwise nothing it sees has changed).
  std::vector<char> active(cand.size(), 1), moved(cand.size(), 0);
  for (int s = 0; s < opt.sweeps; ++s) {
    for (const auto& nodes : by_colour)
      tbb::parallel_for(tbb::blocked_range<std::size_t>(0, nodes.size(), 64), [&](const auto& r) {
        std::vector<double> trial;
        for (std::size_t k = r.begin(); k != r.end(); ++k) {
          const std::uint32_t c = nodes[k];
          moved[c] = active[c] && try_move(c, trial);
        }
      });
    std::fill(active.begin(), active.end(), 0);
    std::size_t count = 0;
    for (std::size_t c = 0; c < cand.size(); ++c) {
      if (!moved[c]) continue;
      ++count;
      for (auto i : incident(c))
        for (int k = 0, nc = corners_per_element(els[i].type); k < nc; ++k)
          if (const auto o = cand_of[static_cast<std::size_t>(els[i].n[k])]; o >= 0) active[static_cast<std::size_t>(o)] = 1;
    }
    st.moves += count;
    if (count == 0) break;
  }
  st.min_sj_after = *std::min_element(q.begin(), q.end());
  return st;
}

}  // namespace hc::conv
