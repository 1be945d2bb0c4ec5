// What convert_mesh() did, for users and tests: input and output statistics, the templates and
// prism-chain cases used, what was legalised, and per-stage timings. A plain-text table for stdout
// and JSON for --report.
#pragma once

#include <array>
#include <cstdint>
#include <ostream>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "mesh/mesh.h"

namespace hc {

// Per element kind (linear type): tet, pyramid, prism, hex. Volumes are of |element volume|.
struct MeshStats {
  std::size_t nodes = 0;
  std::array<std::size_t, 4> elements{};
  std::array<double, 4> volume{};
  std::array<double, 4> min_sj{1, 1, 1, 1};  // 1 when there is no element of that kind
  std::size_t quadratic_elements = 0;
  double total_volume() const { return volume[0] + volume[1] + volume[2] + volume[3]; }
  std::size_t total_elements() const { return elements[0] + elements[1] + elements[2] + elements[3]; }
};
MeshStats mesh_stats(const Mesh& m);
inline constexpr const char* kKindNames[4] = {"tet", "pyramid", "prism", "hex"};

struct LegalisedEntry {
  std::string rule;
  std::vector<std::int32_t> elements;  // input element ids (0-based, file order)
  std::string action;
};

struct ConvertReport {
  MeshStats input, output;
  int threads = 1;
  std::size_t pyramids_split = 0;
  std::vector<LegalisedEntry> legalised;
  std::array<std::size_t, 10> template_classes{};  // hexes converted with H0..H9
  std::size_t t_faces = 0;
  // Prism chains.
  std::size_t chains = 0, chain_cycles = 0, chains_exposed = 0, chains_tet = 0, chains_nonconf_one = 0,
              chains_nonconf_both = 0, conflicts_resolved = 0;
  double worst_conflict_sj = 1;
  std::size_t prisms_hex6 = 0, prisms_split4 = 0, prisms_fan = 0;
  // Tets.
  std::size_t tets_16 = 0, tets_8 = 0, centre_nodes_removed = 0;
  std::size_t centre_nodes_removed_constrained = 0;  // of those: tets with a fanned face (2-2 flips)
  std::size_t caps_suppressed = 0;
  // Smoothing.
  bool smoothed = false;
  std::size_t smooth_candidates = 0, smooth_moves = 0;
  double min_sj_before_smoothing = 1;
  // Volume: output = input + change from non-planar T faces and pyramid bases split along 1-3
  // (zero when all such faces are planar).
  double non_planar_volume_change = 0;
  double volume_error_relative = 0;  // |out - (in + change)| / in
  std::vector<std::pair<std::string, double>> seconds;  // stage timings
  double total_seconds = 0;

  nlohmann::json to_json() const;
  void print(std::ostream& os) const;
};

}  // namespace hc
