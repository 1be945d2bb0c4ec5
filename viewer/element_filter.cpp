#include "element_filter.h"

#include <algorithm>
#include <limits>

namespace hc {

std::vector<std::uint8_t> kept_elements(const Mesh& m, std::span<const double> quality, const ElementFilter& f) {
  std::vector<std::uint8_t> keep(m.num_elements(), 1);
  std::size_t gid = 0;
  for (const auto& blk : m.blocks) {
    const int nc = corners_per_element(blk.type);
    const std::size_t n = blk.size();
    for (std::size_t i = 0; i < n; ++i, ++gid) {
      if (f.below_quality && !(quality[gid] < *f.below_quality)) {
        keep[gid] = 0;
        continue;
      }
      if (f.clip) {
        const auto nodes = blk.element(i);
        bool beyond = true;
        for (int c = 0; c < nc && beyond; ++c) beyond = dot(f.clip->normal, m.nodes[nodes[c]]) > f.clip->offset;
        if (beyond) keep[gid] = 0;
      }
    }
  }
  return keep;
}

std::pair<double, double> extent_along(const Mesh& m, const Vec3& normal) {
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  for (const auto& blk : m.blocks)
    for (std::int32_t v : blk.conn) {
      const double s = dot(normal, m.nodes[v]);
      lo = std::min(lo, s);
      hi = std::max(hi, s);
    }
  if (lo > hi) lo = hi = 0;
  return {lo, hi};
}

}  // namespace hc
