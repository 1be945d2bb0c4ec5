#include "convert/shared_nodes.h"

#include <algorithm>

#include <tbb/parallel_for.h>
#include <tbb/parallel_sort.h>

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

template <class T>
static void sort_unique(std::vector<T>& v) {
  tbb::parallel_sort(v.begin(), v.end());
  v.erase(std::unique(v.begin(), v.end()), v.end());
}

namespace {
std::uint64_t mix(std::uint64_t h) {
  h ^= h >> 33;
  h *= 0xff51afd7ed558ccdULL;
  h ^= h >> 33;
  h *= 0xc4ceb9fe1a85ec53ULL;
  return h ^ (h >> 33);
}
std::uint64_t hash_of(std::uint64_t k) { return mix(k); }
std::uint64_t hash_of(const QuadKey& k) {
  return mix((std::uint64_t(std::uint32_t(k[0])) << 32 | std::uint32_t(k[1])) ^
             mix(std::uint64_t(std::uint32_t(k[2])) << 32 | std::uint32_t(k[3])));
}
std::uint64_t hash_of(const TriKey& k) {
  return mix((std::uint64_t(std::uint32_t(k[0])) << 32 | std::uint32_t(k[1])) ^ mix(std::uint32_t(k[2])));
}

template <class K, class T>
void fill_table(const std::vector<K>& keys, T& t) {
  std::size_t cap = 16;
  while (cap < 2 * keys.size()) cap *= 2;
  t.slots.assign(cap, 0);
  t.mask = cap - 1;
  for (std::size_t i = 0; i < keys.size(); ++i) {
    std::uint64_t h = hash_of(keys[i]) & t.mask;
    while (t.slots[h]) h = (h + 1) & t.mask;
    t.slots[h] = static_cast<std::uint32_t>(i + 1);
  }
}

template <class K, class T>
std::int32_t find(const std::vector<K>& keys, const T& t, const K& k, const char* what) {
  for (std::uint64_t h = hash_of(k) & t.mask;; h = (h + 1) & t.mask) {
    const std::uint32_t s = t.slots[h];
    if (s == 0) throw Error(ErrorKind::Internal, std::string("shared node missing: ") + what);
    if (keys[s - 1] == k) return static_cast<std::int32_t>(s - 1);
  }
}
}  // namespace

void SharedNodes::build(std::vector<std::uint64_t> edges, std::vector<QuadKey> quads, std::vector<TriKey> tris,
                        std::int32_t base) {
  sort_unique(edges);
  sort_unique(quads);
  sort_unique(tris);
  edges_ = std::move(edges);
  quads_ = std::move(quads);
  tris_ = std::move(tris);
  base_ = base;
  fill_table(edges_, edge_table_);
  fill_table(quads_, quad_table_);
  fill_table(tris_, tri_table_);
}


std::int32_t SharedNodes::edge(std::int32_t a, std::int32_t b) const {
  return base_ + find(edges_, edge_table_, edge_key(a, b), "edge");
}
std::int32_t SharedNodes::quad(std::int32_t a, std::int32_t b, std::int32_t c, std::int32_t d) const {
  return base_ + static_cast<std::int32_t>(edges_.size()) + find(quads_, quad_table_, quad_key(a, b, c, d), "quad");
}
std::int32_t SharedNodes::tri(std::int32_t a, std::int32_t b, std::int32_t c) const {
  return base_ + static_cast<std::int32_t>(edges_.size() + quads_.size()) + find(tris_, tri_table_, tri_key(a, b, c), "triangle");
}

void SharedNodes::append_positions(std::vector<Vec3>& xyz) const {
  const std::size_t off = xyz.size();
  xyz.resize(off + size());
  const std::size_t ne = edges_.size(), nq = quads_.size();
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, size(), 4096), [&](const auto& r) {
    for (std::size_t i = r.begin(); i != r.end(); ++i) {
      Vec3 p{};
      if (i < ne) {
        const auto a = static_cast<std::size_t>(edges_[i] >> 32), b = static_cast<std::size_t>(edges_[i] & 0xffffffffu);
        p = (xyz[a] + xyz[b]) * 0.5;
      } else if (i < ne + nq) {
        const auto& k = quads_[i - ne];
        p = (xyz[k[0]] + xyz[k[1]] + xyz[k[2]] + xyz[k[3]]) * 0.25;
      } else {
        const auto& k = tris_[i - ne - nq];
        p = (xyz[k[0]] + xyz[k[1]] + xyz[k[2]]) / 3.0;
      }
      xyz[off + i] = p;
    }
  });
}

}  // namespace hc::conv
