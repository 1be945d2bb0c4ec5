// The boundary of a mesh as a set of faces given by their corner positions: compares boundaries
// across stages that renumber or remove nodes.
#pragma once

#include <algorithm>
#include <array>
#include <set>
#include <vector>

#include "mesh/topology.h"

namespace hc {

// Each boundary face as its corners' coordinates, the corners sorted.
inline std::set<std::vector<double>> boundary_geometry(const Mesh& m) {
  std::set<std::vector<double>> s;
  for (const ElementFace& f : boundary_faces(m)) {
    std::vector<std::array<double, 3>> pts;
    for (int i = 0; i < f.size; ++i) {
      const Vec3& x = m.nodes[static_cast<std::size_t>(f.nodes[static_cast<std::size_t>(i)])];
      pts.push_back({x.x, x.y, x.z});
    }
    std::sort(pts.begin(), pts.end());
    std::vector<double> flat;
    for (const auto& q : pts) flat.insert(flat.end(), q.begin(), q.end());
    s.insert(flat);
  }
  return s;
}

}  // namespace hc
