#include "convert/shared_nodes.h"

#include <algorithm>

#include <tbb/parallel_for.h>

#include "util/error.h"

namespace hc::conv {

QuadKey quad_key(std::int32_t a, std::int32_t b, std::int32_t c, std::int32_t d) {
  QuadKey k{a, b, c, d};
  if (k[0] > k[1]) std::swap(k[0], k[1]);
  if (k[2] > k[3]) std::swap(k[2], k[3]);
  if (k[0] > k[2]) std::swap(k[0], k[2]);
  if (k[1] > k[3]) std::swap(k[1], k[3]);
  if (k[1] > k[2]) std::swap(k[1], k[2]);
  return k;
}

TriKey tri_key(std::int32_t a, std::int32_t b, std::int32_t c) {
  if (a > b) std::swap(a, b);
  if (b > c) std::swap(b, c);
  if (a > b) std::swap(a, b);
  return {a, b, c};
}

namespace {

std::uint32_t lead(std::uint64_t k) { return static_cast<std::uint32_t>(k >> 32); }
template <std::size_t N>
std::uint32_t lead(const std::array<std::int32_t, N>& k) { return static_cast<std::uint32_t>(k[0]); }

// Sorted unique keys grouped by their leading id: the same order a full sort gives, in linear time
// plus a sort of each (short) bucket.
template <class K>
void bucket_unique(std::vector<K>& keys, std::size_t num_ids, std::vector<K>& out, std::vector<std::uint32_t>& first) {
  first.assign(num_ids + 1, 0);
  for (const auto& k : keys) ++first[lead(k) + 1];
  for (std::size_t i = 0; i < num_ids; ++i) first[i + 1] += first[i];
  out.resize(keys.size());
  {
    std::vector<std::uint32_t> fill(first.begin(), first.end() - 1);
    for (const auto& k : keys) out[fill[lead(k)]++] = k;
  }
  keys = {};
  std::size_t w = 0;
  for (std::size_t a = 0; a < num_ids; ++a) {
    const std::size_t b = first[a], e = first[a + 1];
    first[a] = static_cast<std::uint32_t>(w);
    std::sort(out.begin() + static_cast<std::ptrdiff_t>(b), out.begin() + static_cast<std::ptrdiff_t>(e));
    for (std::size_t i = b; i < e; ++i)
      if (i == b || !(out[i] == out[i - 1])) out[w++] = out[i];
  }
  first[num_ids] = static_cast<std::uint32_t>(w);
  out.resize(w);
}

template <class K>
std::int32_t find(const std::vector<K>& keys, const std::vector<std::uint32_t>& first, const K& k, const char* what) {
  const std::uint32_t a = lead(k);
  if (a + 1 < first.size())
    for (std::uint32_t i = first[a], e = first[a + 1]; i < e; ++i)
      if (keys[i] == k) return static_cast<std::int32_t>(i);
  throw Error(ErrorKind::Internal, std::string("shared node missing: ") + what);
}

}  // namespace

void SharedNodes::build(std::vector<std::uint64_t> edges, std::vector<QuadKey> quads, std::vector<TriKey> tris,
                        std::int32_t base) {
  const auto n = static_cast<std::size_t>(base);
  bucket_unique(edges, n, edges_b_.keys, edges_b_.first);
  bucket_unique(quads, n, quads_b_.keys, quads_b_.first);
  bucket_unique(tris, n, tris_b_.keys, tris_b_.first);
  base_ = base;
}

std::int32_t SharedNodes::edge(std::int32_t a, std::int32_t b) const {
  return base_ + find(edges_b_.keys, edges_b_.first, edge_key(a, b), "edge");
}
std::int32_t SharedNodes::quad(std::int32_t a, std::int32_t b, std::int32_t c, std::int32_t d) const {
  return base_ + static_cast<std::int32_t>(edges_b_.keys.size()) +
         find(quads_b_.keys, quads_b_.first, quad_key(a, b, c, d), "quad");
}
std::int32_t SharedNodes::tri(std::int32_t a, std::int32_t b, std::int32_t c) const {
  return base_ + static_cast<std::int32_t>(edges_b_.keys.size() + quads_b_.keys.size()) +
         find(tris_b_.keys, tris_b_.first, tri_key(a, b, c), "triangle");
}

void SharedNodes::append_positions(std::vector<Vec3>& xyz) const {
  const std::size_t off = xyz.size();
  xyz.resize(off + size());
  const std::size_t ne = edges_b_.keys.size(), nq = quads_b_.keys.size();
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, size(), 4096), [&](const auto& r) {
    for (std::size_t i = r.begin(); i != r.end(); ++i) {
      Vec3 p{};
      if (i < ne) {
        const auto a = static_cast<std::size_t>(edges_b_.keys[i] >> 32), b = static_cast<std::size_t>(edges_b_.keys[i] & 0xffffffffu);
        p = (xyz[a] + xyz[b]) * 0.5;
      } else if (i < ne + nq) {
        const auto& k = quads_b_.keys[i - ne];
        p = (xyz[k[0]] + xyz[k[1]] + xyz[k[2]] + xyz[k[3]]) * 0.25;
      } else {
        const auto& k = tris_b_.keys[i - ne - nq];
        p = (xyz[k[0]] + xyz[k[1]] + xyz[k[2]]) / 3.0;
      }
      xyz[off + i] = p;
    }
  });
}

}  // namespace hc::conv
