// One candidate element of the recombination (a hex or a prism made of tets) and the shape tests
// every candidate passes. Shared by the hex, prism and prism-pair finders and the greedy selection.
#pragma once

#include <array>
#include <cstdint>

#include "mesh/mesh.h"
#include "tet_adjacency.h"

namespace hc {

// One mesh triangle on an element face, named by the tet inside the element and its local face.
struct FaceHalf {
  std::int32_t tet = -1;
  std::int8_t local = -1;
};

struct Candidate {
  ElemType type = ElemType::Hex8;        // Hex8 or Prism6
  std::array<std::int32_t, 8> v{};       // corners, Abaqus order, positively oriented
  std::array<std::int32_t, 12> tets{};   // the tets it replaces
  std::uint8_t ntets = 0;
  // Per element-table face f: halves[2f], halves[2f+1] (a triangle face uses halves[2f] only).
  std::array<FaceHalf, 12> halves{};
  // Per quad face: which diagonal the tets put on it, 0 = corners 0-2 of the face, 1 = corners 1-3.
  std::array<std::uint8_t, 6> diag{};
  double quality = 0;  // min scaled Jacobian

  int num_faces() const { return type == ElemType::Hex8 ? 6 : 5; }
  int face_size(int f) const;
  // Node id of corner c (0..3) of local face f, outward winding.
  std::int32_t face_node(int f, int c) const;
  // The diagonal of quad face f as node ids (smaller first).
  std::array<std::int32_t, 2> diagonal(int f) const;
};

// Quad shape limits from the options: a face with corners p0..p3 (cyclic) passes when every
// corner's sine (signed against the mean normal) is at least min_sine and the dihedral between the
// two triangles of either diagonal split is at most the warp limit.
struct ShapeLimits {
  double min_scaled_jacobian = 0.3;
  double cos_max_warp = 0.866;
};
bool quad_shape_ok(const Vec3& p0, const Vec3& p1, const Vec3& p2, const Vec3& p3, const ShapeLimits& lim);

// Fills halves/diag from the candidate's tets and checks that those tets fill the element exactly:
// their outer triangles are exactly two per quad face (split by one diagonal) and one per triangle
// face. Also checks quality (min scaled Jacobian) and quad shapes; sets `quality`.
bool bind_candidate(Candidate& c, const TetAdjacency& adj, const ShapeLimits& lim);

}  // namespace hc
