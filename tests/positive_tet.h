// Adds a tet to a test mesh's tet block, wound positively whichever way its nodes are given.
#pragma once

#include <array>
#include <cstdint>
#include <utility>

#include "mesh/geometry.h"
#include "mesh/mesh.h"

namespace hc {

inline void add_positive_tet(Mesh& m, std::array<std::int32_t, 4> t) {
  if (tet_volume(m.nodes[static_cast<std::size_t>(t[0])], m.nodes[static_cast<std::size_t>(t[1])],
                 m.nodes[static_cast<std::size_t>(t[2])], m.nodes[static_cast<std::size_t>(t[3])]) < 0)
    std::swap(t[2], t[3]);
  m.block(ElemType::Tet4).add(t);
}

}  // namespace hc
