#include "convert/split_pyramids.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <set>

#include "mesh/element_tables.h"
#include "mesh/geometry.h"

namespace hc::conv {

namespace {
// The two tets of a pyramid for diagonal 0-2 (d = 0) or 1-3 (d = 1); both positive when the
// pyramid is (base normal (p1-p0)x(p3-p0) points at the apex).
std::array<Cell, 2> pyramid_tets(const Cell& p, int d) {
  const auto& n = p.n;
  if (d == 0) return {make_cell(ElemType::Tet4, {n[0], n[1], n[2], n[4]}, p),
                      make_cell(ElemType::Tet4, {n[0], n[2], n[3], n[4]}, p)};
  return {make_cell(ElemType::Tet4, {n[0], n[1], n[3], n[4]}, p),
          make_cell(ElemType::Tet4, {n[1], n[2], n[3], n[4]}, p)};
}

std::array<std::int32_t, 4> base_key(const Cell& p) {
  std::array<std::int32_t, 4> k{p.n[0], p.n[1], p.n[2], p.n[3]};
  std::sort(k.begin(), k.end());
  return k;
}
}  // namespace

std::size_t split_pyramids(WorkMesh& w) {
  std::map<std::array<std::int32_t, 4>, std::vector<std::size_t>> by_base;
  for (std::size_t i = 0; i < w.cells.size(); ++i)
    if (w.cells[i].type == ElemType::Pyramid5) by_base[base_key(w.cells[i])].push_back(i);
  if (by_base.empty()) return 0;
  // Triangles of the other elements: a base that touches one must split along its edge.
  std::set<std::array<std::int32_t, 3>> triangles;
  for (const Cell& c : w.cells) {
    if (c.type != ElemType::Tet4 && c.type != ElemType::Prism6) continue;
    const auto& faces = element_table(c.type).faces;
    for (const auto& f : faces) {
      if (f.size != 3) continue;
      std::array<std::int32_t, 3> k{c.n[f.v[0]], c.n[f.v[1]], c.n[f.v[2]]};
      std::sort(k.begin(), k.end());
      triangles.insert(k);
    }
  }
  auto touches = [&](const Cell& p, int d) {  // a triangle of diagonal d's split lies on the base
    for (int h = 0; h < 2; ++h) {
      std::array<std::int32_t, 3> k = h == 0 ? std::array<std::int32_t, 3>{p.n[d], p.n[d + 1], p.n[(d + 2) % 4]}
                                             : std::array<std::int32_t, 3>{p.n[d], p.n[(d + 2) % 4], p.n[(d + 3) % 4]};
      std::sort(k.begin(), k.end());
      if (triangles.count(k)) return true;
    }
    return false;
  };
  std::size_t count = 0;
  for (const auto& [key, pyrs] : by_base) {
    // Which diagonal (as global node pair) is best over the pyramids sharing this base.
    const std::int32_t lo = key[0];
    double best_q = -2;
    std::array<std::int32_t, 2> best{};
    const Cell& p0 = w.cells[pyrs[0]];
    int forced = -1;
    if (pyrs.size() == 1)
      for (int d = 0; d < 2; ++d)
        if (touches(p0, d)) forced = d;
    for (int d = 0; d < 2; ++d) {
      if (forced >= 0 && d != forced) continue;
      const std::array<std::int32_t, 2> diag{p0.n[d], p0.n[d + 2]};
      double q = 2;
      for (std::size_t pi : pyrs) {
        const Cell& p = w.cells[pi];
        const int dd = (p.n[0] == diag[0] || p.n[0] == diag[1]) ? 0 : 1;
        for (const Cell& t : pyramid_tets(p, dd)) q = std::min(q, cell_min_sj(w, t));
      }
      const bool through_lo = diag[0] == lo || diag[1] == lo;
      if (q > best_q + 1e-12 || (std::abs(q - best_q) <= 1e-12 && through_lo)) {
        best_q = q;
        best = diag;
      }
    }
    for (std::size_t pi : pyrs) {
      const Cell p = w.cells[pi];
      const int dd = (p.n[0] == best[0] || p.n[0] == best[1]) ? 0 : 1;
      const auto tets = pyramid_tets(p, dd);
      w.volume_change += element_volume(ElemType::Tet4, tets[0].nodes(), w.nodes) +
                          element_volume(ElemType::Tet4, tets[1].nodes(), w.nodes) -
                          element_volume(ElemType::Pyramid5, p.nodes(), w.nodes);
      w.cells[pi] = tets[0];
      w.cells.push_back(tets[1]);
      ++count;
    }
  }
  return count;
}

}  // namespace hc::conv
