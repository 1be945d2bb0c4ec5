#include "convert/prism_chains.h"

#include <algorithm>

#include "util/error.h"

namespace hc::conv {

namespace {

enum class EndKind { Exposed, Tet, NonConf };

struct Chain {
  std::vector<std::size_t> prisms;   // in order along the chain
  std::vector<std::uint8_t> entry;   // local triangle face (0 bottom, 1 top) through which each is entered
  bool cycle = false;
};

bool is_prism(const WorkMesh& w, std::int32_t c) {
  return c >= 0 && w.cells[static_cast<std::size_t>(c)].type == ElemType::Prism6;
}

std::vector<Chain> find_chains(const WorkMesh& w, const FaceAnalysis& fa) {
  std::vector<Chain> chains;
  std::vector<char> seen(w.cells.size(), 0);
  auto walk = [&](std::size_t start, std::uint8_t entry, bool cycle) {
    Chain ch;
    ch.cycle = cycle;
    std::size_t p = start;
    std::uint8_t in = entry;
    while (!seen[p]) {
      seen[p] = 1;
      ch.prisms.push_back(p);
      ch.entry.push_back(in);
      const std::uint8_t out = in ^ 1;
      const std::int32_t nb = fa.across[FaceAnalysis::at(p, out)];
      if (!is_prism(w, nb)) break;
      // Through which of its triangles does the next prism touch p?
      const auto q = static_cast<std::size_t>(nb);
      in = fa.across[FaceAnalysis::at(q, 0)] == static_cast<std::int32_t>(p) &&
                   (fa.across[FaceAnalysis::at(q, 1)] != static_cast<std::int32_t>(p) || out == 1)
               ? 0
               : 1;
      p = q;
    }
    chains.push_back(std::move(ch));
  };
  for (std::size_t c = 0; c < w.cells.size(); ++c) {
    if (w.cells[c].type != ElemType::Prism6 || seen[c]) continue;
    for (std::uint8_t f = 0; f < 2; ++f)
      if (!is_prism(w, fa.across[FaceAnalysis::at(c, f)])) {
        walk(c, f, false);
        break;
      }
  }
  for (std::size_t c = 0; c < w.cells.size(); ++c)
    if (w.cells[c].type == ElemType::Prism6 && !seen[c]) walk(c, 0, true);
  return chains;
}

EndKind end_kind(const WorkMesh& w, const FaceAnalysis& fa, std::size_t p, int face) {
  const auto i = FaceAnalysis::at(p, face);
  if (fa.diag[i] != kNoEdge) return EndKind::NonConf;
  const std::int32_t nb = fa.across[i];
  if (nb >= 0 && w.cells[static_cast<std::size_t>(nb)].type == ElemType::Tet4) return EndKind::Tet;
  return EndKind::Exposed;
}

// The edge e (global ids) on triangle face `from` of prism p, seen on its other triangle.
Edge carry(const Cell& p, Edge e) {
  auto other = [&](std::int32_t v) {
    for (int k = 0; k < 6; ++k)
      if (p.n[k] == v) return p.n[(k + 3) % 6];
    throw Error(ErrorKind::Internal, "prism chain: carried edge not on the prism");
  };
  return make_edge(other(e[0]), other(e[1]));
}

// Local bottom corners (0..2) of an edge given on either triangle.
std::pair<std::uint8_t, std::uint8_t> local_edge(const Cell& p, Edge e) {
  std::uint8_t a = 0, b = 0;
  for (std::uint8_t k = 0; k < 6; ++k) {
    if (p.n[k] == e[0]) a = k % 3;
    if (p.n[k] == e[1]) b = k % 3;
  }
  return {a, b};
}

// The five pieces of the conflict fix; P and Q are appended to w.nodes by the caller.
std::array<Cell, 5> conflict_pieces(const Cell& c, std::int32_t P, std::int32_t Q) {
  const auto& n = c.n;
  return {make_cell(ElemType::Tet4, {n[0], n[1], n[2], P}, c), make_cell(ElemType::Tet4, {n[3], n[5], n[4], Q}, c),
          make_cell(ElemType::Prism6, {n[0], n[1], P, n[3], n[4], Q}, c),
          make_cell(ElemType::Prism6, {n[1], n[2], P, n[4], n[5], Q}, c),
          make_cell(ElemType::Prism6, {n[2], n[0], P, n[5], n[3], Q}, c)};
}

}  // namespace

std::vector<PrismPlan> plan_prism_chains(WorkMesh& w, FaceAnalysis& fa, ChainStats& stats, int threads) {
  for (int round = 0;; ++round) {
    const auto chains = find_chains(w, fa);
    std::vector<PrismPlan> plan(w.cells.size());
    ChainStats st;
    st.conflicts_resolved = stats.conflicts_resolved;
    st.worst_conflict_sj = stats.worst_conflict_sj;
    std::vector<std::size_t> to_split;
    for (const Chain& ch : chains) {
      ++st.chains;
      if (ch.cycle) {
        ++st.cycles;
        for (auto p : ch.prisms) plan[p].pattern = PrismPattern::Hex6;
        continue;
      }
      const std::size_t first = ch.prisms.front(), last = ch.prisms.back();
      const int first_face = ch.entry.front(), last_face = ch.entry.back() ^ 1;
      const EndKind ka = end_kind(w, fa, first, first_face), kb = end_kind(w, fa, last, last_face);
      if (ka != EndKind::NonConf && kb != EndKind::NonConf) {
        const bool tet = ka == EndKind::Tet || kb == EndKind::Tet;
        (tet ? st.tet_ends : st.exposed_both)++;
        for (auto p : ch.prisms) plan[p].pattern = tet ? PrismPattern::Split4 : PrismPattern::Hex6;
        continue;
      }
      // Carry the fan edge from a non-conformal end through the chain.
      const bool from_front = ka == EndKind::NonConf;
      Edge e = from_front ? fa.diag[FaceAnalysis::at(first, first_face)] : fa.diag[FaceAnalysis::at(last, last_face)];
      std::vector<Edge> edges(ch.prisms.size());
      for (std::size_t s = 0; s < ch.prisms.size(); ++s) {
        const std::size_t k = from_front ? s : ch.prisms.size() - 1 - s;
        const Cell& p = w.cells[ch.prisms[k]];
        edges[k] = e;
        e = carry(p, e);
      }
      if (ka == EndKind::NonConf && kb == EndKind::NonConf) {
        const Edge want = fa.diag[FaceAnalysis::at(last, last_face)];
        if (e != want) {
          // Conflict: split the prism whose pieces are best.
          std::size_t best = ch.prisms.front();
          double best_q = -2;
          for (auto pi : ch.prisms) {
            const Cell& c = w.cells[pi];
            WorkMesh trial;
            const Vec3 cb = (w.nodes[c.n[0]] + w.nodes[c.n[1]] + w.nodes[c.n[2]]) / 3.0;
            const Vec3 ct = (w.nodes[c.n[3]] + w.nodes[c.n[4]] + w.nodes[c.n[5]]) / 3.0;
            trial.nodes = {cb + (ct - cb) / 3.0, cb + (ct - cb) * (2.0 / 3.0)};
            Cell local = c;
            for (int k = 0; k < 6; ++k) {
              trial.nodes.push_back(w.nodes[c.n[k]]);
              local.n[k] = k + 2;
            }
            double q = 2;
            for (const Cell& piece : conflict_pieces(local, 0, 1)) q = std::min(q, cell_min_sj(trial, piece));
            if (q > best_q) {
              best_q = q;
              best = pi;
            }
          }
          if (!(best_q > 0))
            throw Error(ErrorKind::BadInput,
                        "prism chain with conflicting non-conformal ends (Fig. 15) cannot be resolved: every "
                        "prism of the chain would give inverted pieces",
                        Location{{}, -1, w.cells[ch.prisms.front()].origin});
          to_split.push_back(best);
          st.worst_conflict_sj = std::min(st.worst_conflict_sj, best_q);
          continue;
        }
        ++st.nonconf_both;
      } else {
        ++st.nonconf_one;
      }
      for (std::size_t k = 0; k < ch.prisms.size(); ++k) {
        const auto [a, b] = local_edge(w.cells[ch.prisms[k]], edges[k]);
        plan[ch.prisms[k]] = {PrismPattern::Fan, a, b};
      }
    }
    if (to_split.empty()) {
      stats = st;
      return plan;
    }
    if (round > 8) throw Error(ErrorKind::Internal, "prism chain conflicts do not resolve");
    std::sort(to_split.begin(), to_split.end(), std::greater<>());
    for (auto pi : to_split) {
      const Cell c = w.cells[pi];
      const Vec3 cb = (w.nodes[c.n[0]] + w.nodes[c.n[1]] + w.nodes[c.n[2]]) / 3.0;
      const Vec3 ct = (w.nodes[c.n[3]] + w.nodes[c.n[4]] + w.nodes[c.n[5]]) / 3.0;
      const auto P = static_cast<std::int32_t>(w.nodes.size());
      w.nodes.push_back(cb + (ct - cb) / 3.0);
      w.nodes.push_back(cb + (ct - cb) * (2.0 / 3.0));
      const auto pieces = conflict_pieces(c, P, P + 1);
      w.cells[pi] = pieces[0];
      w.cells.insert(w.cells.end(), pieces.begin() + 1, pieces.end());
      ++stats.conflicts_resolved;
    }
    st.conflicts_resolved = stats.conflicts_resolved;
    stats.worst_conflict_sj = st.worst_conflict_sj;
    fa = assign_face_patterns(w, threads);
    if (!fa.violations.empty()) throw Error(ErrorKind::Internal, "conflict fix created a section-4 violation");
  }
}

}  // namespace hc::conv
