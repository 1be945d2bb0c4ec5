#include "convert/suppress_caps.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

#include "convert/apply_templates.h"
#include "convert/hex_template.h"
#include "mesh/element_tables.h"
#include "mesh/geometry.h"

namespace hc::conv {

namespace {

// Output block of each element type, as subdivide_cells() lays them out.
int block_of(ElemType t) { return t == ElemType::Hex8 ? 0 : (t == ElemType::Prism6 ? 1 : 2); }

// Interior interface node of a cap, keyed by its closed-form reference position relative to the
// shared face: in-face coordinates along the face edges from the face corner with the smallest
// global id (first axis towards its neighbour with the smaller id) and the depth below the face.
// The mirror node in the neighbour has the same key; different core axes give different keys.
struct KeyedNode {
  std::array<long long, 3> key;
  std::int32_t id;
  friend bool operator<(const KeyedNode& a, const KeyedNode& b) { return a.key < b.key; }
};

// One side of a candidate pair.
struct Side {
  std::size_t cell;
  int face;
  std::vector<KeyedNode> nodes;     // sorted by key
  std::vector<std::uint32_t> caps;  // global element ids of the cap
};

// A suppression must keep the two cells' minimum scaled Jacobian at or above this (or above what
// they had with their caps, if that was lower): fewer elements are not worth a much worse one.
constexpr double kFloor = 0.1;

constexpr int kAdjacentFaces[6][4] = {{2, 3, 4, 5}, {2, 3, 4, 5}, {0, 1, 3, 5}, {0, 1, 2, 4}, {0, 1, 3, 5}, {0, 1, 2, 4}};

}  // namespace

std::size_t suppress_caps(Mesh& m, std::vector<std::uint32_t>& parent, const WorkMesh& w, const FaceAnalysis& fa) {
  const std::size_t nc = w.cells.size();
  // Only templates with a core have caps; a mesh without any (all H0, H3, H9) has nothing to do.
  std::vector<const HexTemplate*> tmpl(nc, nullptr);
  bool any_core = false;
  for (std::size_t c = 0; c < nc; ++c)
    if (w.cells[c].type == ElemType::Hex8) {
      tmpl[c] = &hex_template(hex_face_patterns(fa, c));
      any_core = any_core || tmpl[c]->core_axis >= 0;
    }
  if (!any_core) return 0;
  std::array<std::size_t, 3> bsize{};
  for (int b = 0; b < 3; ++b) bsize[static_cast<std::size_t>(b)] = m.blocks[static_cast<std::size_t>(b)].size();
  const std::size_t H = bsize[0], P = bsize[1], ne = parent.size();
  auto ref_of = [&](std::size_t e) -> std::pair<int, std::size_t> {
    if (e < H) return {0, e};
    if (e < H + P) return {1, e - H};
    return {2, e - H - P};
  };
  // Elements of each cell (CSR), in block order, so a cell's elements of one type are contiguous
  // and in template order.
  std::vector<std::uint32_t> begin(nc + 1, 0), items(ne);
  for (auto p : parent) ++begin[p + 1];
  for (std::size_t c = 0; c < nc; ++c) begin[c + 1] += begin[c];
  {
    std::vector<std::uint32_t> fill(begin.begin(), begin.end() - 1);
    for (std::size_t e = 0; e < ne; ++e) items[fill[parent[e]]++] = static_cast<std::uint32_t>(e);
  }

  // Candidate sides: a cap on the face, interface nodes keyed, cap element ids.
  auto make_side = [&](std::size_t c, int f, const HexTemplate& t, Side& s) -> bool {
    if (t.core_axis < 0 || t.cap_elements[static_cast<std::size_t>(f)].empty() || t.ref_nodes_initial.empty()) return false;
    // Template node -> global id through the cell's elements (template order within each type).
    std::array<std::uint32_t, 3> first{};
    std::array<bool, 3> seen{};
    for (std::uint32_t k = begin[c]; k < begin[c + 1]; ++k) {
      const auto [b, i] = ref_of(items[k]);
      if (!seen[static_cast<std::size_t>(b)]) first[static_cast<std::size_t>(b)] = items[k], seen[static_cast<std::size_t>(b)] = true;
    }
    std::vector<std::int32_t> g(t.ref_nodes.size(), -1);
    std::vector<std::uint32_t> elem_of_tb[3];
    for (const auto& tb : t.blocks) {
      const int b = block_of(tb.type);
      const auto& ob = m.blocks[static_cast<std::size_t>(b)];
      const std::size_t npe = static_cast<std::size_t>(nodes_per_element(tb.type));
      const std::size_t i0 = ref_of(first[static_cast<std::size_t>(b)]).second;
      for (std::size_t i = 0; i < tb.size(); ++i) {
        elem_of_tb[b].push_back(first[static_cast<std::size_t>(b)] + static_cast<std::uint32_t>(i));
        for (std::size_t j = 0; j < npe; ++j) g[static_cast<std::size_t>(tb.conn[i * npe + j])] = ob.conn[(i0 + i) * npe + j];
      }
    }
    s.cell = c;
    s.face = f;
    s.caps.clear();
    for (const ElemRef& r : t.cap_elements[static_cast<std::size_t>(f)])
      s.caps.push_back(elem_of_tb[block_of(t.blocks[r.block].type)][r.index]);
    const auto& fv = tables::kHexFaces[static_cast<std::size_t>(f)].v;
    const Cell& cell = w.cells[c];
    int i0 = 0;
    for (int i = 1; i < 4; ++i)
      if (cell.n[fv[static_cast<std::size_t>(i)]] < cell.n[fv[static_cast<std::size_t>(i0)]]) i0 = i;
    int ia = (i0 + 1) % 4, ib = (i0 + 3) % 4;
    if (cell.n[fv[static_cast<std::size_t>(ib)]] < cell.n[fv[static_cast<std::size_t>(ia)]]) std::swap(ia, ib);
    const Vec3 p0 = t.ref_nodes_initial[fv[static_cast<std::size_t>(i0)]];
    const Vec3 ea = t.ref_nodes_initial[fv[static_cast<std::size_t>(ia)]] - p0;
    const Vec3 eb = t.ref_nodes_initial[fv[static_cast<std::size_t>(ib)]] - p0;
    const Vec3 nrm = cross(ea, eb);
    s.nodes.clear();
    for (auto n : t.cap_interface_nodes[static_cast<std::size_t>(f)]) {
      if (n < kTemplateInterior) continue;  // on the shared face's edges: already the same node
      const Vec3 d = t.ref_nodes_initial[static_cast<std::size_t>(n)] - p0;
      s.nodes.push_back({{std::llround(dot(d, ea) * 1e6), std::llround(dot(d, eb) * 1e6), std::llround(std::abs(dot(d, nrm)) * 1e6)},
                         g[static_cast<std::size_t>(n)]});
    }
    std::sort(s.nodes.begin(), s.nodes.end());
    return !s.nodes.empty();
  };

  // Pairs, found before any change so that every side reads the untouched connectivity.
  std::vector<std::pair<Side, Side>> pairs;
  for (std::size_t c = 0; c < nc; ++c) {
    if (!tmpl[c] || tmpl[c]->core_axis < 0) continue;
    for (int f = 0; f < 6; ++f) {
      const std::int32_t o = fa.across[FaceAnalysis::at(c, f)];
      if (o < 0 || static_cast<std::size_t>(o) <= c || !tmpl[static_cast<std::size_t>(o)]) continue;
      const auto oc = static_cast<std::size_t>(o);
      int of = -1;
      for (int k = 0; k < 6; ++k)
        if (fa.across[FaceAnalysis::at(oc, k)] == static_cast<std::int32_t>(c)) of = k;
      if (of < 0) continue;
      Side a, b;
      if (!make_side(c, f, *tmpl[c], a) || !make_side(oc, of, *tmpl[oc], b)) continue;
      if (a.nodes.size() != b.nodes.size()) continue;
      bool same = true;
      for (std::size_t i = 0; i < a.nodes.size() && same; ++i) same = a.nodes[i].key == b.nodes[i].key;
      if (same) pairs.emplace_back(std::move(a), std::move(b));
    }
  }

  std::vector<char> deleted(ne, 0);
  std::vector<std::uint8_t> suppressed(nc, 0);  // bit f: the cap on face f is gone
  auto blocked = [&](const Side& s) {
    for (int g : kAdjacentFaces[s.face])
      if (suppressed[s.cell] >> g & 1) return true;
    return false;
  };
  std::size_t count = 0;
  std::vector<std::int32_t> tmp;
  // Each element's minimum scaled Jacobian as it stands, computed when first needed and kept
  // until a suppression changes the element: a cell is in up to six pairs, and a suppression
  // moves or renames only the nodes on the shared face. Slots for the cells with a core only
  // (the others are in no pair); NaN: not computed yet (never a result, the fold starts at
  // infinity and std::min skips NaN).
  const double unknown = std::numeric_limits<double>::quiet_NaN();
  std::vector<std::uint32_t> slot(nc + 1, 0);
  for (std::size_t c = 0; c < nc; ++c)
    slot[c + 1] = slot[c] + (tmpl[c] && tmpl[c]->core_axis >= 0 ? begin[c + 1] - begin[c] : 0);
  std::vector<double> elem_sj(slot[nc], unknown);
  auto element_sj = [&](std::size_t cell, std::uint32_t k) {
    double& v = elem_sj[slot[cell] + (k - begin[cell])];
    if (std::isnan(v)) {
      const auto [bi, i] = ref_of(items[k]);
      const auto& blk = m.blocks[static_cast<std::size_t>(bi)];
      v = min_scaled_jacobian(blk.type, blk.element(i), m.nodes);
    }
    return v;
  };
  // Minimum (at most 1) over a cell's elements; the minimum of two cells' values is the minimum
  // over both cells' elements in order.
  auto current_min = [&](std::size_t cell) {
    double q = 1;
    for (std::uint32_t k = begin[cell]; k < begin[cell + 1]; ++k)
      if (!deleted[items[k]]) q = std::min(q, element_sj(cell, k));
    return q;
  };
  struct Changed {
    std::size_t cell;
    std::uint32_t k;
    double sj;
  };
  std::vector<Changed> changed;
  for (const auto& pair : pairs) {
    const Side& a = pair.first;
    const Side& b = pair.second;
    if (blocked(a) || blocked(b)) continue;
    // Minimum scaled Jacobian of the two cells as the templates left them.
    const double before = std::min(current_min(a.cell), current_min(b.cell));
    const double bar = std::min(kFloor, before);
    for (auto e : a.caps) deleted[e] = 2;  // 2: tentatively
    for (auto e : b.caps) deleted[e] = 2;
    std::vector<Vec3> saved(a.nodes.size());
    for (std::size_t i = 0; i < a.nodes.size(); ++i) {
      auto& x = m.nodes[static_cast<std::size_t>(a.nodes[i].id)];
      saved[i] = x;
      x = (x + m.nodes[static_cast<std::size_t>(b.nodes[i].id)]) * 0.5;
    }
    auto id_range = [](const Side& s) {
      std::pair<std::int32_t, std::int32_t> r{s.nodes.front().id, s.nodes.front().id};
      for (const auto& n : s.nodes) r.first = std::min(r.first, n.id), r.second = std::max(r.second, n.id);
      return r;
    };
    const auto [a_lo, a_hi] = id_range(a);
    const auto [b_lo, b_hi] = id_range(b);
    auto remap = [&](std::int32_t v) {
      if (v < b_lo || v > b_hi) return v;  // most nodes: not one of b's interface nodes
      for (std::size_t i = 0; i < b.nodes.size(); ++i)
        if (b.nodes[i].id == v) return a.nodes[i].id;
      return v;
    };
    auto moved = [&](std::int32_t v) {  // one of a's interface nodes, now at the mean position
      if (v < a_lo || v > a_hi) return false;
      for (const auto& n : a.nodes)
        if (n.id == v) return true;
      return false;
    };
    // Valid when every element stays positive and the minimum at or above the bar: the first
    // element below it settles the pair. An element on neither side's interface nodes is as it
    // was: its kept value, and positive corners when that is positive.
    bool valid = true;
    double after = 1;
    changed.clear();
    for (std::size_t cell : {a.cell, b.cell})
      for (std::uint32_t k = begin[cell]; k < begin[cell + 1] && valid; ++k) {
        const std::uint32_t e = items[k];
        if (deleted[e]) continue;
        const auto [bi, i] = ref_of(e);
        const auto& blk = m.blocks[static_cast<std::size_t>(bi)];
        const auto el = blk.element(i);
        bool touched = false;
        tmp.assign(el.begin(), el.end());
        for (auto& v : tmp) {
          const std::int32_t r = remap(v);
          touched = touched || r != v || moved(v);
          v = r;
        }
        if (touched) {
          const double q = min_scaled_jacobian(blk.type, tmp, m.nodes);
          changed.push_back({cell, k, q});
          after = std::min(after, q);
          valid = min_corner_jacobian(blk.type, tmp, m.nodes) > 0 && after >= bar;
        } else {
          const double q = element_sj(cell, k);
          after = std::min(after, q);
          valid = (q > 0 || min_corner_jacobian(blk.type, tmp, m.nodes) > 0) && after >= bar;
        }
      }
    if (!valid) {
      for (std::size_t i = 0; i < a.nodes.size(); ++i) m.nodes[static_cast<std::size_t>(a.nodes[i].id)] = saved[i];
      for (auto e : a.caps) deleted[e] = 0;
      for (auto e : b.caps) deleted[e] = 0;
      continue;
    }
    for (auto e : a.caps) deleted[e] = 1;
    for (auto e : b.caps) deleted[e] = 1;
    for (std::uint32_t k = begin[b.cell]; k < begin[b.cell + 1]; ++k) {
      const std::uint32_t e = items[k];
      if (deleted[e]) continue;
      const auto [bi, i] = ref_of(e);
      for (auto& v : m.blocks[static_cast<std::size_t>(bi)].element(i)) v = remap(v);
    }
    for (const auto& c : changed) elem_sj[slot[c.cell] + (c.k - begin[c.cell])] = c.sj;
    suppressed[a.cell] |= static_cast<std::uint8_t>(1u << a.face);
    suppressed[b.cell] |= static_cast<std::uint8_t>(1u << b.face);
    ++count;
  }
  if (count == 0) return 0;

  // Drop the deleted elements (and their parent and region entries), keeping the order.
  std::vector<std::uint32_t> kept_parent;
  kept_parent.reserve(ne);
  std::size_t e = 0;
  for (int bi = 0; bi < 3; ++bi) {
    auto& blk = m.blocks[static_cast<std::size_t>(bi)];
    const std::size_t npe = static_cast<std::size_t>(nodes_per_element(blk.type));
    std::size_t out = 0;
    for (std::size_t i = 0; i < blk.size(); ++i, ++e) {
      if (deleted[e]) continue;
      if (out != i) {
        std::copy_n(blk.conn.begin() + static_cast<std::ptrdiff_t>(i * npe), npe, blk.conn.begin() + static_cast<std::ptrdiff_t>(out * npe));
        if (!blk.region.empty()) blk.region[out] = blk.region[i];
      }
      kept_parent.push_back(parent[e]);
      ++out;
    }
    blk.conn.resize(out * npe);
    if (!blk.region.empty()) blk.region.resize(out);
  }
  parent = std::move(kept_parent);
  return count;
}

}  // namespace hc::conv
