// STL to conformal hex-dominant mesh, as named stages run one after the other:
//   read surface -> prepare surface -> place points -> tetrahedralize (boundary slivers peeled)
//   -> recombine -> convert -> fit boundary (onto the input surface) -> check -> write
// Each stage prints its name, a progress bar when it runs longer than a second, and its time;
// each records its statistics for the JSON report. The mesh is checked before it is written:
// an invalid mesh is never written.
#pragma once

#include <cstddef>
#include <filesystem>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "mesh/mesh.h"
#include "mesher/flip_tets.h"
#include "mesher/recombine.h"
#include "mesher/tetrahedralize.h"

namespace hc {

enum class StopAfter { Tets, HexDominant, Conformal };
// "tets", "hexdom", "conformal"; parse throws BadInput naming the choices.
const char* to_string(StopAfter s);
StopAfter parse_stop_after(const std::string& s);

struct PipelineOptions {
  // Edge length H of the final mesh (absolute units). The conversion halves every edge, so the
  // surface, the lattice and the tets are built at 2H. 0: chosen for about target_elements.
  double size = 0;
  std::size_t target_elements = 100000;
  StopAfter stop_after = StopAfter::Conformal;
  std::filesystem::path keep_dir;     // when set, every stage's mesh is written there
  std::filesystem::path report_path;  // when set, the JSON report is written there (also on failure)
  bool quiet = false;
  bool repair = false;
  double feature_angle_deg = 60;
  int threads = 0;  // 0 = all cores
  int boundary_layers = 0;  // offset layers under the surface (place_points.h: none by default)
  // Planar faces along the lattice's axes are triangulated through its points (grid_planar_faces.h):
  // more hexes reach those faces. Where that mesh's worst element is below layer_retry_below,
  // lattice_retry builds the mesh again on the plain lattice and keeps the better of the two
  // (the report's lattice_attempts): on the samples each of the two reached 0.2 on runs where
  // the other did not (README, "mesh").
  bool grid_planar_faces = true;
  bool lattice_retry = true;
  // Hexes and prisms worse than this are left as tets by the recombination.
  double hex_min_scaled_jacobian = 0.3;
  // Hexes with tets across three or more faces are kept only from this quality up
  // (RecombineOptions::among_tets_min_scaled_jacobian; at most hex_min_scaled_jacobian: off).
  double among_tets_min_scaled_jacobian = RecombineOptions{}.among_tets_min_scaled_jacobian;
  // A layer of hexes and prisms along the boundary of the converted mesh (pillow_boundary.h);
  // 0: none, else its thickness as a fraction of the local boundary edge length.
  double pillow_thickness = 0.3;
  // Flips among the tets, with node optimisation between, to mend the worst of them (flip_tets.h).
  bool flip_tets = true;
  // In that stage, edges are contracted too (collapse_edges.h); a boundary node is removed only
  // where the boundary without it is within this fraction of H of where the node was and of the
  // input surface.
  bool collapse_edges = true;
  double collapse_boundary_move = 0.1;
  // In that stage, the nodes around each element still below 0.22 are moved together
  // (optimise_patches.h; FlipOptions::joint_target, a margin over the 0.2 aimed at).
  bool joint_moves = true;
  // Then the boundary nodes where the boundary is smooth slide on the input surface
  // (FlipOptions::slide_boundary).
  bool slide_boundary = true;
  // After the contraction, edges of the tets below 0.22 are split (FlipOptions::split).
  bool split_edges = true;
  // Each round of that stage ends by removing the tets below 0.22 that lie flat on the boundary
  // with two faces (FlipOptions::peel_below).
  bool peel_slivers = true;
  // Its flips also swap the diagonals of flat boundary quads (FlipOptions::boundary_max_turn_deg).
  bool boundary_edge_removal = true;
  // The stage's sequence runs up to this many times while it raises a type's worst that is
  // still below 0.22 (FlipOptions::rounds).
  int flip_rounds = FlipOptions{}.rounds;
  // While the worst element is below layer_retry_below, the boundary layer and the flips are
  // done again from the fitted mesh at these thicknesses, in turn, and the best mesh is kept
  // (the report's layer_attempts); an attempt that moves the worst element by less than 0.001
  // ends them (the worst element is not the layer's). On the samples 0.2 and 0.45 did best
  // after 0.3 (the worst tets sit in wedges as thin as the layer, where it leaves elements out).
  std::vector<double> layer_thicknesses_to_retry = {0.2, 0.45};
  double layer_retry_below = 0.2;
  // The check measures how far the mesh's boundary lies from the input surface (two-sided,
  // sampled H apart; the report's boundary_distance) and refuses the mesh (Validation, nothing
  // written) when that is more than this many H; 0: reported only (a note when above H/2).
  double max_boundary_distance = 0;
  // The check refuses the mesh (Validation, nothing written) when an element's scaled Jacobian
  // is below this; 0: reported only (a note naming the worst element when one of the
  // conformal mesh is below 0.2, the level of the paper's Table 1).
  double min_scaled_jacobian = 0;
  TetgenOptions tetgen;
};

struct StageRecord {
  std::string name;
  double seconds = 0;
  double peak_memory_mb = 0;  // of the process, after the stage
  nlohmann::json stats;
};

struct PipelineResult {
  Mesh mesh;        // the last stage's mesh (the one written)
  Surface surface;  // the prepared surface
  double size = 0;  // H used
  std::vector<StageRecord> stages;
  nlohmann::json report;  // input, options, stages, output quality and check
};

// Runs the pipeline on an STL file and writes the result to every output (format by extension).
// Throws hc::Error: BadInput for a bad surface or option, Validation when the result fails the
// check (nothing is written then), Internal otherwise.
PipelineResult mesh_stl(const std::filesystem::path& input, const std::vector<std::filesystem::path>& outputs,
                        const PipelineOptions& opt = {});

// The same on a surface already in memory (no read stage; nothing written but keep_dir/report).
PipelineResult mesh_surface(const Surface& surface, const PipelineOptions& opt = {});

}  // namespace hc
