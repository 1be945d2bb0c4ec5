// A small mesh with one element of every type (positive orientation, quadratic mid-edge nodes on
// the edge midpoints, tables from mesh/element_tables.h) and region ids, for the io tests.
#pragma once

#include <vector>

#include "mesh/element_tables.h"
#include "mesh/mesh.h"

namespace hc::iotest {

inline std::vector<Vec3> reference_corners(ElemType t) {
  switch (linear_type(t)) {
    case ElemType::Tet4: return {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
    case ElemType::Pyramid5: return {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}, {0.5, 0.5, 1}};
    case ElemType::Prism6: return {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}, {1, 0, 1}, {0, 1, 1}};
    default: return {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}, {0, 0, 1}, {1, 0, 1}, {1, 1, 1}, {0, 1, 1}};
  }
}

// Appends one element of type t, shifted by offset and slightly sheared so no two elements
// coincide and no coordinate is a round number; mid-edge nodes sit on edge midpoints.
inline void add_reference_element(Mesh& m, ElemType t, Vec3 offset, std::int32_t region) {
  auto pts = reference_corners(t);
  for (auto& p : pts) p = Vec3{p.x * 1.1 + 0.013 * p.z, p.y * 0.9, p.z * 1.3} + offset;
  if (is_quadratic(t))
    for (const auto& e : element_table(t).edges) pts.push_back((pts[e[0]] + pts[e[1]]) * 0.5);
  std::vector<std::int32_t> ids;
  for (const auto& p : pts) {
    ids.push_back(static_cast<std::int32_t>(m.nodes.size()));
    m.nodes.push_back(p);
  }
  m.block(t).add(ids, region);
}

// Two elements of each type in `types`, regions 0..3 spread over them.
inline Mesh every_type_mesh(const std::vector<ElemType>& types, bool regions = true) {
  Mesh m;
  int k = 0;
  for (auto t : types)
    for (int copy = 0; copy < 2; ++copy, ++k)
      add_reference_element(m, t, Vec3{2.0 * k + 0.1, 0.25 * copy - 3.7, 1e-3 * k}, regions ? (k % 4) : -1);
  return m;
}

inline const std::vector<ElemType>& all_types() {
  static const std::vector<ElemType> v = {ElemType::Tet4,  ElemType::Pyramid5, ElemType::Prism6, ElemType::Hex8,
                                          ElemType::Tet10, ElemType::Prism15,  ElemType::Hex20};
  return v;
}

}  // namespace hc::iotest
