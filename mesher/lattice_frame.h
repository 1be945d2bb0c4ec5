// The orientation and offset of the cubic lattice placed inside a solid. A lattice cell cut by
// the surface ends as tets, so the lattice is turned to the part's own axes (for a machined
// part, the normals of its planar faces) and shifted so that its planes lie just inside the
// largest planar faces rather than a random fraction of a cell away.
#pragma once

#include <array>
#include <cstdint>

#include "mesh/mesh.h"

namespace hc {

// Orthonormal, right-handed axes.
using Frame = std::array<Vec3, 3>;

// How well the triangle normals follow the axes: sum of area x sum_k (n . e_k)^4 over the total
// area, from 1/3 (normals along the cube diagonals) to 1 (every normal along an axis).
double frame_alignment(const Surface& s, const Frame& f);

// The frame of best alignment among the coordinate axes, the frames spanned by two dominant
// normal directions, and those refined by small rotations; a frame replaces a simpler one
// (coordinate axes, then exact frames, then refined ones) only when clearly better aligned.
Frame lattice_frame(const Surface& s);

// Offset in [0, spacing) of the lattice planes along axis e (planes at offset + m x spacing, in
// coordinates p . e) that puts the planar faces facing +-e, weighted by area, as close as
// possible to the first plane inside them but not nearer than `gap` (a plane nearer than that
// loses its points to the separation from the surface).
double lattice_offset(const Surface& s, const Vec3& e, double spacing, double gap);

// The lattice covering a surface's bounding box: point (i, j, k) at
// base + (i axes[0] + j axes[1] + k axes[2]) x spacing, 0 <= i < count[0] and so on.
struct Lattice {
  Frame axes{Vec3{1, 0, 0}, Vec3{0, 1, 0}, Vec3{0, 0, 1}};
  Vec3 base;
  std::array<std::int64_t, 3> count{};
  double spacing = 0;
  Vec3 offset;  // the planes' offset along each axis, in units of the spacing, in [0, 1)
  Vec3 point(std::int64_t i, std::int64_t j, std::int64_t k) const {
    return base + axes[0] * (static_cast<double>(i) * spacing) + axes[1] * (static_cast<double>(j) * spacing) +
           axes[2] * (static_cast<double>(k) * spacing);
  }
};

// aligned: along lattice_frame, shifted by lattice_offset with the given gap; else along the
// coordinate axes, centred in the bounding box.
Lattice surface_lattice(const Surface& s, double spacing, double gap, bool aligned);

}  // namespace hc
