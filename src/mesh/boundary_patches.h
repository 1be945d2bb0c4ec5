// The boundary of a volume mesh split into named patches, so that FE loads and supports can be
// applied by name: by sharp feature edges (dihedral angle above a threshold) and, for a
// multi-solid STL, by solid. With an input surface the split is made on the STL triangles and
// each boundary face goes to the patch of the STL triangle nearest its centroid, so patch names
// depend on the STL and the angle only, not on the mesh resolution.
#pragma once

#include <string>
#include <vector>

#include "mesh/geometry.h"
#include "mesh/mesh.h"
#include "mesh/surface_projector.h"
#include "mesh/topology.h"

namespace hc {

struct BoundaryPatch {
  std::string name;                // P1, P2, ...
  std::string solid;               // STL solid name (multi-solid STL), else empty
  std::vector<ElementFace> faces;  // boundary faces, outward winding
  double area = 0;
  Vec3 centroid{};                 // area-weighted
  Vec3 mean_normal{};              // area-weighted mean of the unit normals (short on a curved patch)
  BoundingBox box;                 // of the face corners
};

struct PatchOptions {
  double feature_angle_deg = 30;    // neighbours whose normals differ by more are split
  const Surface* surface = nullptr;  // the input STL; null: split the mesh boundary itself
};

// Patches ordered by their first STL triangle (or first boundary face without a surface), named
// P1..Pn in that order. With a surface, the number is that of the STL patch among all of them, so
// names are the same on every mesh of one STL; empty STL patches (no mesh face maps to them) are
// left out, leaving gaps.
std::vector<BoundaryPatch> boundary_patches(const Mesh& m, const PatchOptions& opt = {});

// Patch label of every STL triangle: triangles joined across manifold edges where their normals
// differ by at most the angle (and, for a multi-solid STL, the solid is the same). The label is
// the smallest triangle index of the patch.
std::vector<std::int32_t> surface_patch_labels(const Surface& s, double feature_angle_deg);

// For each face, the surface_patch_labels label of the STL triangle nearest its centroid among
// those facing its way (within 60 degrees; any triangle when none does).
std::vector<std::int32_t> face_patch_labels(const Mesh& m, const std::vector<ElementFace>& faces,
                                            const SurfaceProjector& proj, const std::vector<std::int32_t>& tri_label);

// Corner positions of a face; its area and its area-weighted normal (unnormalised, length = area
// for planar faces; quads split along the diagonals' cross product).
double face_area(const ElementFace& f, std::span<const Vec3> xyz);
Vec3 face_normal(const ElementFace& f, std::span<const Vec3> xyz);
Vec3 face_centroid(const ElementFace& f, std::span<const Vec3> xyz);

}  // namespace hc
