// Topological improvement of the tets of a conformal mesh: edge removal (the n tets around an
// interior edge replaced by the 2(n-2) tets of the best triangulation of their ring; n = 3 is the
// 3-2 flip) and 2-3 face flips, each taken only when it raises the worst scaled Jacobian of the
// tets it replaces (Klingner and Shewchuk's "aggressive tetrahedral mesh improvement", without
// its insertions).
//
// Why: node optimisation cannot mend a sliver whose four nodes are nearly coplanar and held
// (on the surface, or pinned by their other elements); replacing the tets can. Only faces and
// edges with tets on every side change, so every face a tet shares with a prism stays: the mesh
// stays conformal and no quad touches a triangle. The boundary stays too, but for the boundary
// edge removal (given the input surface): two boundary triangles nearly flat to each other have
// their quad's diagonal swapped, when the new one stays on the input; the boundary keeps its
// nodes, and the volume changes by the flat tet between the two diagonals.
#pragma once

#include <cstddef>
#include <functional>

#include <nlohmann/json_fwd.hpp>

#include "mesh/mesh.h"

namespace hc {

class TriangleSearch;

struct FlipOptions {
  // Tets below this scaled Jacobian are worked on (a regular tet has 0.707). 0.3 gains little
  // over 0.25 on the samples and takes three times as long.
  double target = 0.25;
  // Edges with more tets around them than this are not removed (6 and 7 gained nothing).
  int max_ring = 5;
  int passes = 4;
  // Boundary edges are removed too (the diagonal of the quad of their two boundary faces
  // swapped) where those faces turn less than this (degrees) and the new diagonal stays on the
  // input as closely as the old (needs input_search); 0: the boundary stays as it is.
  double boundary_max_turn_deg = 20;
  // A flip must raise the worst scaled Jacobian of the tets it replaces by at least this.
  double min_gain = 1e-3;
  // flip_and_smooth_tets: node optimisation sweeps between its two rounds of flips.
  int improve_sweeps = 4;
  // flip_and_smooth_tets: after them, the nodes off the boundary around each element of any
  // type below this are moved together (optimise_patches.h); 0 leaves it out. It aims above the
  // 0.2 the pipeline needs: against 0.2, 0.22 took the sample runs that reach 0.2 for every type
  // from 40 to 43 of 54 (18 runs at three hair-wide jitters of the size) and most of them from
  // .200-.21 to .21-.23 for about the same time; 0.25 tripled some runs' time (README, "mesh").
  double joint_target = 0.22;
  // flip_and_smooth_tets: after them, the boundary nodes where the boundary is smooth (no face
  // turned more than slide_max_turn_deg from the node's mean normal) are optimised on the input
  // surface (needs input_search).
  bool slide_boundary = true;
  // Below the smallest crease the surface preparation keeps sharp (60). 35 against 25 raised
  // elephant's worst prism at the default size .177 -> .207 and changed nothing else on the 18
  // sample runs but hip_bone's worst tet (.210 -> .209); on earlier code 20 gained less on
  // elephant and femur, 30 and 45 no more.
  double slide_max_turn_deg = 35;
  // flip_and_smooth_tets: edge contraction after the first flips (collapse_edges.h), with its
  // boundary allowance (0: interior nodes only), feature angle and input surface.
  bool collapse = true;
  double max_boundary_move = 0;
  double feature_angle_deg = 60;
  const Surface* input = nullptr;  // the surface the boundary stands for (CollapseOptions::input)
  const TriangleSearch* input_search = nullptr;  // over input (CollapseOptions::input_search)
  // flip_and_smooth_tets: after the contraction, the edges of the tets below joint_target
  // (target, if 0) are split where that raises the worst tet around them (split_edges.h).
  bool split = true;
  // flip_and_smooth_tets: at the end of each round, the tets below this with two faces on the
  // boundary are removed where the boundary stays smooth, turning at most peel_max_turn_deg
  // (peel_slivers.h): a sliver lying flat on the surface has its four nodes held there, and no
  // flip or move mends it. The boundary keeps its nodes. 0 leaves it out.
  double peel_below = 0.22;
  double peel_max_turn_deg = 60;
  // flip_and_smooth_tets: at most this many rounds; another is run while some element type's
  // worst is below joint_target (target, if 0) and the last round raised such a worst by
  // min_gain. 2 rounds raised the worst hexes of conrod_linkrod2 and coupling by 0.01-0.02;
  // the rounds after gain less.
  int rounds = 3;
  // Fraction done, from 0 to 1 (flip_and_smooth_tets' first round); may be empty.
  std::function<void(double)> progress;
};

struct FlipReport {
  std::size_t candidates = 0;  // tets below the target at the start
  std::size_t flips23 = 0, edge_removals = 0;
  std::size_t boundary_edge_removals = 0;  // swaps of a boundary quad's diagonal (boundary_max_turn_deg)
  std::size_t collapses = 0, boundary_collapses = 0, prisms_hexes_changed = 0;  // flip_and_smooth_tets
  std::size_t joint_patches = 0, joint_improved = 0;  // flip_and_smooth_tets: optimise_patches
  std::size_t boundary_slides = 0;  // flip_and_smooth_tets: moves of boundary nodes on the input
  std::size_t splits = 0, boundary_splits = 0;  // flip_and_smooth_tets: edges split
  std::size_t peeled = 0;  // flip_and_smooth_tets: boundary slivers removed (peel_below)
  std::size_t tets_before = 0, tets_after = 0;
  double min_before = 0, min_after = 0;  // worst tet scaled Jacobian (1 when there is no tet)
  int rounds = 0;  // flip_and_smooth_tets: rounds run
  nlohmann::json to_json() const;
};

// Flips in place. Tets of different blocks or regions are never merged; new tets take the
// region of the tets they replace and are appended to their block (the others keep their order).
// Throws hc::Error (Internal) if a face is used by more than two tets (a non-manifold input).
void flip_tets(Mesh& m, const FlipOptions& opt = {}, FlipReport* report = nullptr);

// flip_tets, then edge contraction (collapse_edges), then the nodes off the boundary optimised
// where an element is below the target (improve_nodes: no element around a moved node gets worse
// than the worst was), then moved together around the elements still below joint_target
// (optimise_patches), then the boundary nodes slid on the input (slide_boundary), then flip_tets
// again, which the moved nodes may have opened; all of it again, up to opt.rounds times, while
// that raises a type's worst that is still below joint_target, each round ending with the
// boundary slivers peeled (peel_below). The report counts the
// operations of every round; min_before is the first round's, min_after the last's.
FlipReport flip_and_smooth_tets(Mesh& m, const FlipOptions& opt = {});

}  // namespace hc
