// The conformity checker every stage relies on: is this a valid conformal mesh of hexes, prisms
// and tets with no pyramid and no inverted element? Counts every violation by rule and keeps the
// first offending element ids of each. Near-linear: faces are grouped, and node triples shared
// by faces found, in one sweep over the faces bucketed by their smallest node; the geometric
// tests (hanging nodes, triangles lying on quads) use a spatial hash grid.
//
// Rules:
// - pyramid: the element is a pyramid5.
// - inverted: some corner Jacobian (corner where three edges meet) is <= 0.
// - nonmanifold_face: a face (node set) used by more than two elements.
// - quad_touches_triangles: a quad face whose area is covered, fully or in part, by triangle
//   faces of other elements: a triangle face using 3 of its 4 nodes, or (geometric) a boundary
//   triangle lying in the plane of an unmatched quad and overlapping it.
// - quad_shares_three_nodes: two different quad faces with exactly three nodes in common.
// - hanging_node: a node lying inside an edge or a face of an element it does not belong to
//   (distance below tolerance x the local edge length). Only unmatched faces and their edges
//   can carry one, so only those are searched.
// - coincident_nodes: two distinct nodes closer than tolerance x the local edge length (a crack).
// - orientation: an interior face whose two elements do not wind it in opposite directions
//   (the elements fold over each other), or whose two quads order the four nodes differently.
// - midside_mismatch (quadratic meshes): an edge whose elements do not all share one mid-edge
//   node, or that a linear and a quadratic element both use.
// conformal() is: no nonmanifold face, no quad/triangle contact, no three-node quad pair, no
// hanging or coincident node, no orientation mismatch, no midside mismatch. passed() adds: no pyramid, no inverted,
// and at least one element (an empty mesh is no valid result).
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "mesh/mesh.h"
#include "mesh/topology.h"

namespace hc {

enum class CheckRule : std::uint8_t {
  Pyramid,
  Inverted,
  NonmanifoldFace,
  QuadTouchesTriangles,
  QuadSharesThreeNodes,
  HangingNode,
  CoincidentNodes,
  Orientation,
  MidsideMismatch,
};
inline constexpr int kNumCheckRules = 9;
const char* to_string(CheckRule r);  // "pyramid", "inverted", ... (the JSON keys)

// One offence: the element (global id, 0-based) that breaks the rule, and what else is involved.
struct CheckIssue {
  CheckRule rule = CheckRule::Pyramid;
  std::int64_t element = -1;
  std::int64_t other_element = -1;  // the other element of a contact/shared face, if any
  std::int64_t node = -1;           // the hanging or coincident node, if any
  std::string detail;               // one line, human readable
};

struct CheckOptions {
  // Hanging/coincident node and coplanarity tolerance, relative to the local edge length.
  double relative_tolerance = 1e-6;
  // Examples kept per rule.
  std::size_t max_examples = 10;
  // The geometric tests (hanging nodes, coincident nodes, coplanar triangle-on-quad); the
  // topological ones always run.
  bool geometric = true;
  // When set, receives the boundary faces (each face of one element only, outward), which
  // the check finds anyway: topology.h's boundary_faces without a second pass over the faces.
  std::vector<ElementFace>* boundary = nullptr;
};

struct CheckReport {
  std::size_t nodes = 0;
  std::size_t elements = 0;
  std::size_t unused_nodes = 0;  // referenced by no element (reported, not a failure)
  std::size_t boundary_triangles = 0;  // faces used by exactly one element
  std::size_t boundary_quads = 0;
  std::size_t interior_faces = 0;      // faces shared by exactly two elements

  // Number of offences per rule: elements for pyramid/inverted, faces for the face rules
  // (quad_touches_triangles counts quad faces, quad_shares_three_nodes counts quad pairs),
  // nodes for hanging/coincident nodes (coincident: nodes that have a twin), edges for
  // midside mismatches.
  std::array<std::size_t, kNumCheckRules> counts{};
  // The first max_examples offences of each rule, in element (then node) order.
  std::vector<CheckIssue> issues;

  std::size_t count(CheckRule r) const { return counts[static_cast<int>(r)]; }
  bool conformal() const;
  bool passed() const {
    return elements > 0 && conformal() && count(CheckRule::Pyramid) == 0 && count(CheckRule::Inverted) == 0;
  }
};

// Throws Error(BadInput) on a missing or non-finite node (validate_references) and on more than
// 2^29 elements.
CheckReport check_mesh(const Mesh& m, const CheckOptions& opt = {});

// Human summary: verdict, counts, boundary faces, then the first offending elements by rule.
std::string format_check_report(const CheckReport& r);
nlohmann::json check_to_json(const CheckReport& r);

}  // namespace hc
