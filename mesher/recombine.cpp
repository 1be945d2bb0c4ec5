#include "recombine.h"

#include <chrono>
#include <cmath>
#include <numbers>

#include <fmt/format.h>

#include "enforce_requirements.h"
#include "hexdom_requirements.h"
#include "mesh/geometry.h"
#include "recombine_hexes.h"
#include "recombine_prism_pairs.h"
#include "recombine_prisms.h"
#include "recombine_state.h"
#include "util/error.h"

namespace hc {

namespace {

// The mesh of the alive elements and the remaining tets; elem_of[global id] = state element or -1.
Mesh assemble(const Mesh& in, const RecombineState& st, std::vector<std::int32_t>& elem_of) {
  const TetAdjacency& adj = st.adj();
  Mesh m;
  m.nodes = in.nodes;
  elem_of.clear();
  const bool regions = !adj.region.empty();
  for (ElemType t : {ElemType::Hex8, ElemType::Prism6}) {
    for (std::size_t e = 0; e < st.elems().size(); ++e) {
      const Candidate& c = st.elems()[e];
      if (!st.alive(static_cast<std::int32_t>(e)) || c.type != t) continue;
      m.block(t).add(std::span<const std::int32_t>(c.v.data(), t == ElemType::Hex8 ? 8u : 6u),
                     regions ? adj.region[static_cast<std::size_t>(c.tets[0])] : -1);
      elem_of.push_back(static_cast<std::int32_t>(e));
    }
  }
  for (std::size_t t = 0; t < adj.tets.size(); ++t) {
    if (st.owner(static_cast<std::int32_t>(t)) != -1) continue;  // in an element, or absorbed
    m.block(ElemType::Tet4).add(adj.tets[t], regions ? adj.region[t] : -1);
    elem_of.push_back(-1);
  }
  for (auto& b : m.blocks)
    if (!regions) b.region.clear();
  m.remove_empty_blocks();
  return m;
}

// A hex with a flat tet left outside one of its quads (all four nodes on it) is refused by the
// conversion, which reads that tet's far triangles as a second diagonal, unless the tet is
// absorbed between two elements. Such hexes take the tet in when they still can; the checker
// gives back the rest. Returns the number of tets taken in.
std::size_t take_in_flat_tets(RecombineState& st, const ShapeLimits& lim) {
  std::size_t taken = 0;
  const auto n = static_cast<std::int32_t>(st.elems().size());
  for (std::int32_t e = 0; e < n; ++e) {
    if (!st.alive(e) || st.elems()[static_cast<std::size_t>(e)].type != ElemType::Hex8) continue;
    Candidate c = st.elems()[static_cast<std::size_t>(e)];
    bool grew = false;
    for (int f = 0; f < 6; ++f) {
      const auto fs = static_cast<std::size_t>(f);
      const std::int32_t s = st.outside(c.halves[2 * fs]);
      if (s < 0 || s != st.outside(c.halves[2 * fs + 1]) || st.owner(s) != -1 || c.ntets == c.tets.size()) continue;
      c.tets[c.ntets++] = s;
      grew = true;
    }
    if (!grew || !bind_candidate(c, st.adj(), lim)) continue;
    st.kill(e);
    if (st.tets_free(c) && st.compatible(c)) {
      st.accept(c);
      taken += c.ntets - st.elems()[static_cast<std::size_t>(e)].ntets;
    } else {
      st.revive(e);
    }
  }
  return taken;
}

// In the conversion a hex with tets across three or more of its faces takes a template of
// caps and cores (H4-H9 and their kin), whose worst elements fall far below the hex's own:
// hip_bone at half size, a hex of 0.30 with tets across five faces gave hexes of 0.044 that no
// later stage mended. Such hexes below min_sj go back to their tets. That can put tets across
// their neighbours' faces, so it repeats. Returns the number of hexes given back.
std::size_t drop_hexes_among_tets(RecombineState& st, double min_sj) {
  constexpr int kMinTetFaces = 3;
  std::size_t dropped = 0;
  for (bool changed = true; changed;) {
    changed = false;
    const auto n = static_cast<std::int32_t>(st.elems().size());
    for (std::int32_t e = 0; e < n; ++e) {
      const Candidate& c = st.elems()[static_cast<std::size_t>(e)];
      if (!st.alive(e) || c.type != ElemType::Hex8 || !(c.quality < min_sj)) continue;
      int tet_faces = 0;
      for (std::size_t f = 0; f < 6; ++f)
        for (std::size_t k = 0; k < 2; ++k)
          if (const std::int32_t o = st.outside(c.halves[2 * f + k]); o >= 0 && st.owner(o) == -1) {
            ++tet_faces;
            break;
          }
      if (tet_faces < kMinTetFaces) continue;
      st.kill(e);
      ++dropped;
      changed = true;
    }
  }
  return dropped;
}

}  // namespace

Mesh recombine(const Mesh& tets, const RecombineOptions& opt, RecombineReport* report) {
  const auto t0 = std::chrono::steady_clock::now();
  const auto progress = [&](const char* stage, double f) {
    if (opt.progress) opt.progress(stage, f);
  };
  if (!(opt.min_scaled_jacobian > 0 && opt.min_scaled_jacobian <= 1))
    throw Error(ErrorKind::BadInput, fmt::format("min scaled Jacobian {} is outside (0, 1]", opt.min_scaled_jacobian));
  if (!(opt.max_face_warp_deg >= 0 && opt.max_face_warp_deg < 90))
    throw Error(ErrorKind::BadInput, fmt::format("face warp limit {} is outside [0, 90) degrees", opt.max_face_warp_deg));
  progress("recombine: adjacency", 0);
  const TetAdjacency adj = build_tet_adjacency(tets);
  const ShapeLimits lim{opt.min_scaled_jacobian, std::cos(opt.max_face_warp_deg * std::numbers::pi / 180)};
  RecombineState st(adj);
  RecombineReport rep;
  rep.input_tets = adj.tets.size();

  if (opt.make_hexes && opt.direct_hexes) {
    progress("recombine: hexes from tets", 0.05);
    auto cands = find_hex_candidates(adj, lim);
    rep.hex_candidates = cands.size();
    rep.hexes_from_tet_groups = st.accept_greedy(std::move(cands), &rep.rejected_for_requirements);
  }
  if (opt.make_prisms || opt.make_hexes) {
    progress("recombine: prisms", 0.5);
    std::vector<char> usable(adj.tets.size());
    for (std::size_t t = 0; t < usable.size(); ++t) usable[t] = st.owner(static_cast<std::int32_t>(t)) == -1;
    auto cands = find_prism_candidates(adj, lim, usable);
    rep.prism_candidates = cands.size();
    st.accept_greedy(std::move(cands), &rep.rejected_for_requirements);
  }
  if (opt.make_hexes) {
    progress("recombine: prism pairs", 0.7);
    rep.hexes_from_prism_pairs = merge_prism_pairs(st, lim, &rep.rejected_for_requirements);
  }
  if (!opt.make_prisms)
    for (std::size_t e = 0; e < st.elems().size(); ++e)
      if (st.alive(static_cast<std::int32_t>(e)) && st.elems()[e].type == ElemType::Prism6) st.kill(static_cast<std::int32_t>(e));

  rep.flat_tets_taken_in = take_in_flat_tets(st, lim);
  if (opt.among_tets_min_scaled_jacobian > opt.min_scaled_jacobian)
    rep.hexes_among_tets_dropped = drop_hexes_among_tets(st, opt.among_tets_min_scaled_jacobian);
  progress("recombine: section-4 rules", 0.8);
  rep.prisms_broken = enforce_prism_requirements(st);
  // The mesh is checked by the same rules other code uses; whatever they still find (nothing,
  // unless the incremental checks missed a case) is given back to tets, prisms first.
  std::vector<std::int32_t> elem_of;
  Mesh out = assemble(tets, st, elem_of);
  for (;;) {
    const auto viol = find_requirement_violations(out);
    if (viol.empty()) break;
    std::size_t killed = 0;
    for (const auto& v : viol) {
      std::int32_t pick = -1;
      for (std::size_t g : v.elements) {
        const std::int32_t e = elem_of[g];
        if (e < 0 || !st.alive(e)) continue;
        if (pick < 0 || st.elems()[static_cast<std::size_t>(e)].type == ElemType::Prism6) pick = e;
      }
      if (pick >= 0) {
        st.kill(pick);
        ++killed;
        ++rep.rejected_for_requirements;
      }
    }
    if (killed == 0)
      throw Error(ErrorKind::Internal, "recombination left a section-4 violation among tets only: " + viol.front().message);
    rep.prisms_broken += enforce_prism_requirements(st);
    out = assemble(tets, st, elem_of);
  }

  double vol[3] = {0, 0, 0};
  for (const auto& b : out.blocks)
    for (std::size_t i = 0; i < b.size(); ++i) {
      const double v = element_volume(b.type, b.element(i), out.nodes);
      vol[b.type == ElemType::Hex8 ? 0 : (b.type == ElemType::Prism6 ? 1 : 2)] += v;
    }
  const double total = vol[0] + vol[1] + vol[2];
  rep.hexes = out.num_elements(ElemType::Hex8);
  rep.prisms = out.num_elements(ElemType::Prism6);
  rep.tets = out.num_elements(ElemType::Tet4);
  if (total > 0) {
    rep.hex_volume_ratio = vol[0] / total;
    rep.prism_volume_ratio = vol[1] / total;
    rep.tet_volume_ratio = vol[2] / total;
  }
  rep.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  progress("recombine: done", 1.0);
  if (report) *report = rep;
  return out;
}

}  // namespace hc
