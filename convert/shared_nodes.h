// The nodes that neighbouring cells must share: edge midpoints and face points, each keyed by its
// sorted corner ids and numbered once, so that neighbours conform by construction (no coordinate
// based merging). Ids follow the sorted key order, so they do not depend on the thread count.
#pragma once

#include <array>
#include <algorithm>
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
  // Receives the keys, possibly repeated, whose ids are all below `base` (the corner nodes).
  class Sink {
   public:
    void edge(std::int32_t a, std::int32_t b) { put(edges_, edge_key(a, b), static_cast<std::uint32_t>(std::min(a, b))); }
    void quad(std::int32_t a, std::int32_t b, std::int32_t c, std::int32_t d) {
      const QuadKey k = quad_key(a, b, c, d);
      put(quads_, k, static_cast<std::uint32_t>(k[0]));
    }
    void tri(std::int32_t a, std::int32_t b, std::int32_t c) {
      const TriKey k = tri_key(a, b, c);
      put(tris_, k, static_cast<std::uint32_t>(k[0]));
    }

   private:
    friend class SharedNodes;
    template <class K>
    struct Side {
      std::vector<std::uint32_t>* first;
      std::vector<std::uint32_t> fill;
      std::vector<K>* keys;
    };
    template <class K>
    void put(Side<K>& s, const K& k, std::uint32_t lead) {
      if (counting_) ++(*s.first)[lead + 1];
      else (*s.keys)[s.fill[lead]++] = k;
    }
    bool counting_ = true;
    Side<std::uint64_t> edges_;
    Side<QuadKey> quads_;
    Side<TriKey> tris_;
  };
  // Calls gen(sink) twice (a counting pass, then a filling pass); the keys must be the same both
  // times. Ids: edges first (from `base`), then quads, then triangles, each in sorted key order.
  template <class Gen>
  void build(std::int32_t base, Gen&& gen) {
    Sink s;
    start(base, s);
    gen(s);
    fill(s);
    gen(s);
    finish();
  }
  std::int32_t edge(std::int32_t a, std::int32_t b) const;
  std::int32_t quad(std::int32_t a, std::int32_t b, std::int32_t c, std::int32_t d) const;
  std::int32_t tri(std::int32_t a, std::int32_t b, std::int32_t c) const;
  std::size_t size() const { return edges_b_.keys.size() + quads_b_.keys.size() + tris_b_.keys.size(); }
  // Appends the position of every shared node (midpoint / mean of its corners) to xyz, whose first
  // `base` entries are the corner nodes.
  void append_positions(std::vector<Vec3>& xyz) const;

 private:
  void start(std::int32_t base, Sink& s);
  void fill(Sink& s);
  void finish();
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
