// Adjacency of a tet mesh for recombination: face neighbours, the unique triangles with the tets on
// each side, and the tets around each node. Built once by sorting, no per-entry allocation.
#pragma once

#include <array>
#include <cstdint>
#include <span>
#include <vector>

#include "mesh/mesh.h"

namespace hc {

struct TetAdjacency {
  std::span<const Vec3> xyz;
  std::vector<std::array<std::int32_t, 4>> tets;
  // nbr[t][i]: the tet across the face opposite local vertex i, or -1 on the boundary.
  std::vector<std::array<std::int32_t, 4>> nbr;
  // Unique triangles: sorted nodes, and the tets on either side (side[1] = -1 on the boundary).
  std::vector<std::array<std::int32_t, 3>> tri_nodes;
  std::vector<std::array<std::int32_t, 2>> tri_tets;
  // Tets around node n: node_tets[node_begin[n] .. node_begin[n+1]).
  std::vector<std::int32_t> node_begin, node_tets;
  std::vector<double> volume;  // signed volume of every tet
  std::vector<std::int32_t> region;  // region id of every tet, empty when the mesh has none

  std::span<const std::int32_t> tets_of(std::int32_t node) const {
    return {node_tets.data() + node_begin[static_cast<std::size_t>(node)],
            static_cast<std::size_t>(node_begin[static_cast<std::size_t>(node) + 1] -
                                     node_begin[static_cast<std::size_t>(node)])};
  }
  // Local index (0..3) of node in tet t, or -1.
  int local_of(std::int32_t t, std::int32_t node) const {
    const auto& v = tets[static_cast<std::size_t>(t)];
    for (int i = 0; i < 4; ++i)
      if (v[static_cast<std::size_t>(i)] == node) return i;
    return -1;
  }
};

// Throws hc::Error(BadInput) when the mesh is not a single Tet4 block, a tet is not positively
// oriented, or a triangle is shared by more than two tets.
TetAdjacency build_tet_adjacency(const Mesh& tets);

}  // namespace hc
