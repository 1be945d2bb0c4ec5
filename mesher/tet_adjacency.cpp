#include "tet_adjacency.h"

#include <algorithm>
#include <numeric>

#include <fmt/format.h>

#include "flat_hash.h"
#include "mesh/geometry.h"
#include "util/error.h"

namespace hc {

namespace {
Location at_element(std::int64_t e) {
  Location l;
  l.element = e;
  return l;
}
}  // namespace

TetAdjacency build_tet_adjacency(const Mesh& m) {
  TetAdjacency a;
  a.xyz = m.nodes;
  for (const auto& b : m.blocks) {
    if (b.size() == 0) continue;
    if (b.type != ElemType::Tet4)
      throw Error(ErrorKind::BadInput, fmt::format("recombination needs a tet4 mesh, got a {} block", to_string(b.type)),
                  {}, "pass the tetrahedral mesh before recombination");
    for (std::size_t i = 0; i < b.size(); ++i) {
      const auto e = b.element(i);
      a.tets.push_back({e[0], e[1], e[2], e[3]});
      if (m.has_regions()) a.region.push_back(b.region.empty() ? 0 : b.region[i]);
    }
  }
  const auto nn = static_cast<std::int32_t>(m.nodes.size());
  const std::size_t nt = a.tets.size();
  a.volume.resize(nt);
  for (std::size_t t = 0; t < nt; ++t) {
    const auto& v = a.tets[t];
    for (std::int32_t n : v)
      if (n < 0 || n >= nn)
        throw Error(ErrorKind::BadInput, fmt::format("tet uses node {} of {}", n, nn),
                    at_element(static_cast<std::int64_t>(t)));
    a.volume[t] = tet_volume(m.nodes[v[0]], m.nodes[v[1]], m.nodes[v[2]], m.nodes[v[3]]);
    if (!(a.volume[t] > 0))
      throw Error(ErrorKind::BadInput, "tet is inverted or flat", at_element(static_cast<std::int64_t>(t)),
                  "recombination needs positively oriented tets");
  }

  // Faces: sort (key, tet*4+local) and pair equal keys.
  struct FaceEntry {
    PackedKey key;
    std::int32_t code;
  };
  std::vector<FaceEntry> faces(nt * 4);
  for (std::size_t t = 0; t < nt; ++t)
    for (int i = 0; i < 4; ++i) {
      std::array<std::int32_t, 3> f;
      int k = 0;
      for (int j = 0; j < 4; ++j)
        if (j != i) f[static_cast<std::size_t>(k++)] = a.tets[t][static_cast<std::size_t>(j)];
      faces[t * 4 + static_cast<std::size_t>(i)] = {pack_key(sorted_key<3>(f.begin())), static_cast<std::int32_t>(t * 4 + i)};
    }
  std::sort(faces.begin(), faces.end(),
            [](const FaceEntry& x, const FaceEntry& y) { return x.key != y.key ? x.key < y.key : x.code < y.code; });
  a.nbr.assign(nt, {-1, -1, -1, -1});
  for (std::size_t i = 0; i < faces.size();) {
    std::size_t j = i + 1;
    while (j < faces.size() && faces[j].key == faces[i].key) ++j;
    if (j - i > 2)
      throw Error(ErrorKind::BadInput, "a triangle is shared by more than two tets",
                  at_element(faces[i].code / 4), "the tet mesh must be manifold");
    const auto& tv = a.tets[static_cast<std::size_t>(faces[i].code / 4)];
    std::array<std::int32_t, 3> f;
    int k = 0;
    for (int l = 0; l < 4; ++l)
      if (l != faces[i].code % 4) f[static_cast<std::size_t>(k++)] = tv[static_cast<std::size_t>(l)];
    a.tri_nodes.push_back(sorted_key<3>(f.begin()));
    if (j - i == 2) {
      const std::int32_t t0 = faces[i].code / 4, t1 = faces[i + 1].code / 4;
      a.nbr[static_cast<std::size_t>(t0)][static_cast<std::size_t>(faces[i].code % 4)] = t1;
      a.nbr[static_cast<std::size_t>(t1)][static_cast<std::size_t>(faces[i + 1].code % 4)] = t0;
      a.tri_tets.push_back({t0, t1});
    } else {
      a.tri_tets.push_back({faces[i].code / 4, -1});
    }
    i = j;
  }

  // Node -> tets (CSR).
  a.node_begin.assign(static_cast<std::size_t>(nn) + 1, 0);
  for (const auto& v : a.tets)
    for (std::int32_t n : v) ++a.node_begin[static_cast<std::size_t>(n) + 1];
  std::partial_sum(a.node_begin.begin(), a.node_begin.end(), a.node_begin.begin());
  a.node_tets.resize(nt * 4);
  std::vector<std::int32_t> fill(a.node_begin.begin(), a.node_begin.end() - 1);
  for (std::size_t t = 0; t < nt; ++t)
    for (std::int32_t n : a.tets[t]) a.node_tets[static_cast<std::size_t>(fill[static_cast<std::size_t>(n)]++)] = static_cast<std::int32_t>(t);
  return a;
}

}  // namespace hc
