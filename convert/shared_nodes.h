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
  // Keys may repeat; every id is below `base` (the corner nodes). Ids: edges first (from `base`),
  // then quads, then triangles, each in sorted key order.
  void build(std::vector<std::uint64_t> edges, std::vector<QuadKey> quads, std::vector<TriKey> tris,
             std::int32_t base);
  std::int32_t edge(std::int32_t a, std::int32_t b) const;
  std::int32_t quad(std::int32_t a, std::int32_t b, std::int32_t c, std::int32_t d) const;
  std::int32_t tri(std::int32_t a, std::int32_t b, std::int32_t c) const;
  std::size_t size() const { return edges_b_.keys.size() + quads_b_.keys.size() + tris_b_.keys.size(); }
  // Appends the position of every shared node (midpoint / mean of its corners) to xyz, whose first
  // `base` entries are the corner nodes.
  void append_positions(std::vector<Vec3>& xyz) const;

 private:
  // Keys bucketed by their smallest corner id (a counting sort, then a tiny sort per bucket):
  // the keys of corner a are [first[a], first[a+1]), and a lookup scans that short run.
  template <class K>
  struct Buckets {
    std::vector<K> keys;
    std::vector<std::uint32_t> first;
  };
  Buckets<std::uint64_t> edges_b_;
  Buckets<QuadKey> quads_b_;
  Buckets<TriKey> tris_b_;
  std::int32_t base_ = 0;
};

}  // namespace hc::conv
