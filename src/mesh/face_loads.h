// Element faces with their mid-edge nodes, and the consistent nodal forces of a uniform traction
// on them (integral of each face shape function times the traction), for linear and quadratic
// faces alike: tri3, quad4, tri6, quad8 (serendipity).
#pragma once

#include <cstdint>
#include <map>
#include <vector>

#include "mesh/mesh.h"
#include "mesh/topology.h"

namespace hc {

// The face's nodes: its corners (outward winding) then, for quadratic elements, the mid-edge node
// of each face edge (corner i to corner i+1), i.e. Abaqus face node order.
std::vector<std::int32_t> face_all_nodes(const Mesh& m, const ElementFace& f);

// Integral of each face shape function over the (possibly curved) face: nodal weights whose sum
// is the face area. Same order as face_all_nodes.
std::vector<double> face_node_weights(const Mesh& m, const ElementFace& f);

// Nodal forces (node id -> force) of the traction total / (area of faces) over the faces, so that
// the forces sum to total exactly.
std::map<std::int32_t, Vec3> consistent_nodal_forces(const Mesh& m, const std::vector<ElementFace>& faces,
                                                      const Vec3& total);

}  // namespace hc
