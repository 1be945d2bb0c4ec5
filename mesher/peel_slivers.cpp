#include "mesher/peel_slivers.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <map>
#include <numbers>
#include <unordered_map>
#include <vector>

#include "mesh/element_tables.h"
#include "mesh/geometry.h"
#include "mesh/topology.h"

namespace hc {

namespace {
FaceKey triangle_key(std::int32_t a, std::int32_t b, std::int32_t c) {
  ElementFace f;
  f.size = 3;
  f.nodes = {a, b, c, -1};
  return face_key(f);
}
}  // namespace

void peel_boundary_slivers(Mesh& m, double max_sj, double max_normal_turn_deg, PeelReport* report) {
  PeelReport r;
  // The candidates: tets below max_sj, in element order (the order they are tried in).
  std::vector<ElemRef> candidates;
  std::vector<char> candidate_node(m.nodes.size(), 0);
  for (std::uint32_t b = 0; b < m.blocks.size(); ++b) {
    if (m.blocks[b].type != ElemType::Tet4) continue;
    for (std::uint32_t i = 0; i < m.blocks[b].size(); ++i)
      if (min_scaled_jacobian(ElemType::Tet4, m.blocks[b].element(i), m.nodes) < max_sj) {
        candidates.push_back({b, i});
        for (const std::int32_t v : m.blocks[b].element(i)) candidate_node[static_cast<std::size_t>(v)] = 1;
      }
  }
  if (candidates.empty()) {
    if (report) *report = r;
    return;
  }
  // Every element with a candidate's node holds every face, edge and node use the checks below
  // read (each of those faces, edges and nodes has a candidate's node), so the uses are counted
  // over those elements only.
  std::vector<ElemRef> near;
  for_each_element(m, [&](ElemRef e, std::span<const std::int32_t> v, ElemType) {
    if (std::any_of(v.begin(), v.end(), [&](std::int32_t u) { return candidate_node[static_cast<std::size_t>(u)]; })) near.push_back(e);
  });
  const auto faces_of_element = [&](ElemRef e, auto&& f) {
    const auto n = static_cast<std::uint8_t>(element_table(m.type(e)).faces.size());
    for (std::uint8_t l = 0; l < n; ++l) f(element_face(m, e, l));
  };
  std::map<FaceKey, int> face_uses;  // elements using each face
  std::unordered_map<std::int32_t, int> node_uses;
  for (const ElemRef e : near) {
    faces_of_element(e, [&](const ElementFace& f) { ++face_uses[face_key(f)]; });
    for (const std::int32_t u : m.element(e))
      if (candidate_node[static_cast<std::size_t>(u)]) ++node_uses[u];
  }
  std::unordered_map<std::uint64_t, int> boundary_edge_uses;  // boundary faces on each edge
  for (const ElemRef e : near)
    faces_of_element(e, [&](const ElementFace& f) {
      if (face_uses[face_key(f)] == 1)
        for (int k = 0; k < f.size; ++k) ++boundary_edge_uses[edge_key(f.nodes[static_cast<std::size_t>(k)], f.nodes[static_cast<std::size_t>((k + 1) % f.size)])];
    });
  const auto tet = [&](ElemRef e) { return m.blocks[e.block].element(e.index); };
  const auto faces_of = [&](ElemRef e) {
    const auto v = tet(e);
    return std::array<FaceKey, 4>{triangle_key(v[1], v[2], v[3]), triangle_key(v[0], v[2], v[3]), triangle_key(v[0], v[1], v[3]),
                                  triangle_key(v[0], v[1], v[2])};  // face k is opposite node k
  };

  // The tet's faces wound outwards (it is positively oriented): the boundary faces' normals are
  // the surface's, and the inner faces' reversed would be the new surface's. Only a sliver flat
  // on a smooth piece of surface swaps them without a fold. A cap (one node inside the triangle
  // of the others) would put two faces on the surface folded onto each other, which no later
  // stage undoes. The old faces count by area: a needle triangle's normal means nothing.
  const double min_cos = std::cos(max_normal_turn_deg * std::numbers::pi / 180);
  // outer, inner: the tet's boundary and inner faces, by the node each is opposite.
  const auto swap_keeps_surface_direction = [&](ElemRef e, const std::vector<int>& outer, const std::vector<int>& inner) {
    const auto v = tet(e);
    const auto p = [&](int k) { return m.nodes[static_cast<std::size_t>(v[static_cast<std::size_t>(k)])]; };
    constexpr int kWound[4][3] = {{1, 2, 3}, {0, 3, 2}, {0, 1, 3}, {0, 2, 1}};  // face k is opposite node k
    const auto area = [&](int k) {
      const auto& w = kWound[k];
      return cross(p(w[1]) - p(w[0]), p(w[2]) - p(w[0]));
    };
    const Vec3 gone = normalized(area(outer[0]) + area(outer[1]));
    const Vec3 come0 = -normalized(area(inner[0])), come1 = -normalized(area(inner[1]));
    return dot(come0, come1) >= min_cos && dot(come0, gone) >= min_cos && dot(come1, gone) >= min_cos;
  };
  std::vector<char> removed(candidates.size(), 0);
  for (bool again = true; again;) {
    again = false;
    for (std::size_t c = 0; c < candidates.size(); ++c) {
      if (removed[c]) continue;
      const ElemRef e = candidates[c];
      const auto v = tet(e);
      const auto fs = faces_of(e);
      std::vector<int> outer, inner;
      for (int k = 0; k < 4; ++k) (face_uses[fs[static_cast<std::size_t>(k)]] == 1 ? outer : inner).push_back(k);
      if (outer.size() != 2) continue;
      // The two boundary faces are opposite nodes outer[0], outer[1]; the inner faces share the
      // edge between those two nodes, which must not be on the boundary already.
      const std::int32_t a = v[static_cast<std::size_t>(outer[0])], b = v[static_cast<std::size_t>(outer[1])];
      if (boundary_edge_uses[edge_key(a, b)] > 0) continue;
      if (!swap_keeps_surface_direction(e, outer, inner)) continue;
      bool last_use = false;
      for (auto n : v) last_use = last_use || node_uses[n] == 1;
      if (last_use) continue;
      removed[c] = 1;
      again = true;
      ++r.peeled;
      r.volume_removed += tet_volume(m.nodes[static_cast<std::size_t>(v[0])], m.nodes[static_cast<std::size_t>(v[1])],
                                     m.nodes[static_cast<std::size_t>(v[2])], m.nodes[static_cast<std::size_t>(v[3])]);
      for (auto n : v) --node_uses[n];
      for (const FaceKey& f : fs) {
        const int before = face_uses[f]--;
        const int d = before == 1 ? -1 : +1;  // a boundary face goes, an inner face becomes boundary
        for (int k = 0; k < 3; ++k)
          boundary_edge_uses[edge_key(f[static_cast<std::size_t>(k)], f[static_cast<std::size_t>((k + 1) % 3)])] += d;
      }
    }
  }
  if (r.peeled) {
    // Compacts each tet block (and its regions) without the removed tets.
    std::vector<std::vector<char>> gone(m.blocks.size());
    for (std::size_t c = 0; c < candidates.size(); ++c)
      if (removed[c]) {
        auto& g = gone[candidates[c].block];
        g.resize(m.blocks[candidates[c].block].size(), 0);
        g[candidates[c].index] = 1;
      }
    for (std::size_t b = 0; b < m.blocks.size(); ++b) {
      if (gone[b].empty()) continue;
      ElementBlock& blk = m.blocks[b];
      std::vector<std::int32_t> conn, region;
      conn.reserve(blk.conn.size());
      for (std::size_t t = 0; t < blk.size(); ++t) {
        if (gone[b][t]) continue;
        conn.insert(conn.end(), blk.element(t).begin(), blk.element(t).end());
        if (!blk.region.empty()) region.push_back(blk.region[t]);
      }
      blk.conn = std::move(conn);
      if (!blk.region.empty()) blk.region = std::move(region);
    }
  }
  if (report) *report = r;
}

}  // namespace hc
