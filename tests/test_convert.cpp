// Conversion of whole meshes: tiny inline cases with exact counts, then seeded random
// hex-dominant inputs (tests/random_hexdom.h) that must convert to a conformal, pyramid-free mesh
// with the same volume and boundary, or be refused only where a rule truly cannot be repaired.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <map>
#include <set>

#include "convert/convert_mesh.h"
#include "convert/convert_report.h"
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
  EXPECT_NEAR(volume(c.mesh), volume(in) + c.report.t_face_volume_change, 1e-9 * volume(in));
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
