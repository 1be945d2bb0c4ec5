// Moves the boundary nodes of a volume mesh onto the input surface (closest point), each move
// kept only when no element around the node drops below a scaled-Jacobian floor. The conversion
// halves edges with straight midpoints, so without this its boundary is only as faithful as the
// surface remeshed at twice the final size.
#pragma once

#include <cstddef>

#include <nlohmann/json_fwd.hpp>

#include "mesh/mesh.h"

namespace hc {

struct FitReport {
  std::size_t boundary_nodes = 0, moved = 0, refused = 0;
  double max_move = 0;
  nlohmann::json to_json() const;
};

// surface: the input surface the mesh stands for. min_scaled_jacobian: the floor a move must
// keep for every element using the node (a move that would go below it is halved, then dropped).
void fit_boundary(Mesh& m, const Surface& surface, double min_scaled_jacobian = 0.05, FitReport* report = nullptr);

}  // namespace hc
