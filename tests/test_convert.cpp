// Conversion of whole meshes: tiny inline cases with exact counts, then seeded random
// hex-dominant inputs (tests/random_hexdom.h) that must convert to a conformal, pyramid-free mesh
// with the same volume and boundary, or be refused only where a rule truly cannot be repaired.
#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <cstdlib>
#include <map>
#include <set>

#include <tbb/global_control.h>

#include "check/check_mesh.h"
#include "convert/convert_mesh.h"
#include "convert/convert_report.h"
#include "convert/element_measures.h"
#include "convert/hex_template.h"
#include "convert/smooth_interior.h"
#include "convert/split_tet.h"
#include "mesh/element_tables.h"
#include "mesh/geometry.h"
#include "mesh/topology.h"
#include "random_hexdom.h"
#include "util/error.h"

using namespace hc;

namespace {

// An independent conformity check of the output: element types, face sharing, no triangle on a
// quad, positive corner Jacobians. Returns "" when the mesh passes.
std::string conformity_problem(const Mesh& m) {
  for (const auto& b : m.blocks)
    if (b.type != ElemType::Tet4 && b.type != ElemType::Prism6 && b.type != ElemType::Hex8)
      return std::string("element type ") + to_string(b.type);
  const FaceGroups g = group_faces(m);
  std::set<std::array<std::int32_t, 3>> quad_triples;
  std::vector<std::array<std::int32_t, 3>> open_tris;
  for (std::size_t i = 0; i < g.num_groups(); ++i) {
    const auto n = g.group_begin[i + 1] - g.group_begin[i];
    if (n > 2) return "face used by more than two elements";
    const ElementFace& f = g.faces[g.group_begin[i]];
    if (n == 2) {
      // Opposite windings on the two sides.
      const ElementFace& h = g.faces[g.group_begin[i] + 1];
      bool opposite = false;
      for (int s = 0; s < f.size; ++s) {
        bool all = true;
        for (int k = 0; k < f.size; ++k) all = all && f.nodes[k] == h.nodes[(s - k + 2 * f.size) % f.size];
        opposite = opposite || all;
      }
      if (!opposite) return "interior face with equal windings";
      continue;
    }
    if (f.size == 4) {
      for (int o = 0; o < 4; ++o) {
        std::array<std::int32_t, 3> t{f.nodes[(o + 1) % 4], f.nodes[(o + 2) % 4], f.nodes[(o + 3) % 4]};
        std::sort(t.begin(), t.end());
        quad_triples.insert(t);
      }
    } else {
      std::array<std::int32_t, 3> t{f.nodes[0], f.nodes[1], f.nodes[2]};
      std::sort(t.begin(), t.end());
      open_tris.push_back(t);
    }
  }
  for (const auto& t : open_tris)
    if (quad_triples.count(t)) return "triangle touching a quad";
  std::string bad;
  for_each_element(m, [&](ElemRef, std::span<const std::int32_t> nodes, ElemType t) {
    if (bad.empty() && !(min_corner_jacobian(t, nodes, m.nodes) > 0)) bad = "inverted element";
  });
  return bad;
}

// Every output boundary node lies on some input boundary face (faces here are planar).
bool boundary_kept(const Mesh& in, const Mesh& out) {
  struct Tri {
    Vec3 a, b, c;
  };
  std::vector<Tri> tris;
  for (const auto& f : boundary_faces(in)) {
    const Vec3 a = in.nodes[f.nodes[0]], b = in.nodes[f.nodes[1]], c = in.nodes[f.nodes[2]];
    tris.push_back({a, b, c});
    if (f.size == 4) {
      const Vec3 d = in.nodes[f.nodes[3]];
      tris.push_back({a, c, d});
      tris.push_back({a, b, d});
      tris.push_back({b, c, d});
    }
  }
  const double tol = 1e-9 * bounding_box(in.nodes).diagonal();
  auto on = [&](const Vec3& p, const Tri& t) {
    const Vec3 n = cross(t.b - t.a, t.c - t.a);
    const double area2 = norm(n);
    if (area2 <= 0 || std::abs(dot(p - t.a, n)) > tol * area2) return false;
    const double u = dot(cross(t.b - p, t.c - p), n), v = dot(cross(t.c - p, t.a - p), n), w = dot(cross(t.a - p, t.b - p), n);
    const double e = -tol * area2 * 4;
    return u >= e && v >= e && w >= e;
  };
  std::set<std::int32_t> nodes;
  for (const auto& f : boundary_faces(out))
    for (int k = 0; k < f.size; ++k) nodes.insert(f.nodes[k]);
  for (auto v : nodes) {
    bool found = false;
    for (const auto& t : tris)
      if (on(out.nodes[v], t)) {
        found = true;
        break;
      }
    if (!found) return false;
  }
  return true;
}

double volume(const Mesh& m) { return mesh_stats(m).total_volume(); }

Mesh unit_hex() {
  Mesh m;
  m.nodes = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}, {0, 0, 1}, {1, 0, 1}, {1, 1, 1}, {0, 1, 1}};
  m.block(ElemType::Hex8).add({0, 1, 2, 3, 4, 5, 6, 7});
  return m;
}

struct Converted {
  Mesh mesh;
  ConvertReport report;
};

Converted convert_ok(const Mesh& in, ConvertOptions opt = {}) {
  Converted c;
  c.mesh = convert_mesh(in, opt, &c.report);
  EXPECT_EQ(conformity_problem(c.mesh), "");
  const CheckReport chk = check_mesh(c.mesh);
  EXPECT_TRUE(chk.passed()) << format_check_report(chk);
  EXPECT_NEAR(volume(c.mesh), volume(in) + c.report.non_planar_volume_change, 1e-9 * volume(in));
  EXPECT_TRUE(boundary_kept(in, c.mesh));
  return c;
}

ConvertOptions exact() {
  ConvertOptions o;
  o.smooth = false;
  return o;
}

}  // namespace

TEST(Convert, SingleHexIsEightHexes) {
  const auto c = convert_ok(unit_hex(), exact());
  EXPECT_EQ(c.mesh.num_elements(ElemType::Hex8), 8u);
  EXPECT_EQ(c.mesh.num_elements(), 8u);
  EXPECT_EQ(c.mesh.nodes.size(), 27u);
  EXPECT_EQ(c.report.template_classes[0], 1u);
}

TEST(Convert, SingleTetWithAndWithoutCentreNode) {
  Mesh m;
  m.nodes = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
  m.block(ElemType::Tet4).add({0, 1, 2, 3});
  auto a = convert_ok(m, exact());
  EXPECT_EQ(a.mesh.num_elements(ElemType::Tet4), 8u);
  EXPECT_EQ(a.mesh.nodes.size(), 10u);
  EXPECT_EQ(a.report.centre_nodes_removed, 1u);
  ConvertOptions o = exact();
  o.remove_centre_nodes = false;
  auto b = convert_ok(m, o);
  EXPECT_EQ(b.mesh.num_elements(ElemType::Tet4), 16u);
  EXPECT_EQ(b.mesh.nodes.size(), 11u);
}

TEST(Convert, ExposedPrismIsSixHexes) {
  Mesh m;
  m.nodes = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}, {1, 0, 1}, {0, 1, 1}};
  m.block(ElemType::Prism6).add({0, 1, 2, 3, 4, 5});
  const auto c = convert_ok(m, exact());
  EXPECT_EQ(c.mesh.num_elements(ElemType::Hex8), 6u);
  EXPECT_EQ(c.mesh.num_elements(), 6u);
  EXPECT_EQ(c.report.chains_exposed, 1u);
}

TEST(Convert, PrismsOnHexFaceFanAndHexTakesH1) {
  Mesh m = unit_hex();
  m.nodes.push_back({0, 0, 2});  // 8
  m.nodes.push_back({1, 0, 2});
  m.nodes.push_back({1, 1, 2});
  m.nodes.push_back({0, 1, 2});  // 11
  m.block(ElemType::Prism6).add({4, 5, 6, 8, 9, 10});
  m.block(ElemType::Prism6).add({4, 6, 7, 8, 10, 11});
  const auto c = convert_ok(m, exact());
  EXPECT_EQ(c.report.template_classes[1], 1u);
  EXPECT_EQ(c.report.prisms_fan, 2u);
  EXPECT_EQ(c.report.chains_nonconf_one, 2u);
  EXPECT_EQ(c.mesh.num_elements(ElemType::Prism6), 16u + 16u);  // 2 x 8, and H1's 16
  EXPECT_EQ(c.mesh.num_elements(ElemType::Hex8), 48u);
  EXPECT_EQ(c.report.t_faces, 1u);
}

// A row of hexes along y, each with two prisms on its top face: each takes H1 with the T face on
// top, a core along x and caps on the y faces, so neighbours put R caps on their shared face with
// parallel core axes. Suppression removes two 10-hex caps per shared face.
static Mesh h1_row(int count) {
  Mesh m;
  auto n = [count](int x, int y, int z) { return x + 2 * y + 2 * (count + 1) * z; };
  for (int z = 0; z < 3; ++z)
    for (int y = 0; y <= count; ++y)
      for (int x = 0; x < 2; ++x) m.nodes.push_back({double(x), double(y), double(z)});
  for (int y = 0; y < count; ++y) {
    m.block(ElemType::Hex8).add({n(0, y, 0), n(1, y, 0), n(1, y + 1, 0), n(0, y + 1, 0), n(0, y, 1), n(1, y, 1),
                                 n(1, y + 1, 1), n(0, y + 1, 1)});
    m.block(ElemType::Prism6).add({n(0, y, 1), n(1, y, 1), n(1, y + 1, 1), n(0, y, 2), n(1, y, 2), n(1, y + 1, 2)});
    m.block(ElemType::Prism6).add({n(0, y, 1), n(1, y + 1, 1), n(0, y + 1, 1), n(0, y, 2), n(1, y + 1, 2), n(0, y + 1, 2)});
  }
  return m;
}

TEST(Convert, CapsOnASharedFaceAreSuppressed) {
  const Mesh m = h1_row(2);
  ConvertOptions off = exact();
  off.suppress_caps = false;
  const auto a = convert_ok(m, off);
  EXPECT_EQ(a.report.template_classes[1], 2u);
  EXPECT_EQ(a.report.caps_suppressed, 0u);
  EXPECT_EQ(a.mesh.num_elements(ElemType::Hex8), 2u * 48u);
  EXPECT_EQ(a.mesh.num_elements(ElemType::Prism6), 2u * 16u + 4u * 8u);

  const auto b = convert_ok(m, exact());
  EXPECT_EQ(b.report.caps_suppressed, 1u);
  EXPECT_EQ(b.mesh.num_elements(ElemType::Hex8), 2u * 48u - 2u * 10u);
  EXPECT_EQ(b.mesh.num_elements(ElemType::Prism6), 2u * 16u + 4u * 8u);
  // Per cap: its 3 pipe nodes go, the face centre goes, and the 15 interior B-face and F-face
  // nodes of one side merge into the other's.
  EXPECT_EQ(a.mesh.nodes.size() - b.mesh.nodes.size(), 2u * 3u + 1u + 15u);
  EXPECT_NEAR(volume(b.mesh), 4.0, 1e-12);
  EXPECT_GT(b.report.output.min_sj[3], 0.0);
  EXPECT_GT(b.report.output.min_sj[2], 0.0);

  const auto c = convert_ok(m);  // smoothed
  EXPECT_EQ(c.report.caps_suppressed, 1u);
  EXPECT_NEAR(volume(c.mesh), 4.0, 1e-12);
  EXPECT_GE(std::min(c.report.output.min_sj[3], c.report.output.min_sj[2]),
            std::min(b.report.output.min_sj[3], b.report.output.min_sj[2]) - 1e-12);
  std::printf("  min SJ hex/prism: caps kept %.3f/%.3f, suppressed %.3f/%.3f, smoothed %.3f/%.3f\n",
              a.report.output.min_sj[3], a.report.output.min_sj[2], b.report.output.min_sj[3],
              b.report.output.min_sj[2], c.report.output.min_sj[3], c.report.output.min_sj[2]);
}

// The middle hex of three loses the caps on both of its (opposite) shared faces.
TEST(Convert, CapsOnBothSidesOfAHexAreSuppressed) {
  const auto c = convert_ok(h1_row(3), exact());
  EXPECT_EQ(c.report.caps_suppressed, 2u);
  EXPECT_EQ(c.mesh.num_elements(ElemType::Hex8), 3u * 48u - 4u * 10u);
  EXPECT_EQ(c.mesh.num_elements(ElemType::Prism6), 3u * 16u + 6u * 8u);
  EXPECT_NEAR(volume(c.mesh), 6.0, 1e-12);
  ConvertOptions off = exact();
  off.suppress_caps = false;
  EXPECT_EQ(convert_ok(h1_row(3), off).mesh.num_elements(ElemType::Hex8), 3u * 48u);
}

TEST(Convert, PyramidOnHexBecomesTwoFannedTets) {
  Mesh m = unit_hex();
  m.nodes.push_back({0.5, 0.5, 1.6});
  m.block(ElemType::Pyramid5).add({4, 5, 6, 7, 8});
  const auto c = convert_ok(m, exact());
  EXPECT_EQ(c.report.pyramids_split, 1u);
  EXPECT_EQ(c.report.template_classes[1], 1u);
  // Each tet has one fanned face (the hex's T face): its centre node goes by a 2-2 flip, 8 tets.
  EXPECT_EQ(c.mesh.num_elements(ElemType::Tet4), 16u);
  EXPECT_EQ(c.report.tets_8, 2u);
  EXPECT_EQ(c.report.tets_16, 0u);
  EXPECT_EQ(c.report.centre_nodes_removed, 2u);
  EXPECT_EQ(c.report.centre_nodes_removed_constrained, 2u);
  ConvertOptions keep = exact();
  keep.remove_centre_nodes = false;
  const auto k = convert_ok(m, keep);
  EXPECT_EQ(k.mesh.num_elements(ElemType::Tet4), 32u);
  EXPECT_EQ(k.report.tets_16, 2u);
  EXPECT_EQ(k.report.centre_nodes_removed, 0u);
  EXPECT_EQ(k.mesh.nodes.size(), c.mesh.nodes.size() + 2u);
  EXPECT_NEAR(volume(k.mesh), volume(c.mesh), 1e-12);
  EXPECT_EQ(c.mesh.num_elements(ElemType::Hex8), k.mesh.num_elements(ElemType::Hex8));
}

// Every combination of face patterns of one tet (each face Split4 or fanned from any of its three
// edges: 4^4 = 256): the split with the centre is always valid; the one without exists whenever
// all fan edges lie on one pair of opposite edges (one octahedron diagonal: 3 x 2^4 - 2 = 46
// combinations) and, through chained flips, for 158 in all. Every split fills the tet (volume),
// passes check and shows exactly the requested face patterns.
TEST(Convert, TetCentreRemovalByFlips) {
  using namespace hc::conv;
  for (const bool regular : {true, false}) {
    std::array<Vec3, 11> x;
    x[0] = {0, 0, 0};
    x[1] = {1, 0, 0};
    x[2] = regular ? Vec3{0.5, std::sqrt(3.0) / 2, 0} : Vec3{0.3, 0.9, 0.1};
    x[3] = regular ? Vec3{0.5, std::sqrt(3.0) / 6, std::sqrt(2.0 / 3.0)} : Vec3{0.6, 0.2, 0.8};
    for (int a = 0; a < 4; ++a)
      for (int b = a + 1; b < 4; ++b) x[static_cast<std::size_t>(kTetMid[a][b])] = (x[a] + x[b]) * 0.5;
    x[kTetCentroid] = (x[0] + x[1] + x[2] + x[3]) * 0.25;
    const double vol = tet_volume(x[0], x[1], x[2], x[3]);
    int feasible = 0, on_diagonal = 0;
    for (int code = 0; code < 256; ++code) {
      std::array<int, 4> fan;
      std::set<std::array<int, 3>> want;
      auto tri = [&](int a, int b, int c) {
        std::array<int, 3> t{a, b, c};
        std::sort(t.begin(), t.end());
        want.insert(t);
      };
      std::set<std::pair<int, int>> fan_edges;
      for (int f = 0; f < 4; ++f) {
        const int pick = (code >> (2 * f)) & 3;
        const auto& v = tables::kTetFaces[static_cast<std::size_t>(f)].v;
        fan[static_cast<std::size_t>(f)] = pick == 3 ? -1 : v[pick];
        if (pick == 3) {
          tri(v[0], kTetMid[v[0]][v[1]], kTetMid[v[0]][v[2]]);
          tri(v[1], kTetMid[v[1]][v[0]], kTetMid[v[1]][v[2]]);
          tri(v[2], kTetMid[v[2]][v[0]], kTetMid[v[2]][v[1]]);
          tri(kTetMid[v[0]][v[1]], kTetMid[v[1]][v[2]], kTetMid[v[2]][v[0]]);
        } else {
          const int y = v[pick], z = v[(pick + 1) % 3], xx = v[(pick + 2) % 3], M = kTetMid[z][xx];
          tri(M, xx, kTetMid[xx][y]);
          tri(M, kTetMid[xx][y], y);
          tri(M, y, kTetMid[y][z]);
          tri(M, kTetMid[y][z], z);
          fan_edges.insert({std::min(z, xx), std::max(z, xx)});
        }
      }
      // On one diagonal: the fan edges are a subset of one opposite pair.
      bool one_diagonal = false;
      for (const auto& pair : {std::set<std::pair<int, int>>{{0, 1}, {2, 3}}, std::set<std::pair<int, int>>{{0, 2}, {1, 3}},
                               std::set<std::pair<int, int>>{{0, 3}, {1, 2}}})
        one_diagonal = one_diagonal || std::includes(pair.begin(), pair.end(), fan_edges.begin(), fan_edges.end());
      auto verify = [&](const TetSplit& sp, const char* what) {
        Mesh m;
        m.nodes.assign(x.begin(), x.end());
        for (int k = 0; k < sp.count; ++k) {
          const auto& t = sp.tets[static_cast<std::size_t>(k)];
          m.block(ElemType::Tet4).add({t[0], t[1], t[2], t[3]});
        }
        const CheckReport chk = check_mesh(m);
        EXPECT_TRUE(chk.passed()) << what << " code " << code << ": " << format_check_report(chk);
        EXPECT_NEAR(volume(m), vol, 1e-12) << what << " code " << code;
        std::set<std::array<int, 3>> got;
        for (const auto& f : boundary_faces(m)) {
          std::array<int, 3> t{f.nodes[0], f.nodes[1], f.nodes[2]};
          std::sort(t.begin(), t.end());
          got.insert(t);
        }
        EXPECT_EQ(got, want) << what << " code " << code;
      };
      const TetSplit with = split_with_centre(fan, x);
      ASSERT_EQ(with.count, 16);
      EXPECT_GT(with.min_sj, 0.0);
      verify(with, "with centre");
      const TetSplit without = split_without_centre(fan, x, 0.2, with.min_sj);
      if (one_diagonal) {
        EXPECT_EQ(without.count, 8) << "code " << code;
        ++on_diagonal;
      }
      if (without.count == 8) {
        ++feasible;
        EXPECT_GE(without.min_sj, std::min(0.2, with.min_sj));
        verify(without, "without centre");
      }
    }
    EXPECT_EQ(on_diagonal, 46);
    std::printf("  %s tet: centre-free split for %d of 256 face-pattern combinations\n", regular ? "regular" : "irregular", feasible);
    EXPECT_EQ(feasible, 158) << (regular ? "regular" : "irregular") << " tet";
  }
}

namespace {
gen::HexDomOptions bare(int nx, int ny, int nz) {
  gen::HexDomOptions o;
  o.nx = nx, o.ny = ny, o.nz = nz;
  o.p_replace = 0;
  o.p_column = 0;
  return o;
}
}  // namespace

TEST(Convert, ChainWithAgreeingEndsFansThrough) {
  auto o = bare(1, 1, 1);
  o.chains = 1;
  o.chain_length = 2;
  o.chain_edge = 2;
  const auto c = convert_ok(gen::random_hexdom(o), exact());
  EXPECT_EQ(c.report.chains_nonconf_both, 1u);
  EXPECT_EQ(c.report.conflicts_resolved, 0u);
  EXPECT_EQ(c.report.prisms_fan, 2u);
}

TEST(Convert, ConflictingChainIsResolvedInOnePrism) {
  for (int e : {0, 1}) {
    auto o = bare(1, 1, 1);
    o.chains = 1;
    o.chain_length = 3;
    o.chain_edge = e;
    const auto c = convert_ok(gen::random_hexdom(o), exact());
    EXPECT_EQ(c.report.conflicts_resolved, 1u);
    // The split prism: 2 tets + 3 prisms (8 each, 4-split); the other two keep fans. Each tet
    // caps the chain with one fanned face, so it loses its centre node (8 tets, not 16).
    EXPECT_EQ(c.report.prisms_fan, 2u);
    EXPECT_EQ(c.report.prisms_split4, 3u);
    EXPECT_EQ(c.report.tets_8, 2u);
    EXPECT_EQ(c.report.tets_16, 0u);
    EXPECT_EQ(c.report.centre_nodes_removed_constrained, 2u);
    EXPECT_GT(c.report.output.min_sj[0], 0.0);
  }
}

TEST(Convert, ThreeSharedNodesWithTheDiagonalArePermitted) {
  auto o = bare(1, 1, 1);
  o.three_share = true;
  const auto c = convert_ok(gen::random_hexdom(o), exact());
  EXPECT_TRUE(c.report.legalised.empty());
  EXPECT_EQ(c.report.t_faces, 2u);  // the cell's top and the upper hex's bottom
}

// A T cap can face another T cap only across a three-node contact (a fully shared quad is
// always R on both sides): here the lower hex's T top and the upper hex's T bottom share the
// triangle a-b-c, and the other halves meet a tet. The caps are not mirror images across one
// face, so they must stay: suppression finds no pair and changes nothing.
TEST(Convert, TCapsFacingAcrossAThreeNodeContactAreKept) {
  auto o = bare(1, 1, 1);
  o.three_share = true;
  const Mesh m = gen::random_hexdom(o);
  const auto on = convert_ok(m, exact());
  ConvertOptions no_caps = exact();
  no_caps.suppress_caps = false;
  const auto off = convert_ok(m, no_caps);
  EXPECT_EQ(on.report.template_classes[1], 2u);  // both hexes H1, each with its T cap on the contact
  FacePatterns top{}, bottom{};
  top[1] = FacePattern::Tri;
  bottom[0] = FacePattern::Tri;
  for (const auto& [p, f] : {std::pair{top, 1}, std::pair{bottom, 0}}) {
    const HexTemplate& t = hex_template(p);
    std::size_t prisms = 0, hexes = 0;
    for (const ElemRef& r : t.cap_elements[static_cast<std::size_t>(f)])
      (t.blocks[r.block].type == ElemType::Prism6 ? prisms : hexes)++;
    EXPECT_EQ(prisms, 16u);  // a T cap: 16 prisms + 2 hexes
    EXPECT_EQ(hexes, 2u);
  }
  EXPECT_EQ(on.report.caps_suppressed, 0u);
  EXPECT_TRUE(on.mesh.nodes == off.mesh.nodes);
  ASSERT_EQ(on.mesh.blocks.size(), off.mesh.blocks.size());
  for (std::size_t b = 0; b < on.mesh.blocks.size(); ++b) EXPECT_EQ(on.mesh.blocks[b].conn, off.mesh.blocks[b].conn);
}

TEST(Convert, Fig18IsLegalisedOrRefused) {
  auto o = bare(2, 1, 1);
  o.fig18 = true;
  const Mesh m = gen::random_hexdom(o);
  const auto c = convert_ok(m, exact());
  ASSERT_FALSE(c.report.legalised.empty());
  EXPECT_NE(c.report.legalised.front().rule.find("Fig. 18"), std::string::npos);
  ConvertOptions strict = exact();
  strict.legalise = false;
  try {
    convert_mesh(m, strict);
    FAIL() << "expected a refusal";
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), ErrorKind::BadInput);
    EXPECT_NE(std::string(e.what()).find("Fig. 18"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("elements 0, 2"), std::string::npos) << e.what();
  }
}

TEST(Convert, PrismQuadTouchingTrianglesIsLegalised) {
  // Two prisms (z axis) next to a six-tet cell: the prism quad on x = 1 meets two triangles.
  Mesh m;
  for (int k = 0; k <= 1; ++k)
    for (int j = 0; j <= 1; ++j)
      for (int i = 0; i <= 2; ++i) m.nodes.push_back({double(i), double(j), double(k)});
  auto id = [](int i, int j, int k) { return (k * 2 + j) * 3 + i; };
  const std::int32_t a[8] = {id(0, 0, 0), id(1, 0, 0), id(1, 1, 0), id(0, 1, 0), id(0, 0, 1), id(1, 0, 1), id(1, 1, 1), id(0, 1, 1)};
  const std::int32_t b[8] = {id(1, 0, 0), id(2, 0, 0), id(2, 1, 0), id(1, 1, 0), id(1, 0, 1), id(2, 0, 1), id(2, 1, 1), id(1, 1, 1)};
  m.block(ElemType::Prism6).add({a[0], a[1], a[2], a[4], a[5], a[6]});
  m.block(ElemType::Prism6).add({a[0], a[2], a[3], a[4], a[6], a[7]});
  static constexpr int K[6][4] = {{0, 1, 2, 6}, {0, 2, 3, 6}, {0, 3, 7, 6}, {0, 7, 4, 6}, {0, 4, 5, 6}, {0, 5, 1, 6}};
  for (const auto& t : K) m.block(ElemType::Tet4).add({b[t[0]], b[t[1]], b[t[2]], b[t[3]]});
  const auto c = convert_ok(m, exact());
  // The touching prism is split into tets; then its partner's quad meets triangles too.
  ASSERT_EQ(c.report.legalised.size(), 2u);
  EXPECT_EQ(c.report.legalised[0].elements, std::vector<std::int32_t>{0});
  EXPECT_EQ(c.report.legalised[1].elements, std::vector<std::int32_t>{1});
  EXPECT_EQ(c.mesh.num_elements(ElemType::Hex8), 0u);
}

TEST(Convert, MixedJacobiansAreRefusedInsideOutIsFlipped) {
  Mesh bad = unit_hex();
  std::swap(bad.blocks[0].conn[0], bad.blocks[0].conn[1]);
  try {
    convert_mesh(bad, exact());
    FAIL() << "expected a refusal";
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), ErrorKind::BadInput);
    EXPECT_NE(std::string(e.what()).find("inverted element"), std::string::npos) << e.what();
  }
  Mesh flipped = unit_hex();
  auto& conn = flipped.blocks[0].conn;
  std::swap(conn[1], conn[3]);
  std::swap(conn[5], conn[7]);
  const auto c = convert_ok(flipped, exact());
  EXPECT_EQ(c.report.legalised.size(), 1u);
  EXPECT_EQ(c.mesh.num_elements(ElemType::Hex8), 8u);
}

TEST(Convert, OutputDoesNotDependOnThreads) {
  gen::HexDomOptions o;
  o.nx = o.ny = o.nz = 5;
  o.jitter = 0.15;
  o.p_replace = 0.35;
  o.chains = 2;
  o.seed = 7;
  const Mesh m = gen::random_hexdom(o);
  ConvertOptions a, b;
  a.threads = 1;
  b.threads = 2;
  const Mesh x = convert_mesh(m, a), y = convert_mesh(m, b);
  ASSERT_EQ(x.nodes.size(), y.nodes.size());
  EXPECT_TRUE(x.nodes == y.nodes);
  ASSERT_EQ(x.blocks.size(), y.blocks.size());
  for (std::size_t i = 0; i < x.blocks.size(); ++i) EXPECT_EQ(x.blocks[i].conn, y.blocks[i].conn);
}

TEST(Convert, SmoothingNeverLowersTheMinimumAndKeepsVolume) {
  gen::HexDomOptions o;
  o.nx = o.ny = o.nz = 4;
  o.jitter = 0.2;
  o.p_replace = 0.4;
  o.seed = 11;
  const Mesh m = gen::random_hexdom(o);
  ConvertReport r0, r1;
  const Mesh a = convert_mesh(m, exact(), &r0);
  const Mesh b = convert_mesh(m, {}, &r1);
  EXPECT_EQ(conformity_problem(b), "");
  for (int k : {0, 2, 3})
    if (r0.output.elements[k]) {
      EXPECT_GE(r1.output.min_sj[k] + 1e-12, std::min({r0.output.min_sj[0], r0.output.min_sj[2], r0.output.min_sj[3]}));
    }
  EXPECT_NEAR(volume(b), volume(a), 1e-9 * volume(a));
  EXPECT_GT(r1.smooth_moves, 0u);
}

// smooth_interior() itself: a 3x3x3 hex block whose 8 interior nodes are pushed towards one
// corner (still valid) and whose boundary has a poor element too. Only the interior nodes move,
// the minimum scaled Jacobian rises, nothing inverts, the boundary is bit-identical, and the
// result is the same on one thread and on several.
TEST(Convert, SmoothingMovesOnlyInteriorNodesAndRaisesTheMinimum) {
  auto block = [] {
    Mesh m;
    auto id = [](int i, int j, int k) { return (k * 4 + j) * 4 + i; };
    for (int k = 0; k <= 3; ++k)
      for (int j = 0; j <= 3; ++j)
        for (int i = 0; i <= 3; ++i) {
          Vec3 p{double(i), double(j), double(k)};
          const bool interior = i > 0 && i < 3 && j > 0 && j < 3 && k > 0 && k < 3;
          if (interior) p = p + Vec3{-0.3, -0.25, -0.35} + Vec3{0.05 * i, 0.02 * j, -0.04 * k} * (i + j + k - 3);
          if (i == 1 && j == 0 && k == 0) p.x = 0.35;  // a boundary node making a poor boundary hex
          m.nodes.push_back(p);
        }
    for (int k = 0; k < 3; ++k)
      for (int j = 0; j < 3; ++j)
        for (int i = 0; i < 3; ++i)
          m.block(ElemType::Hex8).add({id(i, j, k), id(i + 1, j, k), id(i + 1, j + 1, k), id(i, j + 1, k), id(i, j, k + 1),
                                       id(i + 1, j, k + 1), id(i + 1, j + 1, k + 1), id(i, j + 1, k + 1)});
    return m;
  };
  const Mesh before = block();
  Mesh a = block(), b = block();
  conv::SmoothStats sa, sb;
  {
    tbb::global_control one(tbb::global_control::max_allowed_parallelism, 1);
    sa = conv::smooth_interior(a);
  }
  {
    tbb::global_control two(tbb::global_control::max_allowed_parallelism, 2);
    sb = conv::smooth_interior(b);
  }
  EXPECT_TRUE(a.nodes == b.nodes);
  EXPECT_EQ(sa.moves, sb.moves);
  EXPECT_GT(sa.moves, 0u);
  // Candidates: the interior nodes with an element below the bar (min SJ + 0.2 here); never a boundary node.
  std::set<std::int32_t> boundary;
  for (const auto& f : boundary_faces(before))
    for (int k = 0; k < f.size; ++k) boundary.insert(f.nodes[k]);
  const conv::SmoothOptions so;
  const double bar = std::min(so.cap, std::max(so.target, sa.min_sj_before + so.focus));
  std::set<std::int32_t> expected;
  for (std::size_t e = 0; e < before.blocks[0].size(); ++e) {
    const auto el = before.blocks[0].element(e);
    if (min_scaled_jacobian(ElemType::Hex8, el, before.nodes) >= bar) continue;
    for (auto v : el)
      if (!boundary.count(v)) expected.insert(v);
  }
  EXPECT_EQ(sa.candidates, expected.size());
  EXPECT_GE(expected.size(), 1u);
  EXPECT_GT(sa.min_sj_after, sa.min_sj_before + 0.05);
  EXPECT_NEAR(sa.min_sj_before, mesh_stats(before).min_sj[3], 1e-12);
  EXPECT_NEAR(sa.min_sj_after, mesh_stats(a).min_sj[3], 1e-12);
  std::size_t moved_interior = 0;
  for (std::size_t v = 0; v < before.nodes.size(); ++v) {
    if (boundary.count(static_cast<std::int32_t>(v))) EXPECT_TRUE(a.nodes[v] == before.nodes[v]) << "boundary node " << v;
    else moved_interior += a.nodes[v] == before.nodes[v] ? 0 : 1;
  }
  EXPECT_GT(moved_interior, 0u);
  EXPECT_TRUE(check_mesh(a).passed());
  EXPECT_NEAR(volume(a), volume(before), 1e-12);
  std::printf("  min SJ %.3f -> %.3f, %zu moves\n", sa.min_sj_before, sa.min_sj_after, sa.moves);
}

// 200 seeded cases by default; HC_RANDOM_CASES=1000 (the `full` label) runs more.
TEST(ConvertRandom, AdmissibleConvertInadmissibleRefused) {
  const char* env = std::getenv("HC_RANDOM_CASES");
  const int cases = env ? std::atoi(env) : 200;
  std::map<std::string, int> count;
  for (int s = 0; s < cases; ++s) {
    std::mt19937_64 pick(static_cast<std::uint64_t>(s) * 7919u + 13u);
    gen::HexDomOptions o;
    o.seed = static_cast<std::uint64_t>(s) + 1;
    o.nx = 2 + static_cast<int>(pick() % 4);
    o.ny = 2 + static_cast<int>(pick() % 4);
    o.nz = 1 + static_cast<int>(pick() % 4);
    o.jitter = (pick() % 2) ? 0.0 : 0.18;
    o.p_replace = 0.1 + 0.1 * static_cast<double>(pick() % 5);
    o.p_column = (pick() % 3 == 0) ? 0.2 : 0.0;
    o.chains = static_cast<int>(pick() % 3);
    o.three_share = pick() % 4 == 0;
    o.fig18 = pick() % 5 == 0;
    o.pyramids = pick() % 3 == 0;
    o.flip_one = pick() % 10 == 0;
    o.break_one = pick() % 12 == 0;
    const bool legalise = pick() % 6 != 0;
    gen::HexDomInfo info;
    const Mesh m = gen::random_hexdom(o, &info);
    const bool legalisable = info.fig18 || info.prism_quad_contact || info.flipped;
    const bool must_refuse = info.unlegalisable || (!legalise && legalisable);
    ConvertOptions opt;
    opt.legalise = legalise;
    opt.smooth = s % 2 == 0;
    opt.threads = 1 + s % 2;
    ConvertReport rep;
    try {
      const Mesh out = convert_mesh(m, opt, &rep);
      ASSERT_FALSE(must_refuse) << "seed " << s << ": converted an input that breaks a rule";
      ASSERT_EQ(conformity_problem(out), "") << "seed " << s;
      const CheckReport chk = check_mesh(out);
      ASSERT_TRUE(chk.passed()) << "seed " << s << ": " << format_check_report(chk);
      ASSERT_NEAR(volume(out), volume(m) + rep.non_planar_volume_change, 1e-9 * volume(m)) << "seed " << s;
      ASSERT_TRUE(boundary_kept(m, out)) << "seed " << s;
      ++count[rep.legalised.empty() ? "converted" : "converted after legalisation"];
      if (rep.conflicts_resolved) ++count["  with a chain conflict resolved"];
      if (rep.chains_nonconf_both) ++count["  with a chain between two non-conformal faces"];
      if (rep.chains_nonconf_one) ++count["  with a chain on one non-conformal face"];
      if (rep.pyramids_split) ++count["  with pyramids split"];
      if (rep.caps_suppressed) ++count["  with caps suppressed"];
      if (rep.centre_nodes_removed_constrained) ++count["  with tet centre nodes removed at fanned faces"];
      if (rep.tets_16) ++count["  with tet centre nodes kept"];
      std::size_t nontrivial = 0;
      for (int k = 1; k < 9; ++k) nontrivial += rep.template_classes[k];
      if (nontrivial) ++count["  with non-trivial templates"];
    } catch (const Error& e) {
      ASSERT_TRUE(must_refuse) << "seed " << s << ": refused an admissible input: " << e.what();
      ASSERT_EQ(e.kind(), ErrorKind::BadInput) << "seed " << s << ": " << e.what();
      ASSERT_NE(std::string(e.what()).find("section-4"), std::string::npos) << e.what();
      ++count[info.unlegalisable ? "refused: inverted element" : "refused: legalisation off"];
    }
  }
  for (const auto& [k, v] : count) std::printf("  %-48s %d\n", k.c_str(), v);
}

// The CLI contract: exit codes, the message naming rule and elements, the report file.
#include <filesystem>
#include <fstream>

#include <nlohmann/json.hpp>

#include "io/mesh_io.h"

namespace {
int run(const std::string& args, std::string* err = nullptr) {
  const std::string log = std::string(HC_TEST_TMP) + "/convert_cli.log";
  const int rc = std::system((std::string(HC_EXE) + " " + args + " > " + log + ".out 2> " + log).c_str());
  if (err) {
    std::ifstream f(log);
    *err = std::string(std::istreambuf_iterator<char>(f), {});
  }
  return WEXITSTATUS(rc);
}
}  // namespace

TEST(ConvertCli, ConvertsRefusesAndReports) {
  const std::string dir = std::string(HC_TEST_TMP) + "/convert_cli";
  std::filesystem::create_directories(dir);
  gen::HexDomOptions o;
  o.nx = o.ny = o.nz = 3;
  o.p_replace = 0.4;
  o.chains = 1;
  o.pyramids = true;
  o.seed = 3;
  write_mesh(dir + "/in.vtu", gen::random_hexdom(o));
  std::string err;
  ASSERT_EQ(run("convert " + dir + "/in.vtu -o " + dir + "/out.inp --report " + dir + "/r.json --threads 1", &err), 0) << err;
  const Mesh out = read_mesh(dir + "/out.inp");
  EXPECT_EQ(out.num_elements(ElemType::Pyramid5), 0u);
  EXPECT_EQ(conformity_problem(out), "");
  std::ifstream rf(dir + "/r.json");
  const auto j = nlohmann::json::parse(rf);
  EXPECT_EQ(j["output"]["elements"].get<std::size_t>(), out.num_elements());
  EXPECT_TRUE(j.contains("templates"));
  EXPECT_LT(j["volume"]["relative_error"].get<double>(), 1e-9);

  auto bad = o;
  bad.break_one = true;
  write_mesh(dir + "/bad.vtu", gen::random_hexdom(bad));
  EXPECT_EQ(run("convert " + dir + "/bad.vtu -o " + dir + "/bad_out.vtu", &err), 2);
  EXPECT_NE(err.find("inverted element"), std::string::npos) << err;
  EXPECT_NE(err.find("elements "), std::string::npos) << err;
  EXPECT_FALSE(std::filesystem::exists(dir + "/bad_out.vtu"));

  auto f18 = gen::HexDomOptions{};
  f18.nx = 2, f18.ny = 1, f18.nz = 1, f18.p_replace = 0, f18.p_column = 0, f18.fig18 = true;
  write_mesh(dir + "/f18.vtu", gen::random_hexdom(f18));
  EXPECT_EQ(run("convert " + dir + "/f18.vtu -o " + dir + "/f18_out.vtu --no-legalise", &err), 2);
  EXPECT_NE(err.find("Fig. 18"), std::string::npos) << err;
  EXPECT_EQ(run("convert " + dir + "/f18.vtu -o " + dir + "/f18_out.vtu --no-smooth --no-centre-removal", &err), 0) << err;
  EXPECT_EQ(run("convert " + dir + "/missing.vtu -o " + dir + "/x.vtu", &err), 2);
}

TEST(Convert, RegionsFollowTheirElementsAndQuadraticInputIsLinearised) {
  Mesh m = unit_hex();
  for (int k = 0; k < 4; ++k) m.nodes.push_back({double(k % 2), double(k / 2), 2.0});  // 8..11 above 4..7
  m.blocks[0].region = {3};
  m.block(ElemType::Hex8).add({4, 5, 6, 7, 8, 9, 11, 10}, 5);
  const auto c = convert_ok(m, exact());
  ASSERT_TRUE(c.mesh.has_regions());
  std::map<std::int32_t, std::size_t> per_region;
  for (auto r : c.mesh.blocks[0].region) ++per_region[r];
  EXPECT_EQ(per_region[3], 8u);
  EXPECT_EQ(per_region[5], 8u);

  Mesh q;
  q.nodes = unit_hex().nodes;
  std::vector<std::int32_t> conn = {0, 1, 2, 3, 4, 5, 6, 7};
  for (const auto& e : tables::kHexEdges) {
    q.nodes.push_back((q.nodes[e[0]] + q.nodes[e[1]]) * 0.5);
    conn.push_back(static_cast<std::int32_t>(q.nodes.size() - 1));
  }
  q.block(ElemType::Hex20).add(conn);
  ConvertReport r;
  const Mesh out = convert_mesh(q, exact(), &r);
  EXPECT_EQ(r.input.quadratic_elements, 1u);
  EXPECT_EQ(out.num_elements(ElemType::Hex8), 8u);
  EXPECT_EQ(out.nodes.size(), 27u);
}

// The statistics' bounded minimum skips elements certified above the running minimum: the same
// figure, bit for bit, as folding fast_min_sj over every element (on a mixed converted mesh).
TEST(ConvertStats, BoundedElementMinimumIsBitIdentical) {
  gen::HexDomOptions o;
  o.nx = o.ny = o.nz = 5;
  o.jitter = 0.2;
  o.pyramids = true;
  o.seed = 3;
  const Mesh in = gen::random_hexdom(o);
  ConvertOptions opt;
  opt.smooth = false;
  const Mesh out = convert_mesh(in, opt);
  const auto bits = [](double v) { return std::bit_cast<std::uint64_t>(v); };
  for (const Mesh* m : {&in, &out})
    for (const auto& b : m->blocks) {
      const auto npe = static_cast<std::size_t>(nodes_per_element(b.type));
      double full = 1, bounded = 1;
      for (std::size_t i = 0; i < b.size(); ++i) {
        const std::int32_t* n = b.conn.data() + i * npe;
        full = std::min(full, conv::fast_min_sj(b.type, n, m->nodes.data()));
        bounded = conv::min_with_fast_sj(b.type, n, m->nodes.data(), bounded);
        EXPECT_EQ(bits(full), bits(bounded)) << to_string(b.type) << " " << i;
        for (double q : {0.0, 0.2, 0.9, full})  // any bound, not only the running minimum
          EXPECT_EQ(bits(conv::min_with_fast_sj(b.type, n, m->nodes.data(), q)),
                    bits(std::min(q, conv::fast_min_sj(b.type, n, m->nodes.data()))));
      }
    }
}
