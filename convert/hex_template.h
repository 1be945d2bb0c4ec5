// Conversion templates for one hex (the paper's H0-H9), as data: reference-cube node coordinates
// and connectivity, plus the interpreter that places them into a real hex.
//
// Reference cube [0,1]^3, hex corner order (Abaqus): 0 (0,0,0) 1 (1,0,0) 2 (1,1,0) 3 (0,1,0)
// 4 (0,0,1) 5 (1,0,1) 6 (1,1,1) 7 (0,1,1). Faces in element_tables.h order (S1..S6):
// 0: z=0, 1: z=1, 2: y=0, 3: x=1, 4: y=1, 5: x=0.
//
// Template node numbering, shared by every template so that neighbours conform by construction:
//   0..7    the hex corners
//   8..19   the midpoints of the 12 hex edges, in tables::kHexEdges order
//   20..25  the centre node of each of the 6 faces, in face order (the only face-interior node
//           either pattern has)
//   26..    interior nodes, template specific
// A template whose face f is rectangular carries the 4 quads of that face; triangular, its 8
// triangles (union jack around node 20+f); convert/face_patterns.h has both as data.
//
// Construction (convert/template_construction.cpp, design note templates.md): H0 midpoint split,
// H3 the T pattern swept in two layers, H9 a centre node and 48 tets; H1-H8 a rectangular core
// on an R-R axis (else a triangular core on a T-T axis) plus four caps; H5 the double-hoop core
// plus four caps. Every element is positively oriented. Reference quality (unit cube, minimum
// scaled Jacobian): 0.41-0.48 for H1, H2, H4, H6-H8, 0.31 for H5 (`hexconform templates`).
#pragma once

#include <array>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "mesh/mesh.h"

namespace hc {

enum class FacePattern : std::uint8_t { Rect = 0, Tri = 1 };
using FacePatterns = std::array<FacePattern, 6>;

inline constexpr int kTemplateCorner = 0, kTemplateEdge = 8, kTemplateFace = 20, kTemplateInterior = 26;

// Assignment index 0..63: bit f set when face f is triangular.
int assignment_index(const FacePatterns& p);
FacePatterns assignment_patterns(int index);
// "TRRRRR": one letter per face in face order.
std::string assignment_name(const FacePatterns& p);

struct HexTemplate {
  FacePatterns patterns{};
  int class_id = 0;                 // 0..9 = H0..H9
  std::vector<Vec3> ref_nodes;      // reference-cube coordinates, numbered as above
  std::vector<ElementBlock> blocks; // element node ids index ref_nodes
  // For cap suppression: per face, the element indices (block, index) of the cap module on it,
  // empty for wing faces and for H0/H3/H9. core_axis: 0=x,1=y,2=z, -1 when there is no core.
  std::array<std::vector<ElemRef>, 6> cap_elements;
  int core_axis = -1;
  // Per face, the nodes (sorted) a cap shares with the rest of its template: its B-face (the
  // 3x5 core-slot nodes) and F-face nodes, with the face-edge nodes they include. After
  // suppression these are the nodes to identify with their mirror images in the neighbour.
  std::array<std::vector<std::int32_t>, 6> cap_interface_nodes;

  // Closed-form construction (design note sections 2-4) before the reference optimisation;
  // same numbering as ref_nodes. Kept for reporting.
  std::vector<Vec3> ref_nodes_initial;
  // Derived once for fast placement: every element corner as (corner, nbr0, nbr1, nbr2) node ids
  // (element_tables.h corner triples), and for each node the corners that use it (CSR).
  std::vector<std::array<std::int32_t, 4>> corners;
  std::vector<std::int32_t> node_corner_begin, node_corners;
  double ref_min_sj = 0;  // minimum scaled Jacobian of ref_nodes
};

// Class of an assignment by invariants (number of triangular faces, opposite pairs):
// 0 none T, 1 one, 2 two adjacent, 3 two opposite, 4 three with an opposite pair, 5 three at a
// corner, 6 four with the R faces opposite, 7 four with the R faces adjacent, 8 five, 9 six.
int template_class(const FacePatterns& p);
// "H0".."H9"
std::string class_name(int class_id);

// The template of one of the 64 assignments, built once and cached (thread-safe). Every
// assignment is a cube rotation of its class's template, so all share their class's quality.
// The reference node positions come from the embedded table (template_reference_nodes.inc);
// a class whose table no longer fits its construction is optimised at first use instead.
const HexTemplate& hex_template(const FacePatterns& p);

// True when every class's reference nodes were taken from the embedded table.
bool reference_tables_in_use();
// Developer use: optimises every class's reference template from its closed form (ignoring
// the table) and returns the C++ source of convert/template_reference_nodes.inc.
std::string reference_nodes_source();

struct PlaceOptions {
  bool optimise = true;  // move interior nodes to raise the minimum scaled Jacobian; never inverts
  int max_sweeps = 6;    // local node-move sweeps at most
  double focus = 0.03;   // each sweep moves only nodes within this of the current minimum SJ
  // Skip the optimisation when the mapped template already reaches this fraction of the
  // reference template's minimum scaled Jacobian (a near-parallelepiped hex).
  double skip_fraction = 0.9;
};

// What placement achieved (optional out-parameter).
struct PlaceReport {
  double min_sj_mapped = 0;  // after the trilinear map and the face-centre overrides
  double min_sj = 0;         // of the returned positions
  bool optimised = false;    // the node optimisation ran
  bool valid = false;        // every corner Jacobian of the returned positions is > 0
};

// Positions of every template node inside the real hex with these 8 corners (hex order):
// trilinear map of ref_nodes, then each face centre in face_centre_override (may be empty, or 6
// entries where NaN means "keep the bilinear centre") replaced, then interior nodes optimised.
// Boundary nodes are computed symmetrically (edge midpoint (a+b)/2, face centre
// ((a+c)+(b+d))/4) so neighbours built independently get bit-identical shared nodes. Interior
// nodes first follow the face-centre overrides (a displacement that fades towards the opposite
// face), then move by local sweeps that never lower the minimum scaled Jacobian (escalating to
// all nodes and a bounded global optimisation if a tangle remains). Cost: about 1-17 us per hex
// mapped only, 0.15-0.35 ms with the sweeps. When the result still has a corner Jacobian <= 0:
// report->valid is false, or, without a report, throws hc::Error(Validation) naming the template.
// Thread-safe.
std::vector<Vec3> place_template(const HexTemplate& t, std::span<const Vec3, 8> corners,
                                 std::span<const Vec3> face_centre_override = {},
                                 const PlaceOptions& opt = {}, PlaceReport* report = nullptr);

}  // namespace hc
