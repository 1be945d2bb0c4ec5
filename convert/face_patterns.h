// The face subdivision patterns of the conversion (design note templates.md section 1), as data.
//
// Quad face, 9 local nodes: 0..3 the corners in the face's winding, 4..7 the midpoints of the
// edges (0,1) (1,2) (2,3) (3,0), 8 the face centre. Every sub-face below keeps the face's winding.
//   R: 2x2 quads.   T: the "union jack", 8 triangles fanned around the centre (both diagonals
//   and both mid-lines), so it meets two triangles whichever diagonal they share.
// Triangle, 6 local nodes: 0..2 the corners, 3..5 the midpoints of the edges (0,1) (1,2) (2,0).
//   Fan about edge e: the 4 triangles fanned around the midpoint of e (the half of a T face on
//   the side of a diagonal e; asymmetric). Symmetric 4-split: the ordinary midpoint split.
#pragma once

#include <array>
#include <cstdint>

#include "mesh/element_tables.h"

namespace hc::face_patterns {

using Quad = std::array<std::uint8_t, 4>;
using Tri = std::array<std::uint8_t, 3>;

inline constexpr std::array<Quad, 4> kRectQuads = {{{0, 4, 8, 7}, {4, 1, 5, 8}, {8, 5, 2, 6}, {7, 8, 6, 3}}};
inline constexpr std::array<Tri, 8> kTriTriangles = {
    {{8, 0, 4}, {8, 4, 1}, {8, 1, 5}, {8, 5, 2}, {8, 2, 6}, {8, 6, 3}, {8, 3, 7}, {8, 7, 0}}};

inline constexpr std::array<Tri, 4> kSymmetricSplit = {{{0, 3, 5}, {3, 1, 4}, {5, 4, 2}, {3, 4, 5}}};

// Fan about triangle edge e (0: edge 0-1, 1: edge 1-2, 2: edge 2-0), fanned around node 3+e.
constexpr std::array<Tri, 4> fan_split(int e) {
  // Written for e = 2, (M=5, P=0, Q=1, R=2): (5,0,3) (5,3,1) (5,1,4) (5,4,2); other edges rotate it.
  constexpr std::array<Tri, 4> base = {{{5, 0, 3}, {5, 3, 1}, {5, 1, 4}, {5, 4, 2}}};
  const int s = (e + 1) % 3;
  std::array<Tri, 4> out{};
  for (int t = 0; t < 4; ++t)
    for (int k = 0; k < 3; ++k) {
      const int n = base[static_cast<std::size_t>(t)][static_cast<std::size_t>(k)];
      out[static_cast<std::size_t>(t)][static_cast<std::size_t>(k)] =
          static_cast<std::uint8_t>(n < 3 ? (n + s) % 3 : 3 + (n - 3 + s) % 3);
    }
  return out;
}

// Index of hex edge (a,b) in tables::kHexEdges (either direction), -1 if it is not an edge.
constexpr int hex_edge_index(int a, int b) {
  for (int e = 0; e < 12; ++e) {
    const auto& ed = tables::kHexEdges[static_cast<std::size_t>(e)];
    if ((ed[0] == a && ed[1] == b) || (ed[0] == b && ed[1] == a)) return e;
  }
  return -1;
}

// Template node ids (hex_template.h numbering) of the 9 local nodes of hex face f (0..5),
// corners in the outward winding of tables::kHexFaces[f].
constexpr std::array<std::int32_t, 9> template_face_nodes(int f) {
  const auto& v = tables::kHexFaces[static_cast<std::size_t>(f)].v;
  std::array<std::int32_t, 9> n{};
  for (int i = 0; i < 4; ++i) {
    n[static_cast<std::size_t>(i)] = v[static_cast<std::size_t>(i)];
    n[static_cast<std::size_t>(4 + i)] =
        8 + hex_edge_index(v[static_cast<std::size_t>(i)], v[static_cast<std::size_t>((i + 1) % 4)]);
  }
  n[8] = 20 + f;
  return n;
}

}  // namespace hc::face_patterns
