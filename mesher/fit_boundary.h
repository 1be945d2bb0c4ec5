// Puts the boundary of the converted mesh onto the input surface. The conversion halves edges
// with straight midpoints and face centres, so its boundary is only as faithful as the surface
// remeshed at twice the final size; here every boundary node goes to the input: nodes on sharp
// edges of the mesh boundary onto the input's sharp edges, the others to the closest point of the
// input surface, corners stay. The displacement is spread into the interior, then the nodes
// around poor elements are optimised (boundary nodes sliding on the input, see improve_nodes),
// and wherever an element is still below a floor the moves around it are partly taken back, so
// the result never has an element worse than that floor or than it was before the fit.
#pragma once

#include <cstddef>

#include <nlohmann/json_fwd.hpp>

#include "mesh/mesh.h"

namespace hc {

class TriangleSearch;

struct FitOptions {
  // Input edges whose triangles' normals differ by more than this (degrees) are feature edges;
  // mesh boundary edges as sharp carry feature nodes.
  double feature_angle_deg = 60;
  // No element ends below min(floor, its scaled Jacobian before the fit).
  double floor = 0.1;
  // Nodes around elements below this scaled Jacobian are optimised after the fit.
  double improve_target = 0.2;
  int improve_sweeps = 4;
  // After the take-backs, nodes around elements below polish_target are optimised again (on the
  // samples 8 sweeps at 0.25 raised pillow_block's worst hex/prism 0.151/0.160 -> 0.165/0.188 and
  // femur's 0.132/0.164 -> 0.201/0.194, for 0.7-0.8 s more on each; 0 sweeps: no polish).
  double polish_target = 0.25;
  int polish_sweeps = 8;
  // Rings of interior nodes the boundary displacement is spread over (0: none).
  int spread_rings = 6;
  // A search over the input surface built by the caller (and shared with other stages), with
  // pieces about 4 final edges long; else built here.
  const TriangleSearch* input_search = nullptr;
};

struct FitReport {
  std::size_t boundary_nodes = 0, feature_nodes = 0, corner_nodes = 0;
  std::size_t on_feature = 0;          // feature nodes put on an input feature edge
  std::size_t taken_back = 0;          // boundary nodes whose move was partly or wholly undone
  std::size_t readvanced = 0;          // moves of taken-back nodes towards the input made again alone
  int check_rounds = 0;                // rounds of taking back what the mesh check named
  std::size_t polish_moves = 0;        // moves of the polish (see FitOptions::polish_sweeps)
  bool polish_undone = false;          // the polish broke the check and was undone
  double max_move = 0;                 // largest distance a boundary node moved to reach the input
  double max_distance_after = 0;       // largest distance of a boundary node from the input after
  std::size_t improve_candidates = 0, improve_moves = 0;
  double min_sj_before = 0, min_sj_fitted = 0, min_sj_after = 0;  // before, after the raw fit, at the end
  nlohmann::json to_json() const;
};

// surface: the input surface the mesh stands for (closed, outward). Linear elements only.
void fit_boundary(Mesh& m, const Surface& surface, const FitOptions& opt = {}, FitReport* report = nullptr);

}  // namespace hc
