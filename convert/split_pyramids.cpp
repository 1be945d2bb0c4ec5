#include "convert/split_pyramids.h"

#include <algorithm>
#include <cmath>
#include <map>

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
  std::size_t count = 0;
  for (const auto& [key, pyrs] : by_base) {
    // Which diagonal (as global node pair) is best over the pyramids sharing this base.
    const std::int32_t lo = key[0];
    double best_q = -2;
    std::array<std::int32_t, 2> best{};
    const Cell& p0 = w.cells[pyrs[0]];
    for (int d = 0; d < 2; ++d) {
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
      w.cells[pi] = tets[0];
      w.cells.push_back(tets[1]);
      ++count;
    }
  }
  return count;
}

}  // namespace hc::conv
