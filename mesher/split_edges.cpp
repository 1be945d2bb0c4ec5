#include "mesher/split_edges.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>
#include <utility>
#include <vector>

#include "mesh/geometry.h"
#include "mesher/triangle_search.h"

namespace hc {

namespace {

// A boundary edge's new node goes onto an input triangle facing within 60 degrees of the edge's
// two faces.
constexpr double kMinFacingCosine = 0.5;

constexpr std::array<std::array<int, 2>, 6> kTetEdges{{{0, 1}, {0, 2}, {0, 3}, {1, 2}, {1, 3}, {2, 3}}};

double tet_sj(const std::array<std::int32_t, 4>& t, const std::vector<Vec3>& xyz) {
  return min_scaled_jacobian(ElemType::Tet4, t, xyz);
}

std::array<std::int32_t, 4> tet_of(const Mesh& m, ElemRef r) {
  const auto e = m.element(r);
  return {e[0], e[1], e[2], e[3]};
}

std::array<std::int32_t, 4> replaced(std::array<std::int32_t, 4> t, std::int32_t from, std::int32_t to) {
  for (auto& v : t)
    if (v == from) v = to;
  return t;
}

// The tets around edge ab, if nothing else is around it.
bool ring_of(const Mesh& m, const std::vector<std::vector<ElemRef>>& node_elems, std::int32_t a, std::int32_t b,
             std::vector<ElemRef>& ring) {
  ring.clear();
  for (const ElemRef r : node_elems[static_cast<std::size_t>(a)]) {
    const auto e = m.element(r);
    if (std::find(e.begin(), e.end(), b) == e.end()) continue;
    if (m.type(r) != ElemType::Tet4) return false;
    ring.push_back(r);
  }
  return !ring.empty();
}

// Whether the ring around ab is open (ab on the boundary): some face a b x is used once; then
// `outward` holds the outward unit normals of the two boundary faces. -1: neither a closed ring
// nor one open fan (a non-manifold edge).
int ring_is_open(const Mesh& m, const std::vector<ElemRef>& ring, std::int32_t a, std::int32_t b, std::array<Vec3, 2>& outward) {
  std::vector<std::int32_t> others;  // the x of the faces a b x, two per tet
  for (const ElemRef r : ring)
    for (const auto v : m.element(r))
      if (v != a && v != b) others.push_back(v);
  std::sort(others.begin(), others.end());
  std::vector<std::int32_t> once;
  for (std::size_t i = 0; i < others.size();) {
    std::size_t j = i;
    while (j < others.size() && others[j] == others[i]) ++j;
    if (j - i == 1) once.push_back(others[i]);
    else if (j - i != 2) return -1;
    i = j;
  }
  if (once.empty()) return 0;
  if (once.size() != 2) return -1;
  // Face k of a positive tet, wound outwards, is opposite its node k.
  constexpr int kWound[4][3] = {{1, 2, 3}, {0, 3, 2}, {0, 1, 3}, {0, 2, 1}};
  int found = 0;
  for (const ElemRef r : ring) {
    const auto e = m.element(r);
    for (int k = 0; k < 4; ++k) {
      const std::int32_t opposite = e[static_cast<std::size_t>(k)];
      if (opposite == a || opposite == b) continue;
      // The face opposite one of the other nodes holds a, b and the other one.
      std::int32_t x = -1;
      for (const auto v : e)
        if (v != a && v != b && v != opposite) x = v;
      if (std::find(once.begin(), once.end(), x) == once.end()) continue;
      const auto p = [&](int i) { return m.nodes[static_cast<std::size_t>(e[static_cast<std::size_t>(kWound[k][i])])]; };
      if (found < 2) outward[static_cast<std::size_t>(found++)] = normalized(cross(p(1) - p(0), p(2) - p(0)));
    }
  }
  return 1;
}

}  // namespace

void split_edges(Mesh& m, const SplitOptions& opt, SplitReport* report) {
  SplitReport rep;
  // Each tet's scaled Jacobian, kept up to date through the splits (empty for other blocks).
  std::vector<std::vector<double>> q(m.blocks.size());
  std::vector<std::pair<double, ElemRef>> poor;
  for (std::uint32_t b = 0; b < m.blocks.size(); ++b) {
    if (m.blocks[b].type != ElemType::Tet4) continue;
    q[b].resize(m.blocks[b].size());
    for (std::uint32_t i = 0; i < m.blocks[b].size(); ++i) {
      q[b][i] = tet_sj(tet_of(m, {b, i}), m.nodes);
      rep.min_tet_before = std::min(rep.min_tet_before, q[b][i]);
      if (q[b][i] < opt.target) poor.push_back({q[b][i], {b, i}});
    }
  }
  rep.min_tet_after = rep.min_tet_before;
  if (poor.empty()) {
    if (report) *report = rep;
    return;
  }
  std::sort(poor.begin(), poor.end());  // worst first
  std::vector<std::vector<ElemRef>> node_elems(m.nodes.size());
  for (std::uint32_t b = 0; b < m.blocks.size(); ++b)
    for (std::uint32_t i = 0; i < m.blocks[b].size(); ++i)
      for (const auto v : m.blocks[b].element(i)) node_elems[static_cast<std::size_t>(v)].push_back({b, i});

  const double feature_cos = std::cos(opt.feature_angle_deg * std::numbers::pi / 180);
  std::vector<ElemRef> ring;
  // The worst of the tets the split makes and how many are below the target (the split must
  // not leave more of them than there were).
  int below_after = 0;
  const auto split_min = [&](std::int32_t a, std::int32_t b, std::int32_t mid) {
    double w = 1;
    below_after = 0;
    for (const ElemRef r : ring) {
      const auto t = tet_of(m, r);
      for (const double x : {tet_sj(replaced(t, b, mid), m.nodes), tet_sj(replaced(t, a, mid), m.nodes)}) {
        w = std::min(w, x);
        below_after += x < opt.target;
      }
      if (w <= 0) return w;
    }
    return w;
  };
  for (const auto& [q0, t] : poor) {
    if (q[t.block][t.index] >= opt.target) continue;  // an earlier split mended it
    const auto tet = tet_of(m, t);
    struct Best {
      double gain = 0;
      std::int32_t a = -1, b = -1;
      Vec3 at;
      bool boundary = false;
    } best;
    const std::int32_t mid = static_cast<std::int32_t>(m.nodes.size());
    m.nodes.push_back({});
    node_elems.emplace_back();
    for (const auto& [i, j] : kTetEdges) {
      const std::int32_t a = tet[static_cast<std::size_t>(i)], b = tet[static_cast<std::size_t>(j)];
      if (!ring_of(m, node_elems, a, b, ring)) continue;
      std::array<Vec3, 2> outward;
      const int open = ring_is_open(m, ring, a, b, outward);
      if (open < 0 || (open && !(opt.input && opt.surface))) continue;
      if (open && dot(outward[0], outward[1]) < feature_cos) continue;  // a sharp edge stays as it is
      double before = 1;
      int below_before = 0;
      for (const ElemRef r : ring) {
        const double x = q[r.block][r.index];
        before = std::min(before, x);
        below_before += x < opt.target;
      }
      const Vec3 pa = m.nodes[static_cast<std::size_t>(a)], pb = m.nodes[static_cast<std::size_t>(b)];
      Vec3& p = m.nodes[static_cast<std::size_t>(mid)];
      p = 0.5 * (pa + pb);
      if (open) {
        // Not onto another sheet of the surface (across a narrow gap, or a step's face).
        const TriangleSearch::Hit hit = opt.input->closest(p);
        if (dot(triangle_normal(*opt.surface, hit.triangle), normalized(outward[0] + outward[1])) < kMinFacingCosine) continue;
        p = hit.point;
      }
      double w = split_min(a, b, mid);
      if (below_after > below_before) w = -1;  // the middle is no start: only the search may take it
      if (!open) {
        // A compass search from the middle: the new node is free, and the middle of a sliver's
        // edge is in the sliver's plane.
        int moves = 0;
        for (double step = 0.25 * norm(pb - pa); step > 0.004 * norm(pb - pa) && moves < 64;) {
          const Vec3 from = p;
          Vec3 to = p;
          double tw = w;
          for (int d = 0; d < 3; ++d)
            for (const double s : {step, -step}) {
              p = from;
              p[d] += s;
              const double x = split_min(a, b, mid);
              if (x > tw && below_after <= below_before) tw = x, to = p;
            }
          p = to;
          if (tw > w + 1e-6) w = tw, ++moves;
          else step *= 0.5;
        }
      }
      if (w - before > std::max(best.gain, opt.min_gain)) best = {w - before, a, b, p, open == 1};
    }
    if (best.a < 0) {
      m.nodes.pop_back();
      node_elems.pop_back();
      continue;
    }
    m.nodes[static_cast<std::size_t>(mid)] = best.at;
    ring_of(m, node_elems, best.a, best.b, ring);
    for (const ElemRef r : ring) {
      ElementBlock& blk = m.blocks[r.block];
      const auto old = tet_of(m, r);
      const auto half = replaced(old, best.a, mid);  // keeps b
      const auto kept = replaced(old, best.b, mid);  // keeps a, in the old slot
      std::copy(kept.begin(), kept.end(), blk.element(r.index).begin());
      const ElemRef added{r.block, static_cast<std::uint32_t>(blk.size())};
      blk.add(half, blk.region.empty() ? -1 : blk.region[r.index]);
      q[r.block][r.index] = tet_sj(kept, m.nodes);
      q[r.block].push_back(tet_sj(half, m.nodes));
      auto& b_elems = node_elems[static_cast<std::size_t>(best.b)];
      *std::find(b_elems.begin(), b_elems.end(), r) = added;
      for (const auto v : half)
        if (v != best.b) node_elems[static_cast<std::size_t>(v)].push_back(added);
      node_elems[static_cast<std::size_t>(mid)].push_back(r);
    }
    ++rep.splits;
    if (best.boundary) ++rep.boundary_splits;
  }
  rep.min_tet_after = 1;
  for (const auto& block_q : q)
    for (const double x : block_q) rep.min_tet_after = std::min(rep.min_tet_after, x);
  if (report) *report = rep;
}

}  // namespace hc
