// Removes boundary slivers from a tet mesh. TetGen keeps the surface triangles (-Y), so it cannot
// remove a flat tet that lies on the surface with two of its faces (four nearly coplanar surface
// vertices); such a tet spoils every element the conversion makes from it. Removing it swaps the
// surface's two triangles for the tet's two inner faces: the volume changes by the sliver's
// (tiny) volume, and the fit of the boundary puts the nodes back onto the input surface.
#pragma once

#include <cstddef>

#include "mesh/mesh.h"

namespace hc {

struct PeelReport {
  std::size_t peeled = 0;
  double volume_removed = 0;
};

// A linear mesh; its tets with two boundary faces and a scaled Jacobian below max_scaled_jacobian are
// removed while the boundary stays manifold and every node stays in use, and only where the two
// faces that come onto the surface turn at most max_normal_turn_deg from each other and from
// the two that go (else the boundary would fold there). Repeats until none.
void peel_boundary_slivers(Mesh& m, double max_scaled_jacobian = 0.1, double max_normal_turn_deg = 60,
                           PeelReport* report = nullptr);

}  // namespace hc
