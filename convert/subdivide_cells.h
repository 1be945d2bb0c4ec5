// The conversion proper: every cell of the admissible working mesh is subdivided so that all
// faces conform: tets into 16 (centre node, each face 4-split or fanned) or, with centre removal
// on, into 8 without the centre node where split_tet.h finds a valid split of good quality,
// prisms by their chain plan, hexes by the H0..H9 templates (apply_templates.h). Shared nodes come from SharedNodes; each cell's own
// interior nodes are numbered in cell order, so the output does not depend on the thread count.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "convert/assign_face_patterns.h"
#include "convert/prism_chains.h"
#include "convert/work_mesh.h"
#include "mesh/mesh.h"

namespace hc::conv {

// Pattern of one triangle face, the same on both sides of the face.
enum class TriKind : std::uint8_t { Split4, Fan, Quad3 };
struct TriPattern {
  TriKind kind = TriKind::Split4;
  Edge fan = kNoEdge;  // Fan: the edge whose midpoint is the fan centre
};

struct SubdivideOptions {
  bool remove_centre_nodes = true;
  bool optimise_templates = true;
  int threads = 0;
};

struct SubdivideStats {
  std::array<std::size_t, 10> hex_classes{};  // H0..H9
  std::size_t tets_16 = 0, tets_8 = 0;        // tets split with / without a centre node
  std::size_t tets_8_constrained = 0;         // of tets_8: with a Fan face (matched by 2-2 flips)
  std::size_t prisms_hex6 = 0, prisms_split4 = 0, prisms_fan = 0;
  std::size_t t_faces = 0;                    // hex faces given the T pattern
  double non_planar_volume_change = 0;            // volume change from non-planar T faces (signed)
};

struct Subdivision {
  Mesh mesh;
  // Per output element (global id): the working-mesh cell; empty when no hex has a template with
  // caps and the input has no regions (nothing needs it then).
  std::vector<std::uint32_t> parent;
};

Subdivision subdivide_cells(const WorkMesh& w, const FaceAnalysis& fa, const std::vector<PrismPlan>& plan,
                            const SubdivideOptions& opt, SubdivideStats& stats);

// The pattern every element uses on triangle face f of cell c.
TriPattern triangle_pattern(const WorkMesh& w, const FaceAnalysis& fa, const std::vector<PrismPlan>& plan,
                            std::size_t c, int f);

}  // namespace hc::conv
