// The one mesh model every stage reads and writes: nodes plus typed element blocks.
// Node order inside an element is Abaqus order (same as Gmsh for linear elements);
// writers apply their own permutations. Topology is derived on demand (topology.h).
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "mesh/vec3.h"

namespace hc {

enum class ElemType : std::uint8_t { Tet4, Pyramid5, Prism6, Hex8, Tet10, Prism15, Hex20 };
inline constexpr int kNumElemTypes = 7;

// Number of nodes of one element of this type (corners plus mid-edge nodes).
int nodes_per_element(ElemType t);
// Number of corner nodes (4, 5, 6 or 8); the first nodes of every element are its corners.
int corners_per_element(ElemType t);
bool is_quadratic(ElemType t);
ElemType linear_type(ElemType t);  // Tet10 -> Tet4, ...
ElemType quadratic_type(ElemType t);  // Tet4 -> Tet10, ... (Pyramid5 has none: throws)
const char* to_string(ElemType t);  // "tet4", "pyramid5", "prism6", "hex8", "tet10", ...

// Elements of one type, node ids flattened: element i is conn[i*n .. i*n+n).
struct ElementBlock {
  ElemType type = ElemType::Tet4;
  std::vector<std::int32_t> conn;
  // Either empty (no regions) or one region/physical id per element.
  std::vector<std::int32_t> region;

  std::size_t size() const { return conn.size() / static_cast<std::size_t>(nodes_per_element(type)); }
  std::span<const std::int32_t> element(std::size_t i) const {
    const auto n = static_cast<std::size_t>(nodes_per_element(type));
    return {conn.data() + i * n, n};
  }
  std::span<std::int32_t> element(std::size_t i) {
    const auto n = static_cast<std::size_t>(nodes_per_element(type));
    return {conn.data() + i * n, n};
  }
  // Appends one element; nodes.size() must equal nodes_per_element(type).
  void add(std::span<const std::int32_t> nodes, std::int32_t region_id = -1);
  void add(std::initializer_list<std::int32_t> nodes, std::int32_t region_id = -1) {
    add(std::span<const std::int32_t>(nodes.begin(), nodes.size()), region_id);
  }
};

// An element named by its block and its index inside the block.
struct ElemRef {
  std::uint32_t block = 0;
  std::uint32_t index = 0;
  friend bool operator==(const ElemRef&, const ElemRef&) = default;
  friend auto operator<=>(const ElemRef&, const ElemRef&) = default;
};

struct Mesh {
  std::vector<Vec3> nodes;
  std::vector<ElementBlock> blocks;

  std::size_t num_elements() const;
  std::size_t num_elements(ElemType t) const;
  // The block of this type, created (empty, appended) if there is none yet.
  ElementBlock& block(ElemType t);
  // Global element id (0-based): elements numbered block after block, in block order.
  std::size_t global_id(ElemRef r) const;
  ElemRef ref(std::size_t global_id) const;
  std::span<const std::int32_t> element(ElemRef r) const { return blocks[r.block].element(r.index); }
  ElemType type(ElemRef r) const { return blocks[r.block].type; }
  bool has_regions() const;
  // Drops empty blocks; keeps order of the others.
  void remove_empty_blocks();
};

// Calls f(ElemRef, span<const int32_t> nodes, ElemType) for every element in global id order.
template <class F>
void for_each_element(const Mesh& m, F&& f) {
  for (std::uint32_t b = 0; b < m.blocks.size(); ++b) {
    const auto& blk = m.blocks[b];
    const std::size_t n = blk.size();
    for (std::uint32_t i = 0; i < n; ++i) f(ElemRef{b, i}, blk.element(i), blk.type);
  }
}

// A triangulated surface (STL and friends): merged vertices and triangles.
struct Surface {
  std::vector<Vec3> vertices;
  std::vector<std::array<std::int32_t, 3>> triangles;
  // Per triangle solid index (multi-solid ASCII STL), and the solid names; empty when single.
  std::vector<std::int32_t> solid;
  std::vector<std::string> solid_names;
};

}  // namespace hc
