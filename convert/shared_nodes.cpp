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

// Each bucket sorted and made unique, then the buckets closed up: the keys end in the order a
// full sort gives.
template <class K>
void sort_buckets(std::vector<K>& keys, std::vector<std::uint32_t>& first) {
  const std::size_t n = first.size() - 1;
  std::size_t w = 0;
  for (std::size_t a = 0; a < n; ++a) {
    const std::size_t b = first[a], e = first[a + 1];
    first[a] = static_cast<std::uint32_t>(w);
    std::sort(keys.begin() + static_cast<std::ptrdiff_t>(b), keys.begin() + static_cast<std::ptrdiff_t>(e));
    for (std::size_t i = b; i < e; ++i)
      if (i == b || !(keys[i] == keys[i - 1])) keys[w++] = keys[i];
  }
  first[n] = static_cast<std::uint32_t>(w);
  keys.resize(w);
}

template <class K>
std::int32_t find(const std::vector<K>& keys, const std::vector<std::uint32_t>& first, const K& k, const char* what) {
  const std::uint32_t a = lead(k);
  if (a + 1 < first.size())
    for (std::uint32_t i = first[a], e = first[a + 1]; i < e; ++i)
      if (keys[i] == k) return static_cast<std::int32_t>(i);
  throw Error(ErrorKind::Internal, std::string("shared node missing: ") + what);
}

template <class S, class B>
void prefix(S& side, B& b) {
  for (std::size_t i = 0; i + 1 < b.first.size(); ++i) b.first[i + 1] += b.first[i];
  b.keys.resize(b.first.back());
  side.fill.assign(b.first.begin(), b.first.end() - 1);
}

}  // namespace

void SharedNodes::start(std::int32_t base, Sink& s) {
  base_ = base;
  const auto n = static_cast<std::size_t>(base) + 1;
  edges_b_.first.assign(n, 0);
  quads_b_.first.assign(n, 0);
  tris_b_.first.assign(n, 0);
  s.edges_ = {&edges_b_.first, {}, &edges_b_.keys};
  s.quads_ = {&quads_b_.first, {}, &quads_b_.keys};
  s.tris_ = {&tris_b_.first, {}, &tris_b_.keys};
}

void SharedNodes::fill(Sink& s) {
  prefix(s.edges_, edges_b_);
  prefix(s.quads_, quads_b_);
  prefix(s.tris_, tris_b_);
  s.counting_ = false;
}

void SharedNodes::finish() {
  sort_buckets(edges_b_.keys, edges_b_.first);
  sort_buckets(quads_b_.keys, quads_b_.first);
  sort_buckets(tris_b_.keys, tris_b_.first);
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
