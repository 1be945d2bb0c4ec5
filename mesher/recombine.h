// Recombination of a tet mesh into a non-conformal hex-dominant mesh: tets into prisms (three
// tets forming a prism, best quality first), prism pairs into hexes, and tet groups (5, 6, 7
// tets) directly into hexes. The result meets the conversion's input requirements (paper
// section 4): no prism quad touching triangles, no two quads sharing three nodes without the
// diagonal, prism chains without conflicting ends where avoidable.
#pragma once

#include <cstddef>
#include <functional>
#include <string>

#include "mesh/mesh.h"

namespace hc {

struct RecombineOptions {
  double min_scaled_jacobian = 0.3;  // keep only hexes/prisms at least this good
  // Hexes with tets across three or more faces (which the conversion fills with caps and cores)
  // are kept only from this quality up; at most min_scaled_jacobian turns the rule off. On the
  // samples 0.45 took the runs whose every type reaches 0.2 from 8 to 12 of 18 (0.4: 10), for
  // 0.1-1.5 points of hex volume (hip_bone default 50.9% -> 49.5%; 0.4: 50.1%).
  double among_tets_min_scaled_jacobian = 0.45;
  // Largest dihedral angle between the two triangles of a hex or prism quad (either diagonal):
  // bounds the gap a non-conformal quad leaves against its triangles. The paper's inputs reached
  // 46 and 54 degrees; 25 loses a third of the hexes of a lattice jittered by 15% of a cell. The
  // hexes between the grid and the surface need it: 40 -> 50 raises the samples' hex volume at
  // the default size by 6-11 points (pillow_block_prt2 54 -> 63%), with no conversion retry.
  double max_face_warp_deg = 50.0;
  bool make_prisms = true;
  bool make_hexes = true;
  // Hexes straight from tet groups first (true), or only as prism pairs after the prisms, as the
  // paper's own inputs were made (false).
  bool direct_hexes = true;
  std::function<void(const std::string&, double)> progress;  // may be empty
};

struct RecombineReport {
  std::size_t input_tets = 0;
  std::size_t hexes = 0, prisms = 0, tets = 0;
  double hex_volume_ratio = 0, prism_volume_ratio = 0, tet_volume_ratio = 0;
  std::size_t hexes_from_prism_pairs = 0, hexes_from_tet_groups = 0;
  std::size_t rejected_for_requirements = 0;  // candidates dropped to keep section 4 satisfied
  std::size_t hex_candidates = 0, prism_candidates = 0;
  std::size_t hexes_among_tets_dropped = 0;  // hexes given back to tets (among_tets_min_scaled_jacobian)
  std::size_t flat_tets_taken_in = 0;  // flat tets on a hex quad moved into the hex (see recombine.cpp)
  std::size_t prisms_broken = 0;  // accepted prisms given back to tets (non-conformal quads, chain conflicts)
  double seconds = 0;
};

// tets: a mesh whose only block is Tet4 (positively oriented). Returns hex8/prism6/tet4 blocks on
// the same nodes (no node added or moved), with the tets' region ids when they have them (an
// element never spans two regions). Throws hc::Error(BadInput) for other input.
Mesh recombine(const Mesh& tets, const RecombineOptions& opt = {}, RecombineReport* report = nullptr);

}  // namespace hc
