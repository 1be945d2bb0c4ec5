// The nodes that neighbouring cells must share: edge midpoints and face points, each keyed by its
// sorted corner ids and numbered once, so that neighbours conform by construction (no coordinate
// based merging). Ids follow the sorted key order, so they do not depend on the thread count.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "mesh/vec3.h"

namespace hc::conv {

using QuadKey = std::array<std::int32_t, 4>;
using TriKey = std::array<std::int32_t, 3>;

inline std::uint64_t edge_key(std::int32_t a, std::int32_t b) {
  if (a > b) std::swap(a, b);
  return (static_cast<std::uint64_t>(static_cast<std::uint32_t>(a)) << 32) | static_cast<std::uint32_t>(b);
}
QuadKey quad_key(std::int32_t a, std::int32_t b, std::int32_t c, std::int32_t d);
TriKey tri_key(std::int32_t a, std::int32_t b, std::int32_t c);

class SharedNodes {
 public:
  // Keys may repeat. Ids: edges first (from `base`), then quads, then triangles.
  void build(std::vector<std::uint64_t> edges, std::vector<QuadKey> quads, std::vector<TriKey> tris,
             std::int32_t base);
  std::int32_t edge(std::int32_t a, std::int32_t b) const;
  std::int32_t quad(std::int32_t a, std::int32_t b, std::int32_t c, std::int32_t d) const;
  std::int32_t tri(std::int32_t a, std::int32_t b, std::int32_t c) const;
  std::size_t size() const { return edges_.size() + quads_.size() + tris_.size(); }
  // Appends the position of every shared node (midpoint / mean of its corners) to xyz, whose first
  // `base` entries are the corner nodes.
  void append_positions(std::vector<Vec3>& xyz) const;

 private:
  // Open-addressing tables over the sorted keys (slot = key index + 1, 0 = empty): a lookup is a
  // hash and a probe or two instead of a binary search.
  struct Table {
    std::vector<std::uint32_t> slots;
    std::uint64_t mask = 0;
  };
  std::vector<std::uint64_t> edges_;
  std::vector<QuadKey> quads_;
  std::vector<TriKey> tris_;
  Table edge_table_, quad_table_, tri_table_;
  std::int32_t base_ = 0;
};

}  // namespace hc::conv
