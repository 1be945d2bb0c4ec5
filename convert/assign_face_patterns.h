// Which faces of the working mesh touch what (section 4, Fig. 17), and from that the pattern of
// every hex quad face: R when it is wholly shared with one quad or wholly exposed, T when any part
// of it meets triangles or shares exactly three nodes with another quad. A T face records its
// diagonal: the segment between the two of its corners that the contacting triangle (or quad
// half) has but that are not adjacent in the quad.
//
// Only faces without a full match take part in the three-node search: a quad shared as a whole
// with another quad is conformal and cannot also touch triangles in a valid mesh.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "convert/work_mesh.h"

namespace hc::conv {

// The rules of section 4 that an input can break, and whether convert can repair them.
enum class Rule : std::uint8_t {
  NonManifold,       // a face used by three or more elements (not repairable)
  Overlap,           // contacts on one quad with both diagonals, or on a shared quad (not repairable)
  PrismQuadContact,  // sec. 4.2: a prism quad touching triangles or sharing three nodes (legalised)
  Fig18Diagonal,     // sec. 4.1 / Fig. 18: two hex quads share three nodes but not the diagonal (legalised)
  Inverted,          // an element with mixed-sign corner Jacobians (not repairable)
  Degenerate,        // an element with a zero corner Jacobian or repeated node (not repairable)
};
const char* to_string(Rule r);
// One-line description of what the rule demands, for messages.
const char* rule_text(Rule r);

struct Violation {
  Rule rule;
  std::vector<std::int32_t> cells;  // working-mesh cells involved (sorted)
};

using Edge = std::array<std::int32_t, 2>;  // sorted node ids; {-1,-1} = none
inline constexpr Edge kNoEdge{-1, -1};

struct FaceAnalysis {
  // Indexed by cell * 6 + local face.
  std::vector<std::int32_t> across;  // cell sharing the whole face (same node set), -1 if none
  // Quad faces: the T diagonal (kNoEdge for R faces). Triangle faces: the quad diagonal it lies
  // on, when the triangle covers half of a hex quad (kNoEdge otherwise).
  std::vector<Edge> diag;
  std::vector<std::int32_t> contact;  // the cell on the other side of a partial contact, or -1
  std::vector<Violation> violations;

  static std::size_t at(std::size_t cell, int local) { return cell * 6 + static_cast<std::size_t>(local); }
};

FaceAnalysis assign_face_patterns(const WorkMesh& w, int threads = 0);

inline Edge make_edge(std::int32_t a, std::int32_t b) { return a < b ? Edge{a, b} : Edge{b, a}; }

// The outward corner ids of local face f of cell c (size 3 or 4, element_tables order).
int cell_face(const Cell& c, int f, std::array<std::int32_t, 4>& out);

}  // namespace hc::conv
