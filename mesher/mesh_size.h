// The default element size: the final (conformal) edge length that gives about a requested
// number of elements for this solid, from its volume and bounding box.
#pragma once

#include <cstddef>

#include "mesh/mesh.h"

namespace hc {

// Elements of the conformal mesh per H^3 of volume, measured on the nine samples at their
// default sizes (8.0-11.9, median 9.7, mean 10.0; thin-walled housing_t13 13.7):
// the conversion makes about this many elements per cube of its edge length.
inline constexpr double kElementsPerCubicSize = 10.0;

// Final edge length H for about target_elements elements, capped at a quarter of the
// smallest bounding-box extent so thin solids still get elements across. s: closed (either orientation).
double default_mesh_size(const Surface& s, std::size_t target_elements = 100000);

// Signed volume enclosed by a closed surface (positive when outward oriented), summed as cones
// from `apex` (any point gives the same volume; one near the part keeps more digits).
double enclosed_volume(const Surface& s, const Vec3& apex = {});

}  // namespace hc
