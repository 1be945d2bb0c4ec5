#include "convert/subdivide_cells.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include <tbb/parallel_for.h>

#include "convert/apply_templates.h"
#include "util/huge_pages.h"
#include "convert/shared_nodes.h"
#include "convert/split_tet.h"
#include "mesh/element_tables.h"
#include "mesh/geometry.h"
#include "util/error.h"

namespace hc::conv {

TriPattern triangle_pattern(const WorkMesh& w, const FaceAnalysis& fa, const std::vector<PrismPlan>& plan,
                            std::size_t c, int f) {
  const Cell& cell = w.cells[c];
  if (cell.type == ElemType::Prism6) {
    const PrismPlan& p = plan[c];
    if (p.pattern == PrismPattern::Hex6) return {TriKind::Quad3, kNoEdge};
    if (p.pattern == PrismPattern::Split4) return {TriKind::Split4, kNoEdge};
    const int o = f == 0 ? 0 : 3;
    return {TriKind::Fan, make_edge(cell.n[p.fan_i + o], cell.n[p.fan_j + o])};
  }
  const std::size_t i = FaceAnalysis::at(c, f);
  const std::int32_t nb = fa.across[i];
  if (nb >= 0 && w.cells[static_cast<std::size_t>(nb)].type == ElemType::Prism6) {
    const auto q = static_cast<std::size_t>(nb);
    const int qf = fa.across[FaceAnalysis::at(q, 0)] == static_cast<std::int32_t>(c) ? 0 : 1;
    return triangle_pattern(w, fa, plan, q, qf);
  }
  if (fa.diag[i] != kNoEdge) return {TriKind::Fan, fa.diag[i]};
  return {TriKind::Split4, kNoEdge};
}

namespace {

struct Counts {
  std::int32_t tet = 0, prism = 0, hex = 0, nodes = 0;
};

// Sub-cells of a triangle (a,b,c) in its winding, as node ids: triangles for Split4 / Fan, quads
// (corner, edge mid, centroid, edge mid) for Quad3. `cen` is the centroid node (Quad3 only).
template <class Tri, class Quad>
void split_triangle(const std::array<std::int32_t, 3>& v, const TriPattern& p, const std::array<std::int32_t, 3>& m,
                    std::int32_t cen, Tri&& tri, Quad&& quad) {
  // m[k]: midpoint of edge (v[k], v[k+1]).
  switch (p.kind) {
    case TriKind::Split4:
      tri(v[0], m[0], m[2]);
      tri(m[0], v[1], m[1]);
      tri(m[2], m[1], v[2]);
      tri(m[0], m[1], m[2]);
      break;
    case TriKind::Fan: {
      int e = 0;
      for (int k = 0; k < 3; ++k)
        if (make_edge(v[k], v[(k + 1) % 3]) == p.fan) e = k;
      // Fan edge (z, x) = (v[e], v[e+1]); y opposite.
      const std::int32_t z = v[e], x = v[(e + 1) % 3], y = v[(e + 2) % 3];
      const std::int32_t M = m[e], mxy = m[(e + 1) % 3], myz = m[(e + 2) % 3];
      tri(M, x, mxy);
      tri(M, mxy, y);
      tri(M, y, myz);
      tri(M, myz, z);
      break;
    }
    case TriKind::Quad3:
      quad(v[0], m[0], cen, m[2]);
      quad(v[1], m[1], cen, m[0]);
      quad(v[2], m[2], cen, m[1]);
      break;
  }
}

// Per face of tet c: -1 for Split4, else the local corner opposite the fan edge (split_tet.h).
std::array<int, 4> tet_fans(const WorkMesh& w, const FaceAnalysis& fa, const std::vector<PrismPlan>& plan, std::size_t c) {
  std::array<int, 4> fan{-1, -1, -1, -1};
  const Cell& cell = w.cells[c];
  for (int f = 0; f < 4; ++f) {
    const TriPattern p = triangle_pattern(w, fa, plan, c, f);
    if (p.kind != TriKind::Fan) continue;
    for (int i = 0; i < 3; ++i) {
      const int v = tables::kTetFaces[static_cast<std::size_t>(f)].v[i];
      if (cell.n[v] != p.fan[0] && cell.n[v] != p.fan[1]) fan[static_cast<std::size_t>(f)] = v;
    }
  }
  return fan;
}

// The 11 local nodes of split_tet.h, placed as the shared nodes will be (midpoints of sorted ids).
std::array<Vec3, 11> tet_points(const WorkMesh& w, const Cell& cell) {
  std::array<Vec3, 11> x;
  for (int i = 0; i < 4; ++i) x[static_cast<std::size_t>(i)] = w.nodes[static_cast<std::size_t>(cell.n[i])];
  for (int a = 0; a < 4; ++a)
    for (int b = a + 1; b < 4; ++b) {
      const auto ia = static_cast<std::size_t>(std::min(cell.n[a], cell.n[b]));
      const auto ib = static_cast<std::size_t>(std::max(cell.n[a], cell.n[b]));
      x[static_cast<std::size_t>(kTetMid[a][b])] = (w.nodes[ia] + w.nodes[ib]) * 0.5;
    }
  x[kTetCentroid] = (x[0] + x[1] + x[2] + x[3]) * 0.25;
  return x;
}

// A centre-free split at least this good (or as good as the one with the centre) replaces it.
constexpr double kCentreFreeFloor = 0.2;

TetSplit plan_tet(const WorkMesh& w, const FaceAnalysis& fa, const std::vector<PrismPlan>& plan, std::size_t c,
                  bool remove_centre) {
  const auto fan = tet_fans(w, fa, plan, c);
  const auto x = tet_points(w, w.cells[c]);
  if (!remove_centre) return split_with_centre(fan, x);
  // The best centre-free split first: at or above the floor it wins whatever the 16-tet split
  // gives (the usual case), so that one is only built when needed.
  const double inf = std::numeric_limits<double>::infinity();
  const TetSplit without = split_without_centre(fan, x, -inf, -inf);
  if (without.count && without.min_sj >= kCentreFreeFloor) return without;
  TetSplit with = split_with_centre(fan, x);
  return without.count && without.min_sj >= std::min(kCentreFreeFloor, with.min_sj) ? without : with;
}

// Flux of x over the bilinear patch q0..q3 (outward winding): 3 x the volume it bounds with the origin.
double bilinear_flux(const std::array<Vec3, 4>& q) {
  const double g[2] = {0.5 - 0.5 / std::sqrt(3.0), 0.5 + 0.5 / std::sqrt(3.0)};
  double s = 0;
  for (double u : g)
    for (double v : g) {
      const Vec3 x = q[0] * ((1 - u) * (1 - v)) + q[1] * (u * (1 - v)) + q[2] * (u * v) + q[3] * ((1 - u) * v);
      const Vec3 xu = (q[1] - q[0]) * (1 - v) + (q[2] - q[3]) * v;
      const Vec3 xv = (q[3] - q[0]) * (1 - u) + (q[2] - q[1]) * u;
      s += 0.25 * dot(x, cross(xu, xv));
    }
  return s;
}
double triangle_flux(const Vec3& a, const Vec3& b, const Vec3& c) {
  return dot((a + b + c) / 3.0, cross(b - a, c - a) * 0.5);
}

}  // namespace

Subdivision subdivide_cells(const WorkMesh& w, const FaceAnalysis& fa, const std::vector<PrismPlan>& plan,
                            const SubdivideOptions& opt, SubdivideStats& stats) {
  const std::size_t nc = w.cells.size();
  std::vector<Counts> counts(nc);
  std::vector<const HexTemplate*> tmpl(nc, nullptr);
  std::vector<char> tet8(nc, 0);
  // Each tet's split, chosen once in the counting pass and written out in the second.
  std::vector<std::int32_t> tet_slot(nc, -1);
  std::int32_t num_tets = 0;
  for (std::size_t c = 0; c < nc; ++c)
    if (w.cells[c].type == ElemType::Tet4) tet_slot[c] = num_tets++;
  std::vector<TetSplit> splits(static_cast<std::size_t>(num_tets));

  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, nc, 1024), [&](const auto& r) {
    for (std::size_t c = r.begin(); c != r.end(); ++c) {
      const Cell& cell = w.cells[c];
      Counts& k = counts[c];
      switch (cell.type) {
        case ElemType::Tet4:
          splits[static_cast<std::size_t>(tet_slot[c])] = plan_tet(w, fa, plan, c, opt.remove_centre_nodes);
          if (splits[static_cast<std::size_t>(tet_slot[c])].count == 8) {
            tet8[c] = 1;
            k.tet = 8;
          } else {
            k.tet = 16;
            k.nodes = 1;
          }
          break;
        case ElemType::Prism6:
          if (plan[c].pattern == PrismPattern::Hex6) {
            k.hex = 6;
            k.nodes = 1;
          } else {
            k.prism = 8;
          }
          break;
        case ElemType::Hex8: {
          const HexTemplate& t = hex_template(hex_face_patterns(fa, c));
          tmpl[c] = &t;
          for (const auto& b : t.blocks) {
            const auto n = static_cast<std::int32_t>(b.size());
            if (b.type == ElemType::Tet4) k.tet += n;
            else if (b.type == ElemType::Prism6) k.prism += n;
            else k.hex += n;
          }
          k.nodes = static_cast<std::int32_t>(t.ref_nodes.size()) - kTemplateInterior;
          break;
        }
        default: throw Error(ErrorKind::Internal, "subdivide_cells: unexpected cell type");
      }
    }
  });

  // Shared-node keys: every cell edge, the face point of every R quad (a T quad's is the midpoint
  // of its diagonal), the centroid of a Hex6 prism's triangles.
  SharedNodes shared;
  const auto base = static_cast<std::int32_t>(w.nodes.size());
  shared.build(base, [&](SharedNodes::Sink& sink) {
    for (std::size_t c = 0; c < nc; ++c) {
      const Cell& cell = w.cells[c];
      const ElementTable& tab = element_table(cell.type);
      for (const auto& e : tab.edges) sink.edge(cell.n[e[0]], cell.n[e[1]]);
      const auto nf = static_cast<int>(tab.faces.size());
      for (int f = 0; f < nf; ++f) {
        std::array<std::int32_t, 4> q;
        const int s = cell_face(cell, f, q);
        const Edge d = fa.diag[FaceAnalysis::at(c, f)];
        if (s == 4) {
          if (cell.type == ElemType::Hex8 && d != kNoEdge) sink.edge(d[0], d[1]);
          else sink.quad(q[0], q[1], q[2], q[3]);
        } else if (cell.type == ElemType::Prism6 && plan[c].pattern == PrismPattern::Hex6) {
          sink.tri(q[0], q[1], q[2]);
        }
      }
    }
  });

  // Offsets (cell order), then one pass per cell writing straight into the output arrays.
  std::vector<Counts> first(nc + 1);
  for (std::size_t c = 0; c < nc; ++c) {
    first[c + 1].tet = first[c].tet + counts[c].tet;
    first[c + 1].prism = first[c].prism + counts[c].prism;
    first[c + 1].hex = first[c].hex + counts[c].hex;
    first[c + 1].nodes = first[c].nodes + counts[c].nodes;
  }
  const Counts total = first[nc];

  Subdivision out;
  Mesh& m = out.mesh;
  reserve_huge(m.nodes, w.nodes.size() + shared.size() + static_cast<std::size_t>(total.nodes));
  m.nodes.assign(w.nodes.begin(), w.nodes.end());
  shared.append_positions(m.nodes);
  const auto inner0 = static_cast<std::int32_t>(m.nodes.size());
  m.nodes.resize(m.nodes.size() + static_cast<std::size_t>(total.nodes));
  for (auto [type, size] : {std::pair{ElemType::Hex8, std::size_t(total.hex) * 8},
                            {ElemType::Prism6, std::size_t(total.prism) * 6}, {ElemType::Tet4, std::size_t(total.tet) * 4}}) {
    ElementBlock b{type, {}, {}};
    reserve_huge(b.conn, size);
    b.conn.resize(size);
    m.blocks.push_back(std::move(b));
  }
  // Cap suppression and regions need each element's cell; a mesh without either skips the array.
  const bool need_parent =
      w.has_regions || std::any_of(tmpl.begin(), tmpl.end(), [](const HexTemplate* t) { return t && t->core_axis >= 0; });
  if (need_parent) out.parent.resize(static_cast<std::size_t>(total.hex + total.prism + total.tet));

  std::vector<char> failed(nc, 0);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, nc, 256), [&](const auto& r) {
    for (std::size_t c = r.begin(); c != r.end(); ++c) {
      const Cell& cell = w.cells[c];
      std::int32_t* th = m.blocks[0].conn.data() + static_cast<std::size_t>(first[c].hex) * 8;
      std::int32_t* tp = m.blocks[1].conn.data() + static_cast<std::size_t>(first[c].prism) * 6;
      std::int32_t* tt = m.blocks[2].conn.data() + static_cast<std::size_t>(first[c].tet) * 4;
      const std::int32_t nn = inner0 + first[c].nodes;
      Vec3* nxyz = m.nodes.data() + nn;
      const auto& n = cell.n;
      if (cell.type == ElemType::Tet4) {
        const TetSplit& split = splits[static_cast<std::size_t>(tet_slot[c])];
        std::array<std::int32_t, 11> g;
        for (int a = 0; a < 4; ++a) {
          g[static_cast<std::size_t>(a)] = n[a];
          for (int b = a + 1; b < 4; ++b) g[static_cast<std::size_t>(kTetMid[a][b])] = shared.edge(n[a], n[b]);
        }
        g[kTetCentroid] = nn;
        if (split.count == 16) nxyz[0] = (m.nodes[n[0]] + m.nodes[n[1]] + m.nodes[n[2]] + m.nodes[n[3]]) * 0.25;
        for (int k = 0; k < split.count; ++k)
          for (int j = 0; j < 4; ++j) *tt++ = g[split.tets[static_cast<std::size_t>(k)][static_cast<std::size_t>(j)]];
      } else if (cell.type == ElemType::Prism6) {
        // Three levels of the bottom triangle's pattern: bottom, mid-height, top.
        const TriPattern pat = triangle_pattern(w, fa, plan, c, 0);
        const std::int32_t centre = nn;  // Quad3 only: the mid-height centroid
        auto level = [&](int lv, int token) -> std::int32_t {
          // token 0..2 corner, 3..5 edge (k, k+1), 6 centroid
          if (token < 3) {
            if (lv == 0) return n[token];
            if (lv == 2) return n[token + 3];
            return shared.edge(n[token], n[token + 3]);
          }
          if (token < 6) {
            const int a = token - 3, b = (a + 1) % 3;
            if (lv == 0) return shared.edge(n[a], n[b]);
            if (lv == 2) return shared.edge(n[a + 3], n[b + 3]);
            return shared.quad(n[a], n[b], n[b + 3], n[a + 3]);
          }
          if (lv == 0) return shared.tri(n[0], n[1], n[2]);
          if (lv == 2) return shared.tri(n[3], n[4], n[5]);
          return centre;
        };
        TriPattern local = pat;
        if (pat.kind == TriKind::Fan) local.fan = make_edge(plan[c].fan_i, plan[c].fan_j);
        const std::array<std::int32_t, 3> v{0, 1, 2}, mid{3, 4, 5};
        if (pat.kind == TriKind::Quad3) {
          Vec3 s{};
          for (int k = 0; k < 6; ++k) s += m.nodes[n[k]];
          nxyz[0] = s / 6.0;
        }
        split_triangle(
            v, local, mid, 6,
            [&](std::int32_t a, std::int32_t b, std::int32_t c2) {
              for (int lv = 0; lv < 2; ++lv) {
                tp[0] = level(lv, a), tp[1] = level(lv, b), tp[2] = level(lv, c2);
                tp[3] = level(lv + 1, a), tp[4] = level(lv + 1, b), tp[5] = level(lv + 1, c2);
                tp += 6;
              }
            },
            [&](std::int32_t a, std::int32_t b, std::int32_t c2, std::int32_t d) {
              for (int lv = 0; lv < 2; ++lv) {
                th[0] = level(lv, a), th[1] = level(lv, b), th[2] = level(lv, c2), th[3] = level(lv, d);
                th[4] = level(lv + 1, a), th[5] = level(lv + 1, b), th[6] = level(lv + 1, c2), th[7] = level(lv + 1, d);
                th += 8;
              }
            });
      } else {
        if (!apply_template(*tmpl[c], cell, fa, c, shared, m.nodes, nn, opt.optimise_templates, tt, tp, th, nxyz))
          failed[c] = 1;
      }
      if (!need_parent) continue;
      const std::size_t H = static_cast<std::size_t>(total.hex), P = static_cast<std::size_t>(total.prism);
      for (std::int32_t k = 0; k < counts[c].hex; ++k) out.parent[static_cast<std::size_t>(first[c].hex + k)] = static_cast<std::uint32_t>(c);
      for (std::int32_t k = 0; k < counts[c].prism; ++k) out.parent[H + static_cast<std::size_t>(first[c].prism + k)] = static_cast<std::uint32_t>(c);
      for (std::int32_t k = 0; k < counts[c].tet; ++k) out.parent[H + P + static_cast<std::size_t>(first[c].tet + k)] = static_cast<std::uint32_t>(c);
    }
  });

  std::vector<std::int32_t> bad;
  for (std::size_t c = 0; c < nc; ++c)
    if (failed[c]) bad.push_back(w.cells[c].origin);
  if (!bad.empty()) {
    std::string ids;
    for (std::size_t i = 0; i < bad.size() && i < 12; ++i) ids += (i ? ", " : "") + std::to_string(bad[i]);
    if (bad.size() > 12) ids += ", ... (" + std::to_string(bad.size()) + " in all)";
    throw Error(ErrorKind::BadInput,
                "hex too distorted for its conversion template (no placement without inverted elements): elements " + ids,
                Location{{}, -1, bad.front()}, "element ids are 0-based in file order; improve these hexes in the input");
  }
  if (w.has_regions) {
    for (auto& b : m.blocks) b.region.resize(b.size());
    const std::size_t H = static_cast<std::size_t>(total.hex), P = static_cast<std::size_t>(total.prism);
    for (std::size_t e = 0; e < out.parent.size(); ++e) {
      const std::int32_t reg = std::max(w.cells[out.parent[e]].region, 0);
      if (e < H) m.blocks[0].region[e] = reg;
      else if (e < H + P) m.blocks[1].region[e - H] = reg;
      else m.blocks[2].region[e - H - P] = reg;
    }
  }

  // Statistics (sequential: deterministic sums).
  for (std::size_t c = 0; c < nc; ++c) {
    const Cell& cell = w.cells[c];
    if (cell.type == ElemType::Tet4) {
      (tet8[c] ? stats.tets_8 : stats.tets_16)++;
      if (tet8[c]) {
        const auto fan = tet_fans(w, fa, plan, c);
        if (std::any_of(fan.begin(), fan.end(), [](int y) { return y >= 0; })) ++stats.tets_8_constrained;
      }
    }
    else if (cell.type == ElemType::Prism6) {
      const auto p = plan[c].pattern;
      (p == PrismPattern::Hex6 ? stats.prisms_hex6 : p == PrismPattern::Split4 ? stats.prisms_split4 : stats.prisms_fan)++;
    } else {
      stats.hex_classes[static_cast<std::size_t>(tmpl[c]->class_id)]++;
      for (int f = 0; f < 6; ++f) {
        const Edge d = fa.diag[FaceAnalysis::at(c, f)];
        if (d == kNoEdge) continue;
        ++stats.t_faces;
        std::array<std::int32_t, 4> q;
        cell_face(cell, f, q);
        std::array<Vec3, 4> x;
        for (int k = 0; k < 4; ++k) x[k] = w.nodes[q[k]];
        const int k0 = (q[0] == d[0] || q[0] == d[1]) ? 0 : 1;
        const double tris = triangle_flux(x[k0], x[k0 + 1], x[(k0 + 2) % 4]) +
                            triangle_flux(x[k0], x[(k0 + 2) % 4], x[(k0 + 3) % 4]);
        stats.non_planar_volume_change += (tris - bilinear_flux(x)) / 3.0;
      }
    }
  }
  return out;
}

}  // namespace hc::conv
