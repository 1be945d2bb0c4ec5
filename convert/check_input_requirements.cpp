#include "convert/check_input_requirements.h"

#include <algorithm>
#include <set>

#include <fmt/format.h>

#include "mesh/element_tables.h"
#include "mesh/geometry.h"
#include "util/error.h"

namespace hc::conv {

namespace {

std::string id_list(const std::vector<std::int32_t>& ids, std::size_t max = 12) {
  std::string s;
  for (std::size_t i = 0; i < ids.size() && i < max; ++i) s += (i ? ", " : "") + std::to_string(ids[i]);
  if (ids.size() > max) s += fmt::format(", ... ({} in all)", ids.size());
  return s;
}

std::vector<std::int32_t> origins(const WorkMesh& w, const std::vector<std::int32_t>& cells) {
  std::vector<std::int32_t> o;
  for (auto c : cells) o.push_back(w.cells[static_cast<std::size_t>(c)].origin);
  std::sort(o.begin(), o.end());
  o.erase(std::unique(o.begin(), o.end()), o.end());
  return o;
}

[[noreturn]] void refuse(const WorkMesh& w, const std::vector<Violation>& vs, bool legalise) {
  std::string msg = "input violates the section-4 rules:";
  std::int64_t first = -1;
  std::size_t shown = 0;
  for (const auto& v : vs) {
    if (shown++ == 8) {
      msg += fmt::format(" ... ({} violations in all)", vs.size());
      break;
    }
    const auto ids = origins(w, v.cells);
    if (first < 0 && !ids.empty()) first = ids.front();
    msg += fmt::format(" [{}: {}; elements {}]", to_string(v.rule), rule_text(v.rule), id_list(ids));
  }
  Location where;
  where.element = first;
  throw Error(ErrorKind::BadInput, msg, where,
              legalise ? "element ids are 0-based in file order; fix the input mesh there"
                       : "element ids are 0-based in file order; legalisation is off (allow it to repair locally)");
}

void flip(Cell& c) {
  auto& n = c.n;
  switch (c.type) {
    case ElemType::Tet4: std::swap(n[1], n[2]); break;
    case ElemType::Pyramid5: std::swap(n[1], n[3]); break;
    case ElemType::Prism6: std::swap(n[1], n[2]); std::swap(n[4], n[5]); break;
    default: std::swap(n[1], n[3]); std::swap(n[5], n[7]); break;
  }
}

bool is_legalisable(Rule r) { return r == Rule::PrismQuadContact || r == Rule::Fig18Diagonal; }

}  // namespace

void check_orientation(WorkMesh& w, bool legalise, std::vector<LegalisedCase>& log) {
  std::vector<Violation> bad;
  std::vector<std::int32_t> flipped;
  for (std::size_t i = 0; i < w.cells.size(); ++i) {
    Cell& c = w.cells[i];
    const auto ids = c.nodes();
    bool repeated = false;
    for (std::size_t a = 0; a < ids.size(); ++a)
      for (std::size_t b = a + 1; b < ids.size(); ++b) repeated |= ids[a] == ids[b];
    bool out_of_range = std::any_of(ids.begin(), ids.end(), [&](std::int32_t v) {
      return v < 0 || static_cast<std::size_t>(v) >= w.nodes.size();
    });
    if (repeated || out_of_range) {
      bad.push_back({Rule::Degenerate, {static_cast<std::int32_t>(i)}});
      continue;
    }
    int pos = 0, neg = 0;
    const int nt = static_cast<int>(element_table(c.type).corner_triples.size());
    for (int k = 0; k < nt; ++k) {
      const double sj = corner_scaled_jacobian(c.type, ids, w.nodes, k);
      if (sj > 1e-12) ++pos;
      else if (sj < -1e-12) ++neg;
    }
    if (pos == nt) continue;
    if (neg == nt && legalise) {
      flip(c);
      flipped.push_back(c.origin);
      continue;
    }
    bad.push_back({pos + neg < nt ? Rule::Degenerate : Rule::Inverted, {static_cast<std::int32_t>(i)}});
  }
  if (!bad.empty()) refuse(w, bad, legalise);
  if (!flipped.empty()) log.push_back({Rule::Inverted, flipped, "re-oriented (all corner Jacobians were negative)"});
}

bool tetrahedralise_cell(WorkMesh& w, std::size_t ci, const FaceAnalysis& fa, std::array<Edge, 6>* used) {
  const Cell cell = w.cells[ci];
  Vec3 centre{};
  for (auto v : cell.nodes()) centre += w.nodes[static_cast<std::size_t>(v)];
  centre /= static_cast<double>(cell.corners());
  const auto centre_id = static_cast<std::int32_t>(w.nodes.size());
  std::vector<Cell> tets;
  const auto nfaces = static_cast<int>(element_table(cell.type).faces.size());
  for (int f = 0; f < nfaces; ++f) {
    std::array<std::int32_t, 4> q;
    const int s = cell_face(cell, f, q);
    auto add = [&](std::int32_t a, std::int32_t b, std::int32_t c) {
      tets.push_back(make_cell(ElemType::Tet4, {a, c, b, centre_id}, cell));  // outward (a,b,c)
    };
    if (s == 3) {
      add(q[0], q[1], q[2]);
      continue;
    }
    Edge d = fa.diag[FaceAnalysis::at(ci, f)];
    if (d == kNoEdge) {
      const int lo = static_cast<int>(std::min_element(q.begin(), q.end()) - q.begin());
      d = make_edge(q[lo], q[(lo + 2) % 4]);
    }
    if (used) (*used)[static_cast<std::size_t>(f)] = d;
    const int k = (q[0] == d[0] || q[0] == d[1]) ? 0 : 1;  // diagonal k-(k+2)
    add(q[k], q[k + 1], q[(k + 2) % 4]);
    add(q[k], q[(k + 2) % 4], q[(k + 3) % 4]);
  }
  w.nodes.push_back(centre);
  for (const Cell& t : tets)
    if (!(cell_min_sj(w, t) > 1e-6)) {
      w.nodes.pop_back();
      return false;
    }
  double v = -element_volume(cell.type, cell.nodes(), w.nodes);
  for (const Cell& t : tets) v += element_volume(ElemType::Tet4, t.nodes(), w.nodes);
  w.volume_change += v;
  w.cells[ci] = tets[0];
  w.cells.insert(w.cells.end(), tets.begin() + 1, tets.end());
  return true;
}

FaceAnalysis check_input_requirements(WorkMesh& w, bool legalise, std::vector<LegalisedCase>& log, int threads) {
  for (int round = 0;; ++round) {
    FaceAnalysis fa = assign_face_patterns(w, threads);
    if (fa.violations.empty()) return fa;
    std::vector<Violation> fatal;
    for (const auto& v : fa.violations)
      if (!is_legalisable(v.rule) || !legalise) fatal.push_back(v);
    if (!fatal.empty()) refuse(w, fatal, legalise);
    if (round > 64) refuse(w, fa.violations, legalise);  // legalisation keeps cascading: give up

    // Choose the cells to split: every offending prism; for a Fig. 18 pair, the hex whose tets are
    // better (the other keeps its T face).
    std::set<std::int32_t> split;
    std::vector<std::pair<Rule, std::int32_t>> why;
    for (const auto& v : fa.violations) {
      if (v.rule == Rule::PrismQuadContact) {
        for (auto c : v.cells)
          if (split.insert(c).second) why.emplace_back(v.rule, c);
      }
    }
    for (const auto& v : fa.violations) {
      if (v.rule != Rule::Fig18Diagonal) continue;
      if (std::any_of(v.cells.begin(), v.cells.end(), [&](auto c) { return split.count(c) > 0; })) continue;
      // Try each; keep the one whose worst tet is best.
      std::int32_t best = -1;
      double best_q = -1;
      for (auto c : v.cells) {
        WorkMesh trial;
        trial.nodes = w.nodes;
        trial.cells = {w.cells[static_cast<std::size_t>(c)]};
        FaceAnalysis one;
        one.diag.assign(6, kNoEdge);
        for (int f = 0; f < 6; ++f) one.diag[static_cast<std::size_t>(f)] = fa.diag[FaceAnalysis::at(static_cast<std::size_t>(c), f)];
        if (!tetrahedralise_cell(trial, 0, one)) continue;
        double q = 2;
        for (const auto& t : trial.cells) q = std::min(q, cell_min_sj(trial, t));
        if (q > best_q) {
          best_q = q;
          best = c;
        }
      }
      if (best < 0) refuse(w, {v}, legalise);
      split.insert(best);
      why.emplace_back(v.rule, best);
    }
    // Split in worklist order; a prism across a quad of a split cell follows along the same
    // diagonal. Appended tets never disturb the indices of cells still to split.
    std::vector<std::pair<Rule, std::int32_t>> work(why.begin(), why.end());
    for (std::size_t wi = 0; wi < work.size(); ++wi) {
      const auto [rule, c] = work[wi];
      const auto ci = static_cast<std::size_t>(c);
      const Cell before = w.cells[ci];
      std::array<Edge, 6> used;
      used.fill(kNoEdge);
      if (!tetrahedralise_cell(w, ci, fa, &used)) refuse(w, {{rule, {c}}}, legalise);
      const int ntets = before.type == ElemType::Prism6 ? 8 : 12;
      log.push_back({rule, {before.origin},
                     fmt::format("{} split into {} tets around its centroid{}", to_string(before.type), ntets,
                                 rule == Rule::PrismQuadContact && wi >= why.size()
                                     ? " (its quad neighbour was split)"
                                     : "")});
      const auto nf = static_cast<int>(element_table(before.type).faces.size());
      for (int f = 0; f < nf; ++f) {
        const std::int32_t nb = fa.across[FaceAnalysis::at(ci, f)];
        if (used[static_cast<std::size_t>(f)] == kNoEdge || nb < 0) continue;
        const auto nbi = static_cast<std::size_t>(nb);
        if (w.cells[nbi].type != ElemType::Prism6 || split.count(nb)) continue;
        // The neighbour's face with the same nodes takes the same diagonal.
        for (int g = 2; g < 5; ++g)
          if (fa.across[FaceAnalysis::at(nbi, g)] == c) fa.diag[FaceAnalysis::at(nbi, g)] = used[static_cast<std::size_t>(f)];
        split.insert(nb);
        work.emplace_back(Rule::PrismQuadContact, nb);
      }
    }
  }
}

}  // namespace hc::conv
