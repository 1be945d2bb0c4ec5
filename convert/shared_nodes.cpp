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

void SharedNodes::build(std::vector<std::uint64_t> edges, std::vector<QuadKey> quads, std::vector<TriKey> tris,
                        std::int32_t base) {
  sort_unique(edges);
  sort_unique(quads);
  sort_unique(tris);
  edges_ = std::move(edges);
  quads_ = std::move(quads);
  tris_ = std::move(tris);
  base_ = base;
}

template <class V, class K>
static std::int32_t find(const V& v, const K& k, const char* what) {
  const auto it = std::lower_bound(v.begin(), v.end(), k);
  if (it == v.end() || *it != k) throw Error(ErrorKind::Internal, std::string("shared node missing: ") + what);
  return static_cast<std::int32_t>(it - v.begin());
}

std::int32_t SharedNodes::edge(std::int32_t a, std::int32_t b) const {
  return base_ + find(edges_, edge_key(a, b), "edge");
}
std::int32_t SharedNodes::quad(std::int32_t a, std::int32_t b, std::int32_t c, std::int32_t d) const {
  return base_ + static_cast<std::int32_t>(edges_.size()) + find(quads_, quad_key(a, b, c, d), "quad");
}
std::int32_t SharedNodes::tri(std::int32_t a, std::int32_t b, std::int32_t c) const {
  return base_ + static_cast<std::int32_t>(edges_.size() + quads_.size()) + find(tris_, tri_key(a, b, c), "triangle");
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
