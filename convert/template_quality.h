// Quality figures of a small element set (one template), as in the paper's Table 3.
#pragma once

#include <cstddef>
#include <span>

#include "mesh/mesh.h"

namespace hc {

struct ElementSetQuality {
  std::size_t hexes = 0, prisms = 0, tets = 0, pyramids = 0;
  double min_sj = 0;        // minimum corner scaled Jacobian
  double max_aspect = 0;    // worst element edge-length ratio (longest / shortest edge)
  double max_warp_deg = 0;  // largest quad warp: the angle between the normals of the two
                            // triangles of a quad, the worse of its two diagonal splits
};

ElementSetQuality element_set_quality(std::span<const ElementBlock> blocks, std::span<const Vec3> xyz);

}  // namespace hc
