// The input rules of the conversion (paper section 4; design/templates.md 6.5) checked on any
// mesh, from node sets and face windings alone:
//  - only linear hexes, prisms and tets;
//  - a face node set used by at most two element faces, with opposite windings;
//  - a hex quad not shared wholly may meet triangles or other hex quads through three nodes, all
//    implying one diagonal, and two quads sharing three nodes share that diagonal (Fig. 18);
//  - a prism quad is wholly shared with one quad or wholly exposed: no triangle, no quad sharing
//    three nodes;
//  - nothing lies inside a wholly shared quad (e.g. a flat tet between two hexes);
//  - prisms stacked through triangles (chains) do not have two ends on hex quads whose
//    diagonals, carried along the chain, differ.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "mesh/mesh.h"

namespace hc {

enum class RequirementRule : std::uint8_t {
  UnsupportedElement,     // pyramid or quadratic element
  NonManifoldFace,        // a node set used by three or more faces, or twice with one winding
  QuadDiagonalMismatch,   // Fig. 18, or a hex quad met with both diagonals
  PrismQuadNotConformal,  // prism quad touching a triangle or sharing three nodes with a quad
  FaceInsideSharedQuad,   // something between two quads with the same nodes
  PrismChainConflict,     // chain ends carry different diagonals
};
const char* to_string(RequirementRule r);

struct RequirementViolation {
  RequirementRule rule;
  std::vector<std::size_t> elements;  // global element ids involved
  std::vector<std::int32_t> nodes;    // the face or edge concerned
  std::string message;                // one line, for reports
};

std::vector<RequirementViolation> find_requirement_violations(const Mesh& m);

}  // namespace hc
