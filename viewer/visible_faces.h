// Which element faces a viewer must draw. The faces of all elements are grouped by node set once
// per mesh (sorted face keys, as in mesh/topology.h but leaner: a counting sort on the smallest
// node, then tiny sorts per bucket). For any subset of kept elements, the visible faces are then
// one pass over the groups: those used by exactly one kept element.
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include "mesh/mesh.h"

namespace hc {

struct FaceUse {
  std::uint32_t elem = 0;   // global element id
  std::uint8_t local = 0;   // local face index (element_table order)
};

struct FaceTable {
  std::vector<FaceUse> uses;               // every element face, equal node sets adjacent
  std::vector<std::uint32_t> group_begin;  // group g is uses[group_begin[g] .. group_begin[g+1])
  std::size_t num_groups() const { return group_begin.empty() ? 0 : group_begin.size() - 1; }
};

FaceTable build_face_table(const Mesh& m);

// Faces used by exactly one element with keep[elem] != 0, with that element's outward winding.
// keep has one entry per global element id.
std::vector<FaceUse> visible_faces(const FaceTable& t, std::span<const std::uint8_t> keep);

}  // namespace hc
