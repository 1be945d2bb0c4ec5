// Recombination of tets into hexes and prisms, and the section-4 requirement checker, on inputs
// whose answer is known (structured cubes, a prism) or measured (a jittered lattice from TetGen).
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <map>
#include <set>

#include "convert/apply_templates.h"
#include "hexdom_requirements.h"
#include "mesh/element_tables.h"
#include "mesh/geometry.h"
#include "recombine.h"
#include "sample_tet_meshes.h"
#include "util/error.h"

using namespace hc;

namespace {

double total_volume(const Mesh& m) {
  double v = 0;
  for (const auto& b : m.blocks)
    for (std::size_t i = 0; i < b.size(); ++i) v += element_volume(b.type, b.element(i), m.nodes);
  return v;
}

// Everything a recombined mesh must satisfy: only hex8/prism6/tet4 on the input nodes, nothing
// inverted, no section-4 violation, and the volume of the tets exactly. A quad shared by two
// elements is one bilinear surface, so it leaves no gap; a quad that is not leaves a gap against
// the triangles beside it of half the tet its corners span, signed by the diagonal on its side
// (the one the tets touching it use, else the input's). The identity holds to rounding.
void expect_valid_recombination(const Mesh& in, const Mesh& out, double min_sj = 0.3) {
  ASSERT_EQ(out.nodes, in.nodes);
  using Key3 = std::array<std::int32_t, 3>;
  const auto key3 = [](std::int32_t a, std::int32_t b, std::int32_t c) {
    Key3 k{a, b, c};
    std::sort(k.begin(), k.end());
    return k;
  };
  std::set<Key3> in_tris;
  for (std::size_t i = 0; i < in.blocks[0].size(); ++i) {
    const auto t = in.blocks[0].element(i);
    for (int s = 0; s < 4; ++s) in_tris.insert(key3(t[(s + 1) % 4], t[(s + 2) % 4], t[(s + 3) % 4]));
  }
  // Output triangle faces (outward) by node set, and output quads by node set.
  std::map<Key3, std::vector<Key3>> out_tris;
  std::map<std::array<std::int32_t, 4>, int> out_quads;
  for (const auto& b : out.blocks)
    for (std::size_t i = 0; i < b.size(); ++i)
      for (const auto& f : element_table(b.type).faces) {
        const auto e = b.element(i);
        if (f.size == 3) {
          out_tris[key3(e[f.v[0]], e[f.v[1]], e[f.v[2]])].push_back({e[f.v[0]], e[f.v[1]], e[f.v[2]]});
        } else {
          std::array<std::int32_t, 4> k{e[f.v[0]], e[f.v[1]], e[f.v[2]], e[f.v[3]]};
          std::sort(k.begin(), k.end());
          ++out_quads[k];
        }
      }
  // Does an unshared output triangle touch the quad (p cyclic, outward) on the half without corner k?
  const auto touched = [&](const std::int32_t* p, int k) {
    const std::int32_t a = p[(k + 1) % 4], b = p[(k + 2) % 4], c = p[(k + 3) % 4];
    const auto it = out_tris.find(key3(a, b, c));
    if (it == out_tris.end() || it->second.size() != 1) return false;
    const Key3& t = it->second[0];
    int j = 0;
    while (t[static_cast<std::size_t>(j)] != a) ++j;
    return t[static_cast<std::size_t>((j + 1) % 3)] == c;  // wound the other way
  };
  double corrected = 0;
  for (const auto& b : out.blocks) {
    ASSERT_TRUE(b.type == ElemType::Hex8 || b.type == ElemType::Prism6 || b.type == ElemType::Tet4) << to_string(b.type);
    for (std::size_t i = 0; i < b.size(); ++i) {
      const auto e = b.element(i);
      for (std::int32_t n : e) ASSERT_TRUE(n >= 0 && n < static_cast<std::int32_t>(in.nodes.size()));
      if (b.type == ElemType::Tet4) {
        EXPECT_GT(element_volume(b.type, e, out.nodes), 0);
      } else {
        EXPECT_GE(min_scaled_jacobian(b.type, e, out.nodes), min_sj) << to_string(b.type) << " " << i;
      }
      double v = element_volume(b.type, e, out.nodes);
      for (const auto& f : element_table(b.type).faces) {
        if (f.size != 4) continue;
        const std::int32_t q[4] = {e[f.v[0]], e[f.v[1]], e[f.v[2]], e[f.v[3]]};
        std::array<std::int32_t, 4> k{q[0], q[1], q[2], q[3]};
        std::sort(k.begin(), k.end());
        if (out_quads[k] == 2) continue;
        const bool in02 = in_tris.count(key3(q[0], q[1], q[2])) && in_tris.count(key3(q[0], q[2], q[3]));
        const bool in13 = in_tris.count(key3(q[1], q[2], q[3])) && in_tris.count(key3(q[1], q[3], q[0]));
        ASSERT_TRUE(in02 || in13) << "a quad face that is not two input triangles";
        const bool t02 = touched(q, 3) || touched(q, 1), t13 = touched(q, 0) || touched(q, 2);
        ASSERT_FALSE(t02 && t13);
        ASSERT_TRUE(t02 || t13 || in02 != in13) << "cannot tell the diagonal of a quad";
        const bool d02 = t02 || (!t13 && in02);
        const Vec3 p[4] = {out.nodes[q[0]], out.nodes[q[1]], out.nodes[q[2]], out.nodes[q[3]]};
        v -= d02 ? tet_volume(p[0], p[1], p[2], p[3]) / 2 : tet_volume(p[1], p[2], p[3], p[0]) / 2;
      }
      corrected += v;
    }
  }
  const double vin = total_volume(in);
  EXPECT_NEAR(corrected, vin, 1e-12 * vin);
  const auto viol = find_requirement_violations(out);
  EXPECT_TRUE(viol.empty()) << viol.size() << " violations, first: " << viol.front().message;
}

Mesh recombined(const Mesh& in, RecombineReport& rep, const RecombineOptions& opt = {}) {
  Mesh out = recombine(in, opt, &rep);
  expect_valid_recombination(in, out, opt.min_scaled_jacobian);
  return out;
}

}  // namespace

TEST(Recombine, CubeOfFiveTetsIsOneHex) {
  const Mesh in = structured_tet_block(1, 1, 1, CubeSplit::Five);
  ASSERT_EQ(in.num_elements(ElemType::Tet4), 5u);
  RecombineReport rep;
  const Mesh out = recombined(in, rep);
  EXPECT_EQ(out.num_elements(), 1u);
  EXPECT_EQ(out.num_elements(ElemType::Hex8), 1u);
  EXPECT_DOUBLE_EQ(rep.hex_volume_ratio, 1.0);
  EXPECT_NEAR(total_volume(out), 1.0, 1e-14);
}

TEST(Recombine, CubeOfSixTetsIsOneHex) {
  const Mesh in = structured_tet_block(1, 1, 1, CubeSplit::Six);
  ASSERT_EQ(in.num_elements(ElemType::Tet4), 6u);
  RecombineReport rep;
  const Mesh out = recombined(in, rep);
  EXPECT_EQ(out.num_elements(), 1u);
  EXPECT_EQ(out.num_elements(ElemType::Hex8), 1u);
}

TEST(Recombine, CubeOfSixTetsViaPrismPairs) {
  // The paper's route: tets -> prisms -> pairs of prisms -> hexes.
  const Mesh in = structured_tet_block(1, 1, 1, CubeSplit::Six);
  RecombineOptions opt;
  opt.direct_hexes = false;
  RecombineReport rep;
  const Mesh out = recombined(in, rep, opt);
  EXPECT_EQ(out.num_elements(ElemType::Hex8), 1u);
  EXPECT_EQ(rep.hexes_from_prism_pairs, 1u);
  EXPECT_EQ(rep.hexes_from_tet_groups, 0u);
}

TEST(Recombine, ThreeTetsFormingAPrismArePrism) {
  Mesh in;
  in.nodes = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}, {1, 0, 1}, {0, 1, 1}};
  // The standard split: (0,1,2,3), (1,2,3,4), (2,3,4,5).
  in.block(ElemType::Tet4).add({0, 1, 2, 3});
  in.block(ElemType::Tet4).add({1, 2, 4, 3});
  in.block(ElemType::Tet4).add({2, 3, 4, 5});
  for (std::size_t i = 0; i < 3; ++i) {
    auto t = in.blocks[0].element(i);
    if (tet_volume(in.nodes[t[0]], in.nodes[t[1]], in.nodes[t[2]], in.nodes[t[3]]) < 0) std::swap(t[2], t[3]);
  }
  RecombineReport rep;
  const Mesh out = recombined(in, rep);
  EXPECT_EQ(out.num_elements(), 1u);
  EXPECT_EQ(out.num_elements(ElemType::Prism6), 1u);
  EXPECT_NEAR(total_volume(out), 0.5, 1e-14);
  RecombineOptions no_prisms;
  no_prisms.make_prisms = false;
  const Mesh tets_only = recombined(in, rep, no_prisms);
  EXPECT_EQ(tets_only.num_elements(ElemType::Tet4), 3u);
}

TEST(Recombine, StructuredBlocksComeBackAsAllHexes) {
  for (CubeSplit split : {CubeSplit::Six, CubeSplit::Five}) {
    const Mesh in = structured_tet_block(5, 4, 3, split);
    RecombineReport rep;
    const Mesh out = recombined(in, rep);
    EXPECT_EQ(out.num_elements(), 60u);
    EXPECT_EQ(out.num_elements(ElemType::Hex8), 60u);
    EXPECT_DOUBLE_EQ(rep.hex_volume_ratio, 1.0);
    EXPECT_NEAR(total_volume(out), 60.0, 1e-11);  // all faces planar: conserved without correction
  }
}

TEST(Recombine, JitteredLatticeFromTetGen) {
  // 10x10x10 cells, points moved by up to a fraction of a cell, TetGen's Delaunay tets. Measured
  // hex volume ratios with the default limits (50 degree warp): 1.000 (jitter 0.10), 1.000 (0.15),
  // 0.968 (0.20); the floors leave a margin for TetGen's tie-breaking.
  const std::pair<double, double> cases[] = {{0.10, 0.99}, {0.15, 0.99}, {0.20, 0.93}};
  for (const auto& [jitter, floor] : cases) {
    const Mesh in = jittered_lattice_tets(10, 10, 10, jitter, 7);
    RecombineReport rep;
    const Mesh out = recombined(in, rep);
    std::printf("lattice 10^3 jitter %.2f: %zu tets -> %zu hexes %zu prisms %zu tets; volume hex %.3f prism %.3f tet %.3f\n",
                jitter, rep.input_tets, rep.hexes, rep.prisms, rep.tets, rep.hex_volume_ratio, rep.prism_volume_ratio,
                rep.tet_volume_ratio);
    EXPECT_GE(rep.hex_volume_ratio, floor) << "jitter " << jitter;
  }
}

// Hexes of the output below min_sj that the conversion would read as having three or more
// triangular (T) faces: tets across them.
std::size_t poor_hexes_among_tets(const Mesh& m, double min_sj) {
  const conv::WorkMesh w = conv::to_work_mesh(m);
  const conv::FaceAnalysis fa = conv::assign_face_patterns(w);
  std::size_t poor = 0;
  for (std::size_t c = 0; c < w.cells.size(); ++c) {
    if (w.cells[c].type != ElemType::Hex8 || min_scaled_jacobian(ElemType::Hex8, w.cells[c].nodes(), w.nodes) >= min_sj)
      continue;
    const FacePatterns p = conv::hex_face_patterns(fa, c);
    poor += std::count(p.begin(), p.end(), FacePattern::Tri) >= 3;
  }
  return poor;
}

TEST(Recombine, PoorHexesAmongTetsAreGivenBack) {
  // A lattice jittered by 30% of a cell: some hexes of 0.3-0.45 end with tets across three or more
  // faces, which the conversion would fill with caps and cores far worse than the hex.
  const Mesh in = jittered_lattice_tets(8, 8, 8, 0.30, 11);
  RecombineOptions off;
  off.among_tets_min_scaled_jacobian = 0;
  RecombineReport rep_off, rep;
  const Mesh kept = recombined(in, rep_off, off);
  EXPECT_EQ(rep_off.hexes_among_tets_dropped, 0u);
  const double bound = RecombineOptions{}.among_tets_min_scaled_jacobian;
  EXPECT_GT(poor_hexes_among_tets(kept, bound), 0u);
  const Mesh out = recombined(in, rep);
  EXPECT_GT(rep.hexes_among_tets_dropped, 0u);
  EXPECT_EQ(poor_hexes_among_tets(out, bound), 0u);
  EXPECT_LT(rep.hexes, rep_off.hexes);
}

TEST(Recombine, FlatTetBetweenTwoHexesIsAbsorbed) {
  // Two cubes stacked; their common face is split one way below and the other way above, with the
  // flat tet on its four nodes between (the face is slightly warped so that it has volume).
  Mesh in;
  for (int k = 0; k <= 2; ++k)
    for (int j = 0; j <= 1; ++j)
      for (int i = 0; i <= 1; ++i) in.nodes.push_back({double(i), double(j), k + (k == 1 && i != j ? 0.05 : 0.0)});
  const auto id = [](int i, int j, int k) { return i + 2 * (j + 2 * k); };
  auto& t = in.block(ElemType::Tet4);
  const auto add = [&](std::int32_t a, std::int32_t b, std::int32_t c, std::int32_t d) {
    if (tet_volume(in.nodes[a], in.nodes[b], in.nodes[c], in.nodes[d]) < 0) std::swap(c, d);
    t.add({a, b, c, d});
  };
  const int axes[6][3] = {{1, 2, 4}, {1, 4, 2}, {2, 1, 4}, {2, 4, 1}, {4, 1, 2}, {4, 2, 1}};
  for (int k = 0; k < 2; ++k)
    for (const auto& a : axes) {
      // Lower cube: Kuhn split along (0,0,0)-(1,1,1); upper cube mirrored in x.
      const auto c = [&](int bits) {
        const int x = bits & 1;
        return id(k == 0 ? x : 1 - x, (bits >> 1) & 1, k + ((bits >> 2) & 1));
      };
      add(c(0), c(a[0]), c(a[0] | a[1]), c(7));
    }
  add(id(0, 0, 1), id(1, 0, 1), id(1, 1, 1), id(0, 1, 1));
  ASSERT_EQ(t.size(), 13u);
  RecombineReport rep;
  const Mesh out = recombined(in, rep);
  EXPECT_EQ(out.num_elements(ElemType::Hex8), 2u);
  EXPECT_EQ(out.num_elements(), 2u);
}

TEST(Recombine, RegionsAreNeverMixed) {
  Mesh in = structured_tet_block(2, 1, 1, CubeSplit::Six);
  auto& b = in.blocks[0];
  b.region.assign(b.size(), 1);
  for (std::size_t i = 0; i < 3; ++i) b.region[i] = 2;  // half of the first cube elsewhere
  RecombineReport rep;
  const Mesh out = recombined(in, rep);
  EXPECT_EQ(out.num_elements(ElemType::Hex8), 1u);
  for (const auto& ob : out.blocks) EXPECT_EQ(ob.region.size(), ob.size());
}

TEST(Recombine, RefusesWhatIsNotATetMesh) {
  Mesh in;
  in.nodes = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
  in.block(ElemType::Tet4).add({0, 2, 1, 3});  // inverted
  try {
    recombine(in);
    FAIL() << "an inverted tet was accepted";
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), ErrorKind::BadInput);
  }
}

// --- The checker on hand-made meshes ---

namespace {
// Unit cube [0,1]^3 nodes 0..7 (hex order); returns the node id of (x,y,z) added to m.
std::int32_t node(Mesh& m, double x, double y, double z) {
  m.nodes.push_back({x, y, z});
  return static_cast<std::int32_t>(m.nodes.size() - 1);
}
bool has_rule(const std::vector<RequirementViolation>& v, RequirementRule r) {
  return std::any_of(v.begin(), v.end(), [&](const auto& x) { return x.rule == r; });
}
}  // namespace

TEST(HexdomRequirements, PrismQuadMustBeConformal) {
  // A cube cut into two prisms by the plane x = y: fine. One prism back into its tets: its
  // diagonal-plane quad then touches triangles.
  Mesh m;
  for (int i = 0; i < 8; ++i) m.nodes.push_back({double((i & 1) ^ ((i >> 1) & 1)), double((i >> 1) & 1), double(i >> 2)});
  // Hex order corners: 0 (0,0,0) 1 (1,0,0) 2 (1,1,0) 3 (0,1,0), 4..7 above.
  m.block(ElemType::Prism6).add({0, 1, 2, 4, 5, 6});
  m.block(ElemType::Prism6).add({0, 2, 3, 4, 6, 7});
  EXPECT_TRUE(find_requirement_violations(m).empty());
  Mesh n = m;
  n.blocks[0].conn.resize(6);
  auto& t = n.block(ElemType::Tet4);
  t.add({0, 2, 3, 7});
  t.add({0, 2, 7, 6});
  t.add({0, 6, 7, 4});
  for (std::size_t i = 0; i < t.size(); ++i) ASSERT_GT(element_volume(ElemType::Tet4, t.element(i), n.nodes), 0);
  EXPECT_TRUE(has_rule(find_requirement_violations(n), RequirementRule::PrismQuadNotConformal));
}

TEST(HexdomRequirements, HexQuadsSharingThreeNodesMustShareTheDiagonal) {
  // Hex A is the unit cube; hex B sits on the triangle a-b-c of A's top face.
  for (bool same_diagonal : {true, false}) {
    Mesh m;
    for (int k = 0; k < 2; ++k)
      for (int i = 0; i < 4; ++i) node(m, double(i == 1 || i == 2), double(i >= 2), k);
    m.block(ElemType::Hex8).add({0, 1, 2, 3, 4, 5, 6, 7});
    const std::int32_t a = 4, b = 5, c = 6;
    std::int32_t e0 = node(m, same_diagonal ? -0.5 : 1.5, same_diagonal ? 1.2 : -0.5, 1);
    std::vector<std::int32_t> bottom = same_diagonal ? std::vector<std::int32_t>{a, b, c, e0} : std::vector<std::int32_t>{a, e0, b, c};
    std::vector<std::int32_t> top;
    for (std::int32_t n : bottom) top.push_back(node(m, m.nodes[n].x, m.nodes[n].y, 2));
    m.block(ElemType::Hex8).add({bottom[0], bottom[1], bottom[2], bottom[3], top[0], top[1], top[2], top[3]});
    const auto v = find_requirement_violations(m);
    EXPECT_EQ(v.empty(), same_diagonal) << (v.empty() ? "" : v[0].message);
    if (!same_diagonal) {
      EXPECT_TRUE(has_rule(v, RequirementRule::QuadDiagonalMismatch));
    }
  }
}

TEST(HexdomRequirements, PrismChainEndsMustAgree) {
  // Hex A (unit cube), a prism on half of its top face, hex B on the prism's top cap with that
  // cap's edge a'-b' as its diagonal, while A carries a-c up the chain.
  Mesh m;
  for (int k = 0; k < 2; ++k)
    for (int i = 0; i < 4; ++i) node(m, double(i == 1 || i == 2), double(i >= 2), k);
  m.block(ElemType::Hex8).add({0, 1, 2, 3, 4, 5, 6, 7});
  const std::int32_t a = 4, b = 5, c = 6;
  const std::int32_t a2 = node(m, 0, 0, 2), b2 = node(m, 1, 0, 2), c2 = node(m, 1, 1, 2);
  m.block(ElemType::Prism6).add({a, b, c, a2, b2, c2});
  const std::int32_t e2 = node(m, 1, -1, 2);
  std::vector<std::int32_t> bottom{a2, e2, b2, c2}, top;
  for (std::int32_t n : bottom) top.push_back(node(m, m.nodes[n].x, m.nodes[n].y, 3));
  m.block(ElemType::Hex8).add({bottom[0], bottom[1], bottom[2], bottom[3], top[0], top[1], top[2], top[3]});
  const auto v = find_requirement_violations(m);
  ASSERT_EQ(v.size(), 1u) << (v.empty() ? "" : v[0].message);
  EXPECT_EQ(v[0].rule, RequirementRule::PrismChainConflict);
}

TEST(HexdomRequirements, PyramidsAreRefused) {
  Mesh m;
  m.nodes = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}, {0.5, 0.5, 1}};
  m.block(ElemType::Pyramid5).add({0, 1, 2, 3, 4});
  EXPECT_TRUE(has_rule(find_requirement_violations(m), RequirementRule::UnsupportedElement));
}
