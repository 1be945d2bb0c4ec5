// The modular construction of the conversion templates (design note templates.md sections 2-5):
// core and cap modules as data, swept and placed by cube frames, merged into one numbered
// template in the reference cube. Used by hex_template.cpp; not optimised here.
#pragma once

#include <array>

#include "convert/hex_template.h"

namespace hc::detail {

// A proper cube rotation as a signed permutation matrix acting on centred coordinates
// X = 2x - 1; m[r][c].
struct CubeRotation {
  std::array<std::array<int, 3>, 3> m{};
  Vec3 apply(const Vec3& centred) const;
  // Image of face f (hex face numbering) under the rotation.
  int face_image(int f) const;
};
// The 24 proper rotations of the cube (identity first).
const std::array<CubeRotation, 24>& cube_rotations();

// Builds the closed-form template of an assignment with the modular rules: H0, H3, H9 directly;
// a rectangular core on an R-R axis, else a triangular core on a T-T axis, plus four caps of the
// faces' own patterns; the double-hoop core for three T faces meeting at a corner. Node
// numbering per hex_template.h; cap_elements and core_axis filled; every element positive.
// The derived fields (corners, ref_nodes_initial, ref_min_sj) are left empty.
HexTemplate build_template(const FacePatterns& p);

// The same template rotated: node coordinates rotated about the cube centre and the boundary
// nodes renumbered, faces and cap lists carried over. Keeps every element positive.
HexTemplate rotate_template(const HexTemplate& t, const CubeRotation& g);

}  // namespace hc::detail
