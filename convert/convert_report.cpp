#include "convert/convert_report.h"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>
#include <fmt/ostream.h>
#include <tbb/parallel_for.h>

#include "convert/element_measures.h"

namespace hc {

static int kind_index(ElemType t) {
  switch (linear_type(t)) {
    case ElemType::Tet4: return 0;
    case ElemType::Pyramid5: return 1;
    case ElemType::Prism6: return 2;
    default: return 3;
  }
}

MeshStats mesh_stats(const Mesh& m) {
  MeshStats s;
  s.nodes = m.nodes.size();
  for (const auto& b : m.blocks) {
    const int k = kind_index(b.type);
    const ElemType lt = linear_type(b.type);
    const auto npe = static_cast<std::size_t>(nodes_per_element(b.type));
    if (is_quadratic(b.type)) s.quadratic_elements += b.size();
    s.elements[k] += b.size();
    // Fixed chunks summed in chunk order: the same figures for any thread count.
    constexpr std::size_t kChunk = 8192;
    const std::size_t nch = (b.size() + kChunk - 1) / kChunk;
    std::vector<double> vol(nch, 0.0), sj(nch, 1.0);
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, nch, 1), [&](const auto& r) {
      for (std::size_t ch = r.begin(); ch != r.end(); ++ch) {
        double v = 0, q = 1;
        for (std::size_t i = ch * kChunk, e = std::min(b.size(), i + kChunk); i < e; ++i) {
          const std::int32_t* n = b.conn.data() + i * npe;
          v += std::abs(conv::fast_volume(lt, n, m.nodes.data()));  // inside-out input elements count too
          q = conv::min_with_fast_sj(lt, n, m.nodes.data(), q);
        }
        vol[ch] = v;
        sj[ch] = q;
      }
    });
    for (std::size_t ch = 0; ch < nch; ++ch) {
      s.volume[k] += vol[ch];
      s.min_sj[k] = std::min(s.min_sj[k], sj[ch]);
    }
  }
  return s;
}

static nlohmann::json stats_json(const MeshStats& s) {
  nlohmann::json j;
  j["nodes"] = s.nodes;
  const double tv = s.total_volume();
  for (int k = 0; k < 4; ++k) {
    nlohmann::json e;
    e["elements"] = s.elements[k];
    e["volume"] = s.volume[k];
    e["volume_ratio"] = tv > 0 ? s.volume[k] / tv : 0.0;
    if (s.elements[k]) e["min_scaled_jacobian"] = s.min_sj[k];
    j["by_type"][kKindNames[k]] = e;
  }
  j["elements"] = s.total_elements();
  j["volume"] = tv;
  if (s.quadratic_elements) j["quadratic_elements_linearised"] = s.quadratic_elements;
  return j;
}

nlohmann::json ConvertReport::to_json() const {
  nlohmann::json j;
  j["input"] = stats_json(input);
  j["output"] = stats_json(output);
  j["threads"] = threads;
  j["pyramids_split"] = pyramids_split;
  j["legalised"] = nlohmann::json::array();
  for (const auto& l : legalised) j["legalised"].push_back({{"rule", l.rule}, {"elements", l.elements}, {"action", l.action}});
  for (int c = 0; c < 10; ++c) j["templates"][fmt::format("H{}", c)] = template_classes[c];
  j["templates"]["t_faces"] = t_faces;
  j["prism_chains"] = {{"chains", chains},
                       {"cycles", chain_cycles},
                       {"both_ends_exposed", chains_exposed},
                       {"tet_end", chains_tet},
                       {"one_nonconformal_end", chains_nonconf_one},
                       {"two_nonconformal_ends", chains_nonconf_both},
                       {"conflicts_resolved", conflicts_resolved},
                       {"prisms_to_6_hexes", prisms_hex6},
                       {"prisms_to_8_prisms_4split", prisms_split4},
                       {"prisms_to_8_prisms_fan", prisms_fan}};
  if (conflicts_resolved) j["prism_chains"]["worst_conflict_piece_sj"] = worst_conflict_sj;
  j["tets"] = {{"to_16_with_centre", tets_16}, {"to_8_without_centre", tets_8}, {"centre_nodes_removed", centre_nodes_removed},
               {"centre_nodes_removed_with_fanned_faces", centre_nodes_removed_constrained}};
  j["caps_suppressed"] = caps_suppressed;
  j["smoothing"] = {{"enabled", smoothed}, {"candidate_nodes", smooth_candidates}, {"moves", smooth_moves},
                    {"min_scaled_jacobian_before", min_sj_before_smoothing}};
  j["volume"] = {{"input", input.total_volume()}, {"output", output.total_volume()},
                 {"non_planar_face_change", non_planar_volume_change}, {"relative_error", volume_error_relative}};
  for (const auto& [k, v] : seconds) j["seconds"][k] = v;
  j["seconds"]["total"] = total_seconds;
  return j;
}

void ConvertReport::print(std::ostream& os) const {
  fmt::print(os, "{:<10} {:>12} {:>12} {:>9} {:>9} {:>9} {:>9}\n", "type", "in elems", "out elems", "in vol%",
             "out vol%", "in minSJ", "out minSJ");
  const double ti = std::max(input.total_volume(), 1e-300), to = std::max(output.total_volume(), 1e-300);
  for (int k = 0; k < 4; ++k) {
    auto sj = [](const MeshStats& s, int k2) { return s.elements[k2] ? fmt::format("{:.3f}", s.min_sj[k2]) : std::string("-"); };
    fmt::print(os, "{:<10} {:>12} {:>12} {:>9.2f} {:>9.2f} {:>9} {:>9}\n", kKindNames[k], input.elements[k],
               output.elements[k], 100 * input.volume[k] / ti, 100 * output.volume[k] / to, sj(input, k), sj(output, k));
  }
  fmt::print(os, "{:<10} {:>12} {:>12}\n", "nodes", input.nodes, output.nodes);
  std::string t;
  for (int c = 0; c < 10; ++c)
    if (template_classes[c]) t += fmt::format(" H{}:{}", c, template_classes[c]);
  fmt::print(os, "templates:{} (T faces {})\n", t.empty() ? " none" : t, t_faces);
  fmt::print(os,
             "prism chains: {} ({} cycles; ends exposed {}, tet {}, one non-conformal {}, two {}; conflicts resolved {})\n",
             chains, chain_cycles, chains_exposed, chains_tet, chains_nonconf_one, chains_nonconf_both, conflicts_resolved);
  fmt::print(os, "prisms: {} to 6 hexes, {} to 8 prisms (4-split), {} to 8 prisms (fan)\n", prisms_hex6, prisms_split4,
             prisms_fan);
  fmt::print(os, "tets: {} to 16 (centre node), {} to 8 (centre node removed; {} of them with fanned faces)\n", tets_16,
             tets_8, centre_nodes_removed_constrained);
  fmt::print(os, "pyramids split: {}; caps suppressed: {}; legalised: {}\n", pyramids_split, caps_suppressed, legalised.size());
  for (const auto& l : legalised) {
    std::string ids;
    for (std::size_t i = 0; i < l.elements.size() && i < 10; ++i) ids += (i ? "," : "") + std::to_string(l.elements[i]);
    if (l.elements.size() > 10) ids += ",...";
    fmt::print(os, "  legalised [{}] elements {}: {}\n", l.rule, ids, l.action);
  }
  if (smoothed)
    fmt::print(os, "smoothing: {} candidate nodes, {} moves, min SJ {:.3f} -> {:.3f}\n", smooth_candidates, smooth_moves,
               min_sj_before_smoothing,
               std::min({output.elements[0] ? output.min_sj[0] : 1.0, output.elements[2] ? output.min_sj[2] : 1.0,
                         output.elements[3] ? output.min_sj[3] : 1.0}));
  fmt::print(os, "volume: in {:.9g} out {:.9g} (non-planar T faces / pyramid bases {:+.3g}, relative error {:.2g})\n",
             input.total_volume(), output.total_volume(), non_planar_volume_change, volume_error_relative);
  std::string s;
  for (const auto& [k, v] : seconds) s += fmt::format(" {} {:.3f}", k, v);
  fmt::print(os, "time: {:.3f} s ({} threads):{}\n", total_seconds, threads, s);
}

}  // namespace hc
