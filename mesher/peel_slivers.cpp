#include "mesher/peel_slivers.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>
#include <map>
#include <vector>

#include "mesh/geometry.h"
#include "mesh/topology.h"

namespace hc {

namespace {
using Face = std::array<std::int32_t, 3>;
Face sorted(std::int32_t a, std::int32_t b, std::int32_t c) {
  Face f{a, b, c};
  std::sort(f.begin(), f.end());
  return f;
}
}  // namespace

void peel_boundary_slivers(Mesh& m, double max_sj, double max_normal_turn_deg, PeelReport* report) {
  PeelReport r;
  if (m.blocks.size() != 1 || m.blocks[0].type != ElemType::Tet4) {
    if (report) *report = r;
    return;
  }
  ElementBlock& blk = m.blocks[0];
  const std::size_t nt = blk.size();
  const auto tet = [&](std::size_t t) { return blk.element(t); };
  std::map<Face, int> face_uses;  // tets using each face
  std::vector<int> node_uses(m.nodes.size(), 0);
  const auto faces_of = [&](std::size_t t) {
    const auto v = tet(t);
    return std::array<Face, 4>{sorted(v[1], v[2], v[3]), sorted(v[0], v[2], v[3]), sorted(v[0], v[1], v[3]),
                               sorted(v[0], v[1], v[2])};  // face k is opposite node k
  };
  for (std::size_t t = 0; t < nt; ++t) {
    for (const Face& f : faces_of(t)) ++face_uses[f];
    for (auto n : tet(t)) ++node_uses[static_cast<std::size_t>(n)];
  }
  std::map<std::uint64_t, int> boundary_edge_uses;  // boundary faces on each edge
  for (const auto& [f, n] : face_uses)
    if (n == 1)
      for (int k = 0; k < 3; ++k) ++boundary_edge_uses[edge_key(f[static_cast<std::size_t>(k)], f[static_cast<std::size_t>((k + 1) % 3)])];

  // The tet's faces wound outwards (it is positively oriented): the boundary faces' normals are
  // the surface's, and the inner faces' reversed would be the new surface's. Only a sliver flat
  // on a smooth piece of surface swaps them without a fold. A cap (one node inside the triangle
  // of the others) would put two faces on the surface folded onto each other, which no later
  // stage undoes. The old faces count by area: a needle triangle's normal means nothing.
  const double min_cos = std::cos(max_normal_turn_deg * std::numbers::pi / 180);
  // outer, inner: the tet's boundary and inner faces, by the node each is opposite.
  const auto swap_keeps_surface_direction = [&](std::size_t t, const std::vector<int>& outer, const std::vector<int>& inner) {
    const auto v = tet(t);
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
  std::vector<char> removed(nt, 0);
  for (bool again = true; again;) {
    again = false;
    for (std::size_t t = 0; t < nt; ++t) {
      if (removed[t]) continue;
      const auto v = tet(t);
      if (min_scaled_jacobian(ElemType::Tet4, v, m.nodes) >= max_sj) continue;
      const auto fs = faces_of(t);
      std::vector<int> outer, inner;
      for (int k = 0; k < 4; ++k) (face_uses[fs[static_cast<std::size_t>(k)]] == 1 ? outer : inner).push_back(k);
      if (outer.size() != 2) continue;
      // The two boundary faces are opposite nodes outer[0], outer[1]; the inner faces share the
      // edge between those two nodes, which must not be on the boundary already.
      const std::int32_t a = v[static_cast<std::size_t>(outer[0])], b = v[static_cast<std::size_t>(outer[1])];
      if (boundary_edge_uses[edge_key(a, b)] > 0) continue;
      if (!swap_keeps_surface_direction(t, outer, inner)) continue;
      bool last_use = false;
      for (auto n : v) last_use = last_use || node_uses[static_cast<std::size_t>(n)] == 1;
      if (last_use) continue;
      removed[t] = 1;
      again = true;
      ++r.peeled;
      r.volume_removed += tet_volume(m.nodes[static_cast<std::size_t>(v[0])], m.nodes[static_cast<std::size_t>(v[1])],
                                     m.nodes[static_cast<std::size_t>(v[2])], m.nodes[static_cast<std::size_t>(v[3])]);
      for (auto n : v) --node_uses[static_cast<std::size_t>(n)];
      for (const Face& f : fs) {
        const int before = face_uses[f]--;
        const int d = before == 1 ? -1 : +1;  // a boundary face goes, an inner face becomes boundary
        for (int k = 0; k < 3; ++k)
          boundary_edge_uses[edge_key(f[static_cast<std::size_t>(k)], f[static_cast<std::size_t>((k + 1) % 3)])] += d;
      }
    }
  }
  if (r.peeled) {
    std::vector<std::int32_t> conn;
    conn.reserve(blk.conn.size());
    for (std::size_t t = 0; t < nt; ++t)
      if (!removed[t]) conn.insert(conn.end(), tet(t).begin(), tet(t).end());
    blk.conn = std::move(conn);
  }
  if (report) *report = r;
}

}  // namespace hc
