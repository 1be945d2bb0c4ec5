// The subdivision of one tet whose faces are split in the Split4 or Fan pattern, with or without
// its centre node (paper section 3.2: the centre node "will be deleted by ... local
// transformation ... as many as possible").
//
// With the centre: each face's four triangles joined to the centroid (16 tets).
// Without: the midpoint split (4 corner tets and the inner octahedron cut around one of its three
// diagonals, 8 tets, every face Split4), then, for each Fan face, a boundary 2-2 flip: the face's
// corner triangle at the vertex y opposite the fan edge and its middle triangle form the
// parallelogram (M, m_xy, y, m_yz); when their two tets share the apex (the octahedron diagonal
// runs through the fan centre M) they are replaced by the two tets on the other diagonal M-y,
// which is the Fan pattern. Every fanned face whose fan centre lies on the chosen diagonal is
// matched so; flipping the faces in another order reaches more (one flip can give the next its
// common apex): 158 of the 256 pattern combinations of a tet, all 46 with the fan centres on one
// diagonal among them. The centre is removed only when all 8 tets are positive and their minimum
// scaled Jacobian is at least min(floor, that of the 16-tet split); of the feasible diagonals and
// orders the best is taken.
#pragma once

#include <array>
#include <cstdint>

#include "mesh/vec3.h"

namespace hc::conv {

// Local node ids: 0..3 the tet corners, 4 + k the midpoint of edge k in the order
// (0,1) (0,2) (0,3) (1,2) (1,3) (2,3); 10 the centroid.
inline constexpr int kTetMid[4][4] = {{-1, 4, 5, 6}, {4, -1, 7, 8}, {5, 7, -1, 9}, {6, 8, 9, -1}};
inline constexpr int kTetCentroid = 10;

using LocalTet = std::array<std::uint8_t, 4>;

struct TetSplit {
  int count = 0;                    // 8 (no centre) or 16
  std::array<LocalTet, 16> tets{};  // positively oriented
  double min_sj = 0;
};

// fan[f]: for each face of the tet in element_tables order, -1 for Split4, else the local corner
// y opposite the fan edge. x: positions of the 11 local nodes (corners, midpoints, centroid).
TetSplit split_with_centre(const std::array<int, 4>& fan, const std::array<Vec3, 11>& x);
// Returns count 0 when no diagonal gives a valid split at or above min(floor, with_centre_sj).
TetSplit split_without_centre(const std::array<int, 4>& fan, const std::array<Vec3, 11>& x, double floor,
                              double with_centre_sj);

}  // namespace hc::conv
