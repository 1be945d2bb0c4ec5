#include "convert/convert_mesh.h"

#include <algorithm>
#include <chrono>

#include <fmt/format.h>
#include <tbb/global_control.h>
#include <tbb/info.h>

#include "check/check_mesh.h"
#include "convert/assign_face_patterns.h"
#include "convert/check_input_requirements.h"
#include "convert/convert_report.h"
#include "convert/prism_chains.h"
#include "convert/smooth_interior.h"
#include "convert/split_pyramids.h"
#include "convert/subdivide_cells.h"
#include "convert/suppress_caps.h"
#include "convert/work_mesh.h"
#include "util/error.h"

namespace hc {

namespace {

// Drops nodes no element uses, keeping the order of the others. Without cap suppression every
// node the subdivision made is used, so only the working mesh's nodes (the first `base`) can be
// unused: when all of those are, nothing needs to move.
void compact_nodes(Mesh& m, const conv::WorkMesh& w, bool caps_removed) {
  if (!caps_removed) {
    std::vector<char> used(w.nodes.size(), 0);
    for (const auto& c : w.cells)
      for (auto v : c.nodes()) used[static_cast<std::size_t>(v)] = 1;
    if (std::all_of(used.begin(), used.end(), [](char u) { return u != 0; })) return;
  }
  std::vector<std::int32_t> map(m.nodes.size(), -1);
  for (const auto& b : m.blocks)
    for (auto v : b.conn) map[static_cast<std::size_t>(v)] = 0;
  std::int32_t next = 0;
  for (std::size_t i = 0; i < map.size(); ++i)
    if (map[i] == 0) {
      map[i] = next;
      m.nodes[static_cast<std::size_t>(next)] = m.nodes[i];
      ++next;
    }
  m.nodes.resize(static_cast<std::size_t>(next));
  for (auto& b : m.blocks)
    for (auto& v : b.conn) v = map[static_cast<std::size_t>(v)];
}

}  // namespace

// The output must be what check_mesh accepts; anything else is refused, never returned.
void verify_conversion(const Mesh& m) {
  const CheckReport chk = check_mesh(m);
  if (chk.passed()) return;
  std::string what;
  std::int64_t where = -1;
  for (const auto& i : chk.issues) {
    if (where < 0) where = i.element;
    if (what.size() < 400) what += " [" + std::string(to_string(i.rule)) + "] " + i.detail + ";";
  }
  throw Error(ErrorKind::Validation, "the conversion result fails check:" + what, Location{{}, -1, where},
              "overlapping input elements can cause this; otherwise it is a bug in convert: please report it");
}

Mesh convert_mesh(const Mesh& input, const ConvertOptions& opt, ConvertReport* report) {
  using clock = std::chrono::steady_clock;
  const auto t_start = clock::now();
  auto t_prev = t_start;
  ConvertReport local;
  ConvertReport& rep = report ? *report : local;
  rep = ConvertReport{};
  const int threads = opt.threads > 0 ? opt.threads : tbb::info::default_concurrency();
  tbb::global_control limit(tbb::global_control::max_allowed_parallelism, static_cast<std::size_t>(threads));
  rep.threads = threads;
  auto stage = [&](const char* name, double frac) {
    const auto now = clock::now();
    rep.seconds.emplace_back(name, std::chrono::duration<double>(now - t_prev).count());
    t_prev = now;
    if (opt.progress) opt.progress(name, frac);
  };

  rep.input = mesh_stats(input);
  conv::WorkMesh w = conv::to_work_mesh(input);
  std::vector<conv::LegalisedCase> log;
  conv::check_orientation(w, opt.legalise, log);
  rep.pyramids_split = conv::split_pyramids(w);
  conv::FaceAnalysis fa = conv::check_input_requirements(w, opt.legalise, log, threads);
  for (const auto& l : log) rep.legalised.push_back({conv::to_string(l.rule), l.elements, l.action});
  stage("analyse", 0.2);

  conv::ChainStats cs;
  const auto plan = conv::plan_prism_chains(w, fa, cs, threads);
  rep.chains = cs.chains;
  rep.chain_cycles = cs.cycles;
  rep.chains_exposed = cs.exposed_both;
  rep.chains_tet = cs.tet_ends;
  rep.chains_nonconf_one = cs.nonconf_one;
  rep.chains_nonconf_both = cs.nonconf_both;
  rep.conflicts_resolved = cs.conflicts_resolved;
  rep.worst_conflict_sj = cs.worst_conflict_sj;
  stage("prism_chains", 0.3);

  conv::SubdivideOptions so;
  so.remove_centre_nodes = opt.remove_centre_nodes;
  so.optimise_templates = opt.optimise_templates;
  so.threads = threads;
  conv::SubdivideStats ss;
  conv::Subdivision sub = conv::subdivide_cells(w, fa, plan, so, ss);
  rep.template_classes = ss.hex_classes;
  rep.t_faces = ss.t_faces;
  rep.prisms_hex6 = ss.prisms_hex6;
  rep.prisms_split4 = ss.prisms_split4;
  rep.prisms_fan = ss.prisms_fan;
  rep.tets_16 = ss.tets_16;
  rep.tets_8 = ss.tets_8;
  rep.centre_nodes_removed = ss.tets_8;
  rep.centre_nodes_removed_constrained = ss.tets_8_constrained;
  rep.non_planar_volume_change = ss.non_planar_volume_change + w.volume_change;
  stage("subdivide", 0.7);

  if (opt.suppress_caps) {
    rep.caps_suppressed = conv::suppress_caps(sub.mesh, sub.parent, w, fa);
    stage("suppress_caps", 0.75);
  }
  Mesh out = std::move(sub.mesh);
  if (opt.smooth) {
    const auto st = conv::smooth_interior(out);
    rep.smoothed = true;
    rep.smooth_candidates = st.candidates;
    rep.smooth_moves = st.moves;
    rep.min_sj_before_smoothing = st.min_sj_before;
    stage("smooth", 0.9);
  }
  compact_nodes(out, w, rep.caps_suppressed > 0);
  out.remove_empty_blocks();
  if (opt.verify) {
    verify_conversion(out);
    stage("verify", 1.0);
  }
  rep.output = mesh_stats(out);
  const double vin = rep.input.total_volume();
  rep.volume_error_relative =
      vin != 0 ? std::abs(rep.output.total_volume() - (vin + rep.non_planar_volume_change)) / std::abs(vin) : 0.0;
  rep.total_seconds = std::chrono::duration<double>(clock::now() - t_start).count();
  return out;
}

}  // namespace hc
