// Hexes through the H0..H9 templates (convert/hex_template.h): template corner, edge and face
// nodes map to the cell's corners and shared nodes; a T face's centre is the midpoint of the
// diagonal shared with the neighbouring triangles (design note 6.6); interior nodes are placed by
// place_template() and numbered after `first_new`.
#pragma once

#include <array>
#include <cstdint>
#include <span>
#include <vector>

#include "convert/assign_face_patterns.h"
#include "convert/hex_template.h"
#include "convert/shared_nodes.h"
#include "convert/work_mesh.h"

namespace hc::conv {

// The face patterns of hex cell c (T where the analysis found a diagonal).
FacePatterns hex_face_patterns(const FaceAnalysis& fa, std::size_t c);

// Writes the template's elements (global ids) into out[type] at the given positions and the
// positions of its interior nodes into new_xyz (template interior order). xyz holds every corner
// and shared node. Returns false when no placement without inverted elements was found.
bool apply_template(const HexTemplate& t, const Cell& hex, const FaceAnalysis& fa, std::size_t c,
                    const SharedNodes& shared, std::span<const Vec3> xyz, std::int32_t first_new, bool optimise,
                    std::int32_t* out_tet, std::int32_t* out_prism, std::int32_t* out_hex, Vec3* new_xyz);

}  // namespace hc::conv
