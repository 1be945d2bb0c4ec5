// Topology derived on demand from a Mesh: faces keyed by their sorted corner set, boundary faces,
// unique edges and face adjacency. Nothing here is stored in the Mesh or kept in sync.
#pragma once

#include <algorithm>
#include <array>
#include <cstdint>
#include <vector>

#include "mesh/mesh.h"

namespace hc {

// A local face of one element, with its corner node ids in outward winding.
struct ElementFace {
  ElemRef elem;
  std::uint8_t local = 0;  // local face index (Abaqus S<local+1>)
  std::uint8_t size = 0;   // 3 or 4
  std::array<std::int32_t, 4> nodes{};  // corners, outward winding; nodes[3] = -1 for triangles
};

// The corner ids of a face sorted ascending, -1 padded: two element faces with the same key
// have the same node set.
using FaceKey = std::array<std::int32_t, 4>;
FaceKey face_key(const ElementFace& f);

// Local face `local` of element e.
ElementFace element_face(const Mesh& m, ElemRef e, std::uint8_t local);
// Every local face of every element.
std::vector<ElementFace> element_faces(const Mesh& m);

// Faces grouped by node set. Each group holds the element faces with that key (1 = boundary,
// 2 = interior, more = a non-manifold defect).
struct FaceGroups {
  std::vector<ElementFace> faces;         // sorted so that equal keys are adjacent
  std::vector<std::uint32_t> group_begin;  // group g is faces[group_begin[g] .. group_begin[g+1])
  std::size_t num_groups() const { return group_begin.empty() ? 0 : group_begin.size() - 1; }
};
FaceGroups group_faces(const Mesh& m);

// Faces used by exactly one element (outward winding of that element).
std::vector<ElementFace> boundary_faces(const Mesh& m);

// One key per undirected edge: the smaller node id in the high half.
inline std::uint64_t edge_key(std::int32_t a, std::int32_t b) {
  const auto lo = static_cast<std::uint32_t>(std::min(a, b)), hi = static_cast<std::uint32_t>(std::max(a, b));
  return (std::uint64_t{lo} << 32) | hi;
}

// Unique edges between corner nodes (a < b), sorted.
std::vector<std::array<std::int32_t, 2>> unique_edges(const Mesh& m);

// For each element (global id) and local face, the global id of the element across it, or -1.
// Only faces with exactly the same node set count as shared.
std::vector<std::vector<std::int64_t>> face_neighbours(const Mesh& m);

// For each node, the global ids of the elements that use it (corners only).
std::vector<std::vector<std::uint32_t>> node_to_elements(const Mesh& m);

}  // namespace hc
