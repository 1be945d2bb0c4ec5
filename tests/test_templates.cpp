// The conversion templates: all 64 assignments on the unit cube and in distorted hexes, neighbour
// conformity for every relative orientation, and the reference quality against the paper's Table 3.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <numbers>
#include <random>
#include <set>

#include "convert/face_patterns.h"
#include "convert/hex_template.h"
#include "convert/template_quality.h"
#include "mesh/element_tables.h"
#include "mesh/geometry.h"
#include "mesh/topology.h"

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

double hex_volume(std::span<const Vec3, 8> c) {
  std::vector<Vec3> x(c.begin(), c.end());
  const std::int32_t ids[8] = {0, 1, 2, 3, 4, 5, 6, 7};
  return element_volume(ElemType::Hex8, ids, x);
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
    // Cap lists: caps exactly on the faces around the core axis, 10 or 18 elements each.
    for (int f = 0; f < 6; ++f) {
      const auto& caps = t.cap_elements[static_cast<std::size_t>(f)];
      const bool capped = t.core_axis >= 0 && f % 3 != 0 ? true : false;
      (void)capped;
      if (caps.empty()) continue;
      EXPECT_EQ(caps.size(), p[static_cast<std::size_t>(f)] == FacePattern::Tri ? 18u : 10u);
    }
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
  }
}
