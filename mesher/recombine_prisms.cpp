#include "recombine_prisms.h"

#include <algorithm>

#include "mesh/geometry.h"

namespace hc {

std::vector<Candidate> find_prism_candidates(const TetAdjacency& adj, const ShapeLimits& lim,
                                             const std::vector<char>& usable) {
  std::vector<Candidate> out;
  const auto ok = [&](std::int32_t t) { return t >= 0 && (usable.empty() || usable[static_cast<std::size_t>(t)]); };
  for (std::size_t t = 0; t < adj.tets.size(); ++t) {
    if (!ok(static_cast<std::int32_t>(t))) continue;
    const auto& tv = adj.tets[t];
    for (int i = 0; i < 4; ++i)
      for (int j = i + 1; j < 4; ++j) {
        const std::int32_t t1 = adj.nbr[t][static_cast<std::size_t>(i)], t2 = adj.nbr[t][static_cast<std::size_t>(j)];
        if (!ok(t1) || !ok(t2) || t1 == t2) continue;
        // The node each neighbour adds: t1 is across the face without tv[i], t2 without tv[j].
        auto added = [&](std::int32_t o) {
          for (std::int32_t n : adj.tets[static_cast<std::size_t>(o)])
            if (adj.local_of(static_cast<std::int32_t>(t), n) < 0) return n;
          return -1;
        };
        const std::int32_t o1 = added(t1), o2 = added(t2);
        if (o1 == o2) continue;
        // In a prism the middle tet has two nodes on each cap. t1 (sharing the face without a) and
        // t2 (without b) hold one whole cap each, so a and b lie on different caps and the two
        // remaining nodes p, q split between them: caps (b, p, o1) and (a, q, o2), in either
        // assignment of p and q, with the lateral matching found by trying all six.
        std::int32_t pq[2];
        int k = 0;
        for (int l = 0; l < 4; ++l)
          if (l != i && l != j) pq[k++] = tv[static_cast<std::size_t>(l)];
        const std::int32_t a = tv[static_cast<std::size_t>(i)], b = tv[static_cast<std::size_t>(j)];
        for (int s = 0; s < 2; ++s) {
          const std::int32_t p = pq[s], q = pq[1 - s];
          const std::int32_t capA[3] = {b, p, o1}, capB[3] = {a, q, o2};
          for (int r = 0; r < 6; ++r) {
            static constexpr int perm[6][3] = {{0, 1, 2}, {0, 2, 1}, {1, 0, 2}, {1, 2, 0}, {2, 0, 1}, {2, 1, 0}};
            Candidate c;
            c.type = ElemType::Prism6;
            c.v = {capA[0], capA[1], capA[2], capB[perm[r][0]], capB[perm[r][1]], capB[perm[r][2]], -1, -1};
            if (corner_jacobian(ElemType::Prism6, std::span<const std::int32_t>(c.v.data(), 6), adj.xyz, 0) <= 0) {
              std::swap(c.v[1], c.v[2]);
              std::swap(c.v[4], c.v[5]);
            }
            c.tets[0] = static_cast<std::int32_t>(t);
            c.tets[1] = t1;
            c.tets[2] = t2;
            c.ntets = 3;
            if (bind_candidate(c, adj, lim)) {
              out.push_back(c);
              r = 6;
              s = 2;
            }
          }
        }
      }
  }
  return out;
}

}  // namespace hc
