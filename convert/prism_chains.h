// Prism chains (sec. 3.1, design note 6.3): prisms glued through their triangles form paths or
// cycles, and every prism of one chain gets the same subdivision:
//   Hex6    both ends exposed, or a cycle: 6 hexes (Fig. 13a)
//   Split4  an end on a tet, the other on a tet or exposed: 8 prisms, symmetric 4-split (13b)
//   Fan     an end covers half of a non-conformal hex face: 8 prisms, fan about the edge on the
//           face's diagonal, carried along the chain (13c, Fig. 14)
// A chain whose two non-conformal ends demand different fan edges (Fig. 15) is resolved by
// splitting one of its prisms into 2 tets + 3 prisms with two added nodes; the prism chosen is the
// one whose pieces have the best minimum scaled Jacobian.
#pragma once

#include <cstdint>
#include <vector>

#include "convert/assign_face_patterns.h"
#include "convert/work_mesh.h"

namespace hc::conv {

enum class PrismPattern : std::uint8_t { Hex6, Split4, Fan };

struct PrismPlan {
  PrismPattern pattern = PrismPattern::Hex6;
  std::uint8_t fan_i = 0, fan_j = 0;  // Fan: bottom-triangle local corners (0..2) of the fan edge
};

struct ChainStats {
  std::size_t chains = 0, cycles = 0;
  std::size_t exposed_both = 0;     // Hex6 paths
  std::size_t tet_ends = 0;         // Split4 chains
  std::size_t nonconf_one = 0;      // Fan chains with one non-conformal end
  std::size_t nonconf_both = 0;     // Fan chains with two agreeing non-conformal ends
  std::size_t conflicts_resolved = 0;
  double worst_conflict_sj = 1.0;   // min scaled Jacobian of the pieces of the split prisms
};

// Resolves conflicts in w (re-analysing after each round) and returns the plan of every cell
// (meaningful for prisms only) and the final face analysis.
std::vector<PrismPlan> plan_prism_chains(WorkMesh& w, FaceAnalysis& fa, ChainStats& stats, int threads = 0);

}  // namespace hc::conv
