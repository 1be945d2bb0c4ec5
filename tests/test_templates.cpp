// The conversion templates: all 64 assignments on the unit cube and in distorted hexes, neighbour
// conformity for every relative orientation, and the reference quality against the paper's Table 3.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <numbers>
#include <random>
#include <set>

#include "convert/face_patterns.h"
#include "convert/hex_template.h"
#include "convert/template_quality.h"
#include "mesh/element_tables.h"
#include "mesh/geometry.h"
#include "check/check_mesh.h"
#include "io/mesh_io.h"
#include "mesh/topology.h"
#include "util/error.h"

using namespace hc;

namespace {

constexpr int kCube[8][3] = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}, {0, 0, 1}, {1, 0, 1}, {1, 1, 1}, {0, 1, 1}};

std::array<Vec3, 8> unit_cube() {
  std::array<Vec3, 8> c{};
  for (int i = 0; i < 8; ++i) c[static_cast<std::size_t>(i)] = {double(kCube[i][0]), double(kCube[i][1]), double(kCube[i][2])};
  return c;
}

Mesh as_mesh(const HexTemplate& t, std::vector<Vec3> x) {
  Mesh m;
  m.nodes = std::move(x);
  m.blocks = t.blocks;
  return m;
}

// Same cyclic sequence, reversed (opposite winding).
bool opposite_winding(const ElementFace& a, const ElementFace& b) {
  if (a.size != b.size) return false;
  const int n = a.size;
  for (int s = 0; s < n; ++s) {
    bool ok = true;
    for (int i = 0; i < n && ok; ++i) ok = a.nodes[static_cast<std::size_t>(i)] == b.nodes[static_cast<std::size_t>((s - i + 2 * n) % n)];
    if (ok) return true;
  }
  return false;
}

bool same_cycle(std::span<const std::int32_t> a, std::span<const std::int32_t> b) {
  if (a.size() != b.size()) return false;
  const std::size_t n = a.size();
  for (std::size_t s = 0; s < n; ++s) {
    bool ok = true;
    for (std::size_t i = 0; i < n && ok; ++i) ok = a[i] == b[(s + i) % n];
    if (ok) return true;
  }
  return false;
}

// Volume enclosed by the boundary faces (divergence theorem; bilinear quads integrated exactly).
double boundary_volume(const Mesh& m) {
  double v = 0;
  static constexpr double g[2] = {0.5 - 0.5 / std::numbers::sqrt3, 0.5 + 0.5 / std::numbers::sqrt3};
  for (const auto& f : boundary_faces(m)) {
    auto P = [&](int k) { return m.nodes[static_cast<std::size_t>(f.nodes[static_cast<std::size_t>(k)])]; };
    if (f.size == 3) {
      v += triple(P(0), P(1), P(2)) / 6.0;
    } else {
      for (double s : g)
        for (double t : g) {
          const Vec3 x = P(0) * ((1 - s) * (1 - t)) + P(1) * (s * (1 - t)) + P(2) * (s * t) + P(3) * ((1 - s) * t);
          const Vec3 xs = (P(1) - P(0)) * (1 - t) + (P(2) - P(3)) * t;
          const Vec3 xt = (P(3) - P(0)) * (1 - s) + (P(2) - P(1)) * s;
          v += dot(x, cross(xs, xt)) * 0.25 / 3.0;
        }
    }
  }
  return v;
}

// Every check that does not depend on the geometry being the unit cube. Returns a failure text
// or "" when all pass.
std::string check_topology(const HexTemplate& t, const Mesh& m) {
  for (const auto& b : m.blocks)
    if (b.type != ElemType::Hex8 && b.type != ElemType::Prism6 && b.type != ElemType::Tet4)
      return std::string("element type ") + to_string(b.type);
  const FaceGroups g = group_faces(m);
  std::map<FaceKey, std::vector<std::int32_t>> boundary;
  for (std::size_t k = 0; k < g.num_groups(); ++k) {
    const auto n = g.group_begin[k + 1] - g.group_begin[k];
    const ElementFace& a = g.faces[g.group_begin[k]];
    if (n == 1) {
      boundary[face_key(a)] = std::vector<std::int32_t>(a.nodes.begin(), a.nodes.begin() + a.size);
    } else if (n == 2) {
      if (!opposite_winding(a, g.faces[g.group_begin[k] + 1])) return "interior face with equal windings";
    } else {
      return "face shared by " + std::to_string(n) + " elements";
    }
  }
  // The boundary is exactly the six prescribed patterns, with outward winding.
  std::size_t expected = 0;
  for (int f = 0; f < 6; ++f) {
    const auto fn = face_patterns::template_face_nodes(f);
    auto expect = [&](std::span<const std::uint8_t> local) {
      std::vector<std::int32_t> ids;
      for (auto l : local) ids.push_back(fn[l]);
      ElementFace ef;
      ef.size = static_cast<std::uint8_t>(ids.size());
      ef.nodes.fill(-1);
      std::copy(ids.begin(), ids.end(), ef.nodes.begin());
      auto it = boundary.find(face_key(ef));
      if (it == boundary.end()) return false;
      return same_cycle(it->second, ids);
    };
    if (t.patterns[static_cast<std::size_t>(f)] == FacePattern::Rect) {
      for (const auto& q : face_patterns::kRectQuads)
        if (!expect(q)) return "face " + std::to_string(f) + ": R pattern quad missing or wound inward";
      expected += 4;
    } else {
      for (const auto& tr : face_patterns::kTriTriangles)
        if (!expect(tr)) return "face " + std::to_string(f) + ": T pattern triangle missing or wound inward";
      expected += 8;
    }
  }
  if (boundary.size() != expected) return "extra boundary faces: " + std::to_string(boundary.size() - expected);
  // No triangle with all three nodes on one quad face (by node ids: a half-quad contact).
  std::set<std::array<std::int32_t, 4>> quads;
  std::vector<std::array<std::int32_t, 3>> tris;
  for (const auto& f : g.faces) {
    if (f.size == 4) quads.insert(face_key(f));
    else tris.push_back({f.nodes[0], f.nodes[1], f.nodes[2]});
  }
  for (const auto& q : quads)
    for (const auto& tr : tris)
      if (std::all_of(tr.begin(), tr.end(), [&](std::int32_t n) { return std::find(q.begin(), q.end(), n) != q.end(); }))
        return "a triangle covers half of a quad";
  return "";
}

double point_triangle_distance(const Vec3& p, const Vec3& a, const Vec3& b, const Vec3& c) {
  // Inside the prism over the triangle: distance to the plane; else distance to the edges.
  const Vec3 n = normalized(cross(b - a, c - a));
  const bool inside = dot(cross(b - a, p - a), n) >= 0 && dot(cross(c - b, p - b), n) >= 0 && dot(cross(a - c, p - c), n) >= 0;
  if (inside) return std::abs(dot(p - a, n));
  auto seg = [&](const Vec3& u, const Vec3& v) {
    const double t = std::clamp(dot(p - u, v - u) / norm2(v - u), 0.0, 1.0);
    return norm(p - (u + (v - u) * t));
  };
  return std::min({seg(a, b), seg(b, c), seg(c, a)});
}

// A node lying on a face it is not a vertex of (a hanging node: geometric non-conformity, e.g.
// a triangle whose nodes all lie in one quad). Quads are tested as their two triangles.
std::string hanging_nodes(const Mesh& m) {
  const FaceGroups g = group_faces(m);
  for (std::size_t k = 0; k < g.num_groups(); ++k) {
    const ElementFace& f = g.faces[g.group_begin[k]];
    auto P = [&](int i) { return m.nodes[static_cast<std::size_t>(f.nodes[static_cast<std::size_t>(i)])]; };
    for (std::size_t n = 0; n < m.nodes.size(); ++n) {
      if (std::find(f.nodes.begin(), f.nodes.begin() + f.size, static_cast<std::int32_t>(n)) != f.nodes.begin() + f.size)
        continue;
      const Vec3& p = m.nodes[n];
      double d = point_triangle_distance(p, P(0), P(1), P(2));
      if (f.size == 4) d = std::min(d, point_triangle_distance(p, P(0), P(2), P(3)));
      if (d < 1e-9) return "node " + std::to_string(n) + " lies on a face it is not a vertex of";
    }
  }
  return "";
}

double total_volume(const Mesh& m) {
  double v = 0;
  for_each_element(m, [&](ElemRef, std::span<const std::int32_t> n, ElemType t) { v += element_volume(t, n, m.nodes); });
  return v;
}

double min_jacobian(const Mesh& m) {
  double j = 1e300;
  for_each_element(m, [&](ElemRef, std::span<const std::int32_t> n, ElemType t) { j = std::min(j, min_corner_jacobian(t, n, m.nodes)); });
  return j;
}

}  // namespace

TEST(Templates, AssignmentIndexRoundTripAndClasses) {
  std::array<int, 10> count{};
  for (int i = 0; i < 64; ++i) {
    const FacePatterns p = assignment_patterns(i);
    EXPECT_EQ(assignment_index(p), i);
    ++count[static_cast<std::size_t>(template_class(p))];
  }
  // Orbit sizes of the face 2-colourings under the cube rotations.
  const std::array<int, 10> expected{1, 6, 12, 3, 12, 8, 3, 12, 6, 1};
  EXPECT_EQ(count, expected);
  EXPECT_EQ(assignment_name(assignment_patterns(1 + 8)), "TRRTRR");
}

TEST(Templates, AllAssignmentsOnUnitCube) {
  const auto cube = unit_cube();
  // Paper's counts per class (design note section 5) and node counts.
  const std::map<int, std::array<std::size_t, 4>> counts = {
      {0, {8, 0, 0, 27}},   {1, {48, 16, 0, 77}}, {2, {40, 32, 0, 77}},   {3, {0, 16, 0, 27}},  {4, {32, 48, 0, 77}},
      {5, {108, 48, 0, 155}}, {6, {24, 64, 0, 77}}, {7, {24, 64, 0, 77}}, {8, {16, 80, 0, 77}}, {9, {0, 0, 48, 27}}};
  for (int i = 0; i < 64; ++i) {
    const FacePatterns p = assignment_patterns(i);
    const HexTemplate& t = hex_template(p);
    SCOPED_TRACE(assignment_name(p) + " " + class_name(t.class_id));
    EXPECT_EQ(t.patterns, p);
    Mesh m = as_mesh(t, place_template(t, cube, {}, {.optimise = false}));
    EXPECT_EQ(check_topology(t, m), "");
    EXPECT_EQ(hanging_nodes(m), "");
    EXPECT_NEAR(total_volume(m), 1.0, 1e-12);
    EXPECT_GT(min_jacobian(m), 0);
    const auto q = element_set_quality(m.blocks, m.nodes);
    const auto& c = counts.at(t.class_id);
    EXPECT_EQ(q.hexes, c[0]);
    EXPECT_EQ(q.prisms, c[1]);
    EXPECT_EQ(q.tets, c[2]);
    EXPECT_EQ(m.nodes.size(), c[3]);
    // The cube placement reproduces the reference template.
    for (std::size_t k = 0; k < m.nodes.size(); ++k) ASSERT_LT(norm(m.nodes[k] - t.ref_nodes[k]), 1e-12);
    EXPECT_NEAR(boundary_volume(m), 1.0, 1e-12);
    // Cap lists: a cap (18 or 10 elements, touching its face) on each face around the core axis.
    constexpr int kFaceAxis[6] = {2, 2, 1, 0, 1, 0};
    for (int f = 0; f < 6; ++f) {
      const auto& caps = t.cap_elements[static_cast<std::size_t>(f)];
      const bool capped = t.core_axis >= 0 && kFaceAxis[f] != t.core_axis;
      if (!capped) {
        EXPECT_TRUE(caps.empty());
        continue;
      }
      EXPECT_EQ(caps.size(), p[static_cast<std::size_t>(f)] == FacePattern::Tri ? 18u : 10u);
      const auto fn = face_patterns::template_face_nodes(f);
      std::size_t touching = 0;
      for (ElemRef r : caps) {
        const auto e = m.element(r);
        touching += std::any_of(e.begin(), e.end(), [&](std::int32_t n) { return n == fn[8]; });
      }
      EXPECT_GE(touching, 4u);
      // Interface: the 15 slot nodes, the 3 inner nodes of each F-face, and the two face-edge
      // midpoints where the F-faces meet the face; never the face centre.
      const auto& iface = t.cap_interface_nodes[static_cast<std::size_t>(f)];
      EXPECT_EQ(iface.size(), 23u);
      EXPECT_TRUE(std::find(iface.begin(), iface.end(), fn[8]) == iface.end());
    }
    const bool coreless = t.class_id == 0 || t.class_id == 3 || t.class_id == 9;
    EXPECT_EQ(t.core_axis < 0, coreless);
  }
}

namespace {

// A random convex-ish hex: unit-cube corners moved by up to `amount` (fraction of the edge),
// then rotated and scaled so nothing relies on axis alignment.
std::array<Vec3, 8> distorted_hex(std::mt19937& rng, double amount) {
  std::uniform_real_distribution<double> u(-1, 1);
  std::array<Vec3, 8> c = unit_cube();
  for (auto& p : c) {
    Vec3 d;
    do d = {u(rng), u(rng), u(rng)};
    while (norm(d) > 1);
    p += d * amount;
  }
  const double a = u(rng) * 3, s = 1 + 0.5 * u(rng);
  for (auto& p : c) p = Vec3{std::cos(a) * p.x - std::sin(a) * p.y, std::sin(a) * p.x + std::cos(a) * p.y, p.z} * s;
  return c;
}

// Face-centre overrides as the convert stage passes them: on T faces the midpoint of one
// diagonal (chosen at random), NaN elsewhere.
std::vector<Vec3> diagonal_overrides(const FacePatterns& p, std::span<const Vec3, 8> c, std::mt19937& rng) {
  std::vector<Vec3> ov(6, Vec3{NAN, NAN, NAN});
  for (int f = 0; f < 6; ++f) {
    if (p[static_cast<std::size_t>(f)] != FacePattern::Tri) continue;
    const auto& v = tables::kHexFaces[static_cast<std::size_t>(f)].v;
    const int d = static_cast<int>(rng() % 2);
    ov[static_cast<std::size_t>(f)] = (c[v[static_cast<std::size_t>(d)]] + c[v[static_cast<std::size_t>(d + 2)]]) * 0.5;
  }
  return ov;
}

}  // namespace

// 1,000 hexes with corners moved up to 20% of the edge (every assignment ~15 times), then 500 at
// 30%: all checks, and the optimiser must keep every element positive in every one.
TEST(Templates, DistortedHexesStayValidAndClosed) {
  std::mt19937 rng(20090601);
  for (auto [amount, samples] : {std::pair{0.2, 1000}, std::pair{0.3, 500}}) {
    int failures = 0, optimised = 0, mapped_invalid = 0;
    std::array<double, 10> worst, worst_mapped;
    worst.fill(1.0);
    worst_mapped.fill(1.0);
    for (int k = 0; k < samples; ++k) {
      const FacePatterns p = assignment_patterns(k % 64);
      const HexTemplate& t = hex_template(p);
      const auto c = distorted_hex(rng, amount);
      const auto ov = diagonal_overrides(p, c, rng);
      PlaceReport rep;
      Mesh m = as_mesh(t, place_template(t, c, ov, {}, &rep));
      SCOPED_TRACE(assignment_name(p) + " sample " + std::to_string(k));
      ASSERT_EQ(check_topology(t, m), "");
      const double v = total_volume(m);
      EXPECT_NEAR(v, boundary_volume(m), 1e-12 * std::abs(v));
      const bool valid = min_jacobian(m) > 0;
      EXPECT_EQ(valid, rep.valid);
      EXPECT_GE(rep.min_sj, rep.min_sj_mapped);
      failures += !valid;
      optimised += rep.optimised;
      mapped_invalid += !(rep.min_sj_mapped > 0);
      const auto cls = static_cast<std::size_t>(t.class_id);
      worst[cls] = std::min(worst[cls], rep.min_sj);
      worst_mapped[cls] = std::min(worst_mapped[cls], rep.min_sj_mapped);
    }
    std::printf("%d hexes distorted by %.0f%%: %d optimised, %d tangled when only mapped, %d with a non-positive "
                "element after optimisation\n  worst min SJ mapped / optimised:",
                samples, amount * 100, optimised, mapped_invalid, failures);
    for (std::size_t c = 0; c < 10; ++c) std::printf(" H%zu %.2f/%.2f", c, worst_mapped[c], worst[c]);
    std::printf("\n");
    EXPECT_EQ(failures, 0);
  }
}

// Paper's Table 3 levels (min SJ >= 0.34, H5 0.20; warp <= 28.2 deg, H5 62.3) on the unit cube.
TEST(Templates, ReferenceQualityMeetsTable3) {
  std::printf("class  hex prism tet | closed form: minSJ aspect warp | optimised: minSJ aspect warp\n");
  for (int c = 0; c < 10; ++c) {
    int rep = -1;
    for (int i = 0; i < 64 && rep < 0; ++i)
      if (template_class(assignment_patterns(i)) == c) rep = i;
    const HexTemplate& t = hex_template(assignment_patterns(rep));
    const auto q0 = element_set_quality(t.blocks, t.ref_nodes_initial);
    const auto q = element_set_quality(t.blocks, t.ref_nodes);
    std::printf("%-5s %4zu %5zu %3zu | %17.3f %6.2f %5.1f | %15.3f %6.2f %5.1f\n", class_name(c).c_str(), q.hexes,
                q.prisms, q.tets, q0.min_sj, q0.max_aspect, q0.max_warp_deg, q.min_sj, q.max_aspect, q.max_warp_deg);
    EXPECT_NEAR(q.min_sj, t.ref_min_sj, 1e-12);
    if (c == 0 || c == 3 || c == 9) continue;
    EXPECT_GE(q.min_sj, c == 5 ? 0.20 : 0.34) << class_name(c);
    EXPECT_LE(q.max_warp_deg, c == 5 ? 62.3 : 28.2) << class_name(c);
    // Edge-length ratio (the paper's 2.9 uses an aspect ratio it does not define).
    EXPECT_LE(q.max_aspect, c == 5 ? 7.0 : 6.0) << class_name(c);
    // Goal beyond Table 3: 0.40 for every standard class, 0.30 for H5.
    EXPECT_GE(q.min_sj, c == 5 ? 0.30 : 0.40) << class_name(c);
  }
}

// Two hexes sharing a face with the same pattern, each built on its own, for every positively
// oriented labelling of both (24 x 24: every local face pairing and every realisable corner
// correspondence), on distorted shared geometry: the shared nodes coincide bit for bit and the
// shared face is interior in the union.
TEST(Templates, NeighboursConformInEveryOrientation) {
  const auto& rots = [] {
    // The 24 proper rotations as corner permutations of the reference cube.
    std::vector<std::array<int, 8>> r;
    std::array<int, 3> perm{0, 1, 2};
    do {
      for (int signs = 0; signs < 8; ++signs) {
        int m[3][3] = {};
        for (int i = 0; i < 3; ++i) m[i][perm[static_cast<std::size_t>(i)]] = (signs >> i) & 1 ? -1 : 1;
        const int det = m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1]) - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0]) +
                        m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0]);
        if (det != 1) continue;
        std::array<int, 8> img{};
        for (int l = 0; l < 8; ++l) {
          int q[3];
          for (int i = 0; i < 3; ++i) {
            int s = 0;
            for (int j = 0; j < 3; ++j) s += m[i][j] * (2 * kCube[l][j] - 1);
            q[i] = (s + 1) / 2;
          }
          for (int w = 0; w < 8; ++w)
            if (kCube[w][0] == q[0] && kCube[w][1] == q[1] && kCube[w][2] == q[2]) img[static_cast<std::size_t>(l)] = w;
        }
        r.push_back(img);
      }
    } while (std::next_permutation(perm.begin(), perm.end()));
    return r;
  }();
  ASSERT_EQ(rots.size(), 24u);
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-0.12, 0.12);
  std::set<std::array<int, 4>> correspondences;
  int pairs = 0;
  for (FacePattern shared : {FacePattern::Rect, FacePattern::Tri})
    for (std::size_t ga = 0; ga < 24; ++ga)
      for (std::size_t gb = 0; gb < 24; ++gb) {
        // World grid points (i, j, k), i in 0..2, perturbed; A spans i 0..1, B spans i 1..2.
        Vec3 grid[3][2][2];
        for (int i = 0; i < 3; ++i)
          for (int j = 0; j < 2; ++j)
            for (int k = 0; k < 2; ++k) grid[i][j][k] = {i + u(rng), j + u(rng), k + u(rng)};
        auto corners_of = [&](const std::array<int, 8>& g, int i0) {
          std::array<Vec3, 8> c{};
          for (int l = 0; l < 8; ++l) {
            const int w = g[static_cast<std::size_t>(l)];
            c[static_cast<std::size_t>(l)] = grid[i0 + kCube[w][0]][kCube[w][1]][kCube[w][2]];
          }
          return c;
        };
        // The local face of a labelling that lands on world face `world_face`.
        auto local_face = [&](const std::array<int, 8>& g, int world_face) {
          std::set<int> want(tables::kHexFaces[static_cast<std::size_t>(world_face)].v.begin(),
                             tables::kHexFaces[static_cast<std::size_t>(world_face)].v.end());
          for (int f = 0; f < 6; ++f) {
            std::set<int> img;
            for (auto l : tables::kHexFaces[static_cast<std::size_t>(f)].v) img.insert(g[l]);
            if (img == want) return f;
          }
          return -1;
        };
        const auto ca = corners_of(rots[ga], 0), cb = corners_of(rots[gb], 1);
        const int fa = local_face(rots[ga], 3), fb = local_face(rots[gb], 5);
        FacePatterns pa = assignment_patterns(static_cast<int>(rng() % 64)), pb = assignment_patterns(static_cast<int>(rng() % 64));
        pa[static_cast<std::size_t>(fa)] = pb[static_cast<std::size_t>(fb)] = shared;
        auto ova = diagonal_overrides(pa, ca, rng), ovb = diagonal_overrides(pb, cb, rng);
        if (shared == FacePattern::Tri) ovb[static_cast<std::size_t>(fb)] = ova[static_cast<std::size_t>(fa)];
        const HexTemplate &ta = hex_template(pa), &tb = hex_template(pb);
        PlaceReport ra, rb;
        const auto xa = place_template(ta, ca, ova, {}, &ra), xb = place_template(tb, cb, ovb, {}, &rb);
        ASSERT_TRUE(ra.valid && rb.valid);
        // Corner correspondence of the two local faces.
        std::array<int, 4> corr{};
        for (int i = 0; i < 4; ++i)
          for (int j = 0; j < 4; ++j)
            if (ca[tables::kHexFaces[static_cast<std::size_t>(fa)].v[static_cast<std::size_t>(i)]] ==
                cb[tables::kHexFaces[static_cast<std::size_t>(fb)].v[static_cast<std::size_t>(j)]])
              corr[static_cast<std::size_t>(i)] = j;
        correspondences.insert(corr);
        // Union, nodes merged by exact position.
        Mesh u2;
        std::map<std::array<double, 3>, std::int32_t> ids;
        auto add = [&](const HexTemplate& t, const std::vector<Vec3>& x) {
          std::vector<std::int32_t> map(x.size());
          for (std::size_t k = 0; k < x.size(); ++k) {
            auto [it, fresh] = ids.try_emplace({x[k].x, x[k].y, x[k].z}, static_cast<std::int32_t>(u2.nodes.size()));
            if (fresh) u2.nodes.push_back(x[k]);
            map[k] = it->second;
          }
          for (const auto& b : t.blocks)
            for (std::size_t i = 0; i < b.size(); ++i) {
              std::vector<std::int32_t> e;
              for (auto n : b.element(i)) e.push_back(map[static_cast<std::size_t>(n)]);
              u2.block(b.type).add(e);
            }
          return map;
        };
        const auto ma = add(ta, xa);
        const auto mb = add(tb, xb);
        std::set<std::int32_t> face_a, face_b;
        for (auto n : face_patterns::template_face_nodes(fa)) face_a.insert(ma[static_cast<std::size_t>(n)]);
        for (auto n : face_patterns::template_face_nodes(fb)) face_b.insert(mb[static_cast<std::size_t>(n)]);
        ASSERT_EQ(face_a, face_b) << "shared face nodes differ";
        ASSERT_EQ(u2.nodes.size(), xa.size() + xb.size() - 9);
        const FaceGroups g = group_faces(u2);
        std::size_t on_shared = 0;
        for (std::size_t k = 0; k < g.num_groups(); ++k) {
          const auto n = g.group_begin[k + 1] - g.group_begin[k];
          ASSERT_LE(n, 2u);
          const ElementFace& f = g.faces[g.group_begin[k]];
          if (n == 2) {
            ASSERT_TRUE(opposite_winding(f, g.faces[g.group_begin[k] + 1]));
          } else {
            bool all = true;
            for (int i = 0; i < f.size; ++i) all = all && face_a.count(f.nodes[static_cast<std::size_t>(i)]);
            on_shared += all;
          }
        }
        ASSERT_EQ(on_shared, 0u) << "a face on the shared face is not interior";
        if (pairs % 8 == 0) {  // the project's checker as a second opinion, on a sample
          const CheckReport cr = check_mesh(u2);
          ASSERT_TRUE(cr.passed()) << format_check_report(cr);
        }
        ++pairs;
      }
  EXPECT_EQ(pairs, 2 * 24 * 24);
  // Both hexes positive: the shared face is wound oppositely from the two sides, so exactly the 4
  // orientation-reversing correspondences of the square occur.
  EXPECT_EQ(correspondences.size(), 4u);
}

// The embedded reference table matches the construction (else every process re-optimises).
TEST(Templates, EmbeddedReferenceTableInUse) { EXPECT_TRUE(reference_tables_in_use()); }

// The triangle patterns exported for the prism and tet subdivisions.
TEST(Templates, TrianglePatterns) {
  const Vec3 P[6] = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0.5, 0, 0}, {0.5, 0.5, 0}, {0, 0.5, 0}};
  auto check = [&](const std::array<face_patterns::Tri, 4>& tris, int hub) {
    double area = 0;
    for (const auto& t : tris) {
      const double a = cross(P[t[1]] - P[t[0]], P[t[2]] - P[t[0]]).z / 2;
      EXPECT_GT(a, 0);  // same winding as the parent triangle
      area += a;
      if (hub >= 0) {
        EXPECT_TRUE(std::find(t.begin(), t.end(), hub) != t.end());
      }
    }
    EXPECT_DOUBLE_EQ(area, 0.5);
  };
  check(face_patterns::kSymmetricSplit, -1);
  for (int e = 0; e < 3; ++e) check(face_patterns::fan_split(e), 3 + e);
  // Each half of a T face (split by a diagonal) is the fan about that diagonal.
  for (int f = 0; f < 6; ++f) {
    const auto n = face_patterns::template_face_nodes(f);
    EXPECT_EQ(n[8], kTemplateFace + f);
    for (int i = 0; i < 4; ++i) {
      const auto& e = tables::kHexEdges[static_cast<std::size_t>(n[static_cast<std::size_t>(4 + i)] - kTemplateEdge)];
      std::set<int> want{n[static_cast<std::size_t>(i)], n[static_cast<std::size_t>((i + 1) % 4)]};
      EXPECT_EQ((std::set<int>{e[0], e[1]}), want);
    }
  }
}

// A hex no template can fill without inversion is refused, never returned silently.
TEST(Templates, InvertedHexIsReported) {
  auto c = unit_cube();
  std::swap(c[0], c[6]);  // tangled
  const HexTemplate& t = hex_template(assignment_patterns(1));
  PlaceReport rep;
  place_template(t, c, {}, {}, &rep);
  EXPECT_FALSE(rep.valid);
  EXPECT_THROW(place_template(t, c), Error);
}

// The CLI writes every assignment; the files read back as the same templates.
TEST(Templates, CliWritesAllAssignments) {
  const std::string dir = std::string(HC_TEST_TMP) + "/templates_all";
  std::filesystem::remove_all(dir);
  const std::string cmd = std::string(HC_EXE) + " templates --all --format msh -o " + dir + " > " + dir + ".txt 2>&1";
  ASSERT_EQ(std::system(cmd.c_str()), 0);
  for (int i = 0; i < 64; ++i) {
    const HexTemplate& t = hex_template(assignment_patterns(i));
    const Mesh m = read_mesh(dir + "/hex_" + assignment_name(t.patterns) + ".msh");
    SCOPED_TRACE(assignment_name(t.patterns));
    std::size_t n = 0;
    for (const auto& b : t.blocks) {
      EXPECT_EQ(m.num_elements(b.type), b.size());
      n += b.size();
    }
    EXPECT_EQ(m.num_elements(), n);
    EXPECT_EQ(m.nodes.size(), t.ref_nodes.size());
    EXPECT_NEAR(total_volume(m), 1.0, 1e-9);
    EXPECT_GT(min_jacobian(m), 0);
    const CheckReport r = check_mesh(m);
    EXPECT_TRUE(r.passed()) << format_check_report(r);
  }
  std::ifstream table(dir + ".txt");
  const std::string text((std::istreambuf_iterator<char>(table)), std::istreambuf_iterator<char>());
  EXPECT_NE(text.find("H5    TRTTRR    108    48    0   155"), std::string::npos) << text;
  EXPECT_EQ(std::system((std::string(HC_EXE) + " templates --format xyz > /dev/null 2>&1").c_str()) >> 8, 2);
  // One file per class, each accepted by `hexconform check`.
  const std::string cls = std::string(HC_TEST_TMP) + "/templates_classes";
  std::filesystem::remove_all(cls);
  ASSERT_EQ(std::system((std::string(HC_EXE) + " templates -o " + cls + " > /dev/null").c_str()), 0);
  for (int c = 0; c < 10; ++c) {
    const std::string f = cls + "/" + class_name(c) + ".vtu";
    EXPECT_EQ(std::system((std::string(HC_EXE) + " check " + f + " > /dev/null").c_str()), 0) << f;
  }
}

// A rotated, uniformly scaled cube needs no optimisation and keeps the reference quality.
TEST(Templates, SimilarCubeKeepsReferenceQuality) {
  auto c = unit_cube();
  const double a = 0.7;
  for (auto& p : c) p = Vec3{std::cos(a) * p.x - std::sin(a) * p.y, std::sin(a) * p.x + std::cos(a) * p.y, p.z} * 3.0 + Vec3{5, -2, 1};
  for (int i = 0; i < 64; ++i) {
    const HexTemplate& t = hex_template(assignment_patterns(i));
    PlaceReport rep;
    place_template(t, c, {}, {}, &rep);
    EXPECT_FALSE(rep.optimised);
    EXPECT_NEAR(rep.min_sj, t.ref_min_sj, 1e-9);
  }
}
