// Pillowing: one layer of elements laid along the whole boundary of a conformal mesh. Each
// boundary node gets a copy that stays where it is, the node itself moves a little inwards, and
// each boundary quad becomes a hex, each boundary triangle a prism, between the face and its
// moved copy. The side faces of the layer are quads shared by two layer elements, so the mesh
// stays conformal with no quad touching a triangle.
//
// Why: the worst elements of a fitted mesh sit at the boundary with three or four of their nodes
// on the surface, where a node may only slide on the surface and cannot make them thicker. After
// pillowing none of the old elements has a node on the boundary, so every one of their nodes is
// free, and each layer element has one face on the surface and takes its shape from that face.
#pragma once

#include <cstddef>

#include <nlohmann/json_fwd.hpp>

#include "mesh/mesh.h"

namespace hc {

struct PillowOptions {
  // Layer thickness as a fraction of the mean length of the boundary edges at each node (or of
  // its shortest element edge, if shorter).
  double thickness = 0.3;
  // A node's inward move is halved (at most max_halvings times) until every element around it
  // keeps at least min(floor, its scaled Jacobian before); the optimisation then takes up what
  // is left and keeps each inner node at least half that deep (a thinner layer would have worse
  // aspect ratios).
  double floor = 0.2;
  int max_halvings = 3;
  // Where no direction is inside all of a node's faces by at least this cosine (a fold of the
  // boundary), the elements around the node are left out of the layer.
  double min_inward_cosine = 0.2;
  // Then the nodes around elements below improve_target are optimised (improve_nodes).
  double improve_target = 0.2;
  int improve_sweeps = 4;
  // Times the layer is optimised at most: after each but the last, the elements under layer
  // elements worse than they were are left out and the layer is laid again.
  int max_improve_rounds = 3;
  // Times at most the elements that would still lower the worst of their type are left out and
  // the layer laid again, before the layer is given up.
  int max_rescue_rounds = 8;
};

struct PillowReport {
  std::size_t boundary_faces = 0;  // of the mesh before
  std::size_t layer_faces = 0;     // faces the layer stands on (boundary faces and faces towards left-out elements)
  std::size_t new_nodes = 0, hexes = 0, prisms = 0;
  std::size_t left_out = 0;        // elements left outside the layer, around folds
  int rounds = 0;                  // times the layer was laid (again after leaving elements out)
  std::size_t shortened = 0;       // nodes whose inward move was shortened to keep the floor
  int rescue_rounds = 0;           // times elements that lowered a type's worst were left out
  double min_sj_before = 0, min_sj_after = 0;
  nlohmann::json to_json() const;
};

// A conformal linear mesh (tet/prism/hex, no pyramid). Adds the layer in place: new nodes are
// appended (the copies on the boundary), new hexes and prisms appended to their blocks, in the
// region of the element whose face they stand on. Where the boundary folds, the elements around
// the fold are left out: the layer passes under them, and they keep their shape. Throws
// hc::Error (Internal), leaving m unchanged, if the layer would invert an element or lower the
// worst scaled Jacobian of any element type (below min(what it was - 0.01, floor)) even after
// the elements that lower it are left out, or if the layer with them left out raises nothing.
void pillow_boundary(Mesh& m, const PillowOptions& opt = {}, PillowReport* report = nullptr);

}  // namespace hc
