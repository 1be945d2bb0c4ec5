#include "recombine_prism_pairs.h"

#include <algorithm>
#include <numeric>
#include <utility>

#include "mesh/geometry.h"

namespace hc {

std::size_t merge_prism_pairs(RecombineState& st, const ShapeLimits& lim, std::size_t* rejected) {
  const TetAdjacency& adj = st.adj();
  struct Pair {
    Candidate hex;
    std::int32_t p1, p2;
  };
  std::vector<Pair> pairs;
  const auto n = static_cast<std::int32_t>(st.elems().size());
  for (std::int32_t e = 0; e < n; ++e) {
    const Candidate& P = st.elems()[static_cast<std::size_t>(e)];
    if (!st.alive(e) || P.type != ElemType::Prism6) continue;
    for (int f = 2; f < 5; ++f) {
      const auto fs = static_cast<std::size_t>(f);
      const std::int32_t o = st.owner(st.outside(P.halves[2 * fs]));
      if (o <= e || o != st.owner(st.outside(P.halves[2 * fs + 1]))) continue;
      const Candidate& Q = st.elems()[static_cast<std::size_t>(o)];
      if (Q.type != ElemType::Prism6) continue;
      // Shared quad (a, b, b', a') with a, b on P's first cap; c, c' the nodes of P off it.
      const std::int32_t a = P.face_node(f, 0), b = P.face_node(f, 1), bt = P.face_node(f, 2), at = P.face_node(f, 3);
      std::int32_t c = -1, ct = -1;
      for (int i = 0; i < 3; ++i)
        if (P.v[static_cast<std::size_t>(i)] != a && P.v[static_cast<std::size_t>(i)] != b) {
          c = P.v[static_cast<std::size_t>(i)];
          ct = P.v[static_cast<std::size_t>(i) + 3];
        }
      // Q's node next to a, b on the cap holding them, and next to a', b' on the other.
      std::int32_t xq = -1, yq = -1;
      for (int cap = 0; cap < 2; ++cap) {
        const std::int32_t* cv = Q.v.data() + 3 * cap;
        const bool has_ab = std::count(cv, cv + 3, a) && std::count(cv, cv + 3, b);
        const bool has_abt = std::count(cv, cv + 3, at) && std::count(cv, cv + 3, bt);
        for (int i = 0; i < 3; ++i) {
          if (has_ab && cv[i] != a && cv[i] != b) xq = cv[i];
          if (has_abt && cv[i] != at && cv[i] != bt) yq = cv[i];
        }
      }
      if (xq < 0 || yq < 0) continue;
      Pair pr;
      pr.p1 = e;
      pr.p2 = o;
      Candidate& h = pr.hex;
      h.type = ElemType::Hex8;
      h.v = {c, a, xq, b, ct, at, yq, bt};
      if (corner_jacobian(ElemType::Hex8, h.v, adj.xyz, 0) <= 0) h.v = {c, b, xq, a, ct, bt, yq, at};
      h.ntets = static_cast<std::uint8_t>(P.ntets + Q.ntets);
      std::copy(P.tets.begin(), P.tets.begin() + P.ntets, h.tets.begin());
      std::copy(Q.tets.begin(), Q.tets.begin() + Q.ntets, h.tets.begin() + P.ntets);
      if (bind_candidate(h, adj, lim)) pairs.push_back(std::move(pr));
    }
  }
  std::stable_sort(pairs.begin(), pairs.end(), [](const Pair& x, const Pair& y) { return x.hex.quality > y.hex.quality; });
  std::size_t made = 0;
  for (const Pair& pr : pairs) {
    if (!st.alive(pr.p1) || !st.alive(pr.p2)) continue;
    st.kill(pr.p1);
    st.kill(pr.p2);
    if (st.compatible(pr.hex)) {
      st.accept(pr.hex);
      ++made;
    } else {
      st.revive(pr.p1);
      st.revive(pr.p2);
      if (rejected) ++*rejected;
    }
  }
  return made;
}

}  // namespace hc
