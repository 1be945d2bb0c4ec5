// collapse_edges on an octahedron of 8 tets around its centre with one extra node put in: inside
// (merged into the centre), on a flat face (merged along the face, only within the allowed
// boundary move), on a sharp edge (merged along that edge), across a region interface (kept);
// and on a jittered TetGen lattice (never a worse tet, same boundary and volume, conformal).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <set>

#include "boundary_geometry.h"
#include "check/check_mesh.h"
#include "mesh/geometry.h"
#include "mesh/topology.h"
#include "mesher/collapse_edges.h"
#include "mesher/improve_nodes.h"
#include "mesher/sample_tet_meshes.h"
#include "quality/mesh_quality.h"

namespace {

using namespace hc;
using Tet = std::array<std::int32_t, 4>;

// Nodes: 0 the centre, 1..6 = +x, -x, +y, -y, +z, -z.
constexpr std::int32_t kC = 0, kXp = 1, kXm = 2, kYp = 3, kYm = 4, kZp = 5, kZm = 6;

// The 8 tets (centre, x, y, z) of the octahedron, positively oriented.
std::vector<Tet> octahedron_tets(const std::vector<Vec3>& p) {
  std::vector<Tet> t;
  for (const std::int32_t x : {kXp, kXm})
    for (const std::int32_t y : {kYp, kYm})
      for (const std::int32_t z : {kZp, kZm}) {
        Tet a{kC, x, y, z};
        if (tet_volume(p[kC], p[x], p[y], p[z]) < 0) std::swap(a[2], a[3]);
        t.push_back(a);
      }
  return t;
}

std::vector<Vec3> octahedron_nodes() { return {{0, 0, 0}, {1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}}; }

// Tet `of` replaced by its copies with each node `at` of `of` replaced in turn by the new node d (inside the tet, on one
// of its faces or on one of its edges: the replacements that keep a volume are its split).
void split_at(std::vector<Tet>& tets, const Tet of, std::int32_t d, const std::vector<Vec3>& p) {
  tets.erase(std::find(tets.begin(), tets.end(), of));
  for (int i = 0; i < 4; ++i) {
    Tet n = of;
    n[static_cast<std::size_t>(i)] = d;
    if (tet_volume(p[static_cast<std::size_t>(n[0])], p[static_cast<std::size_t>(n[1])], p[static_cast<std::size_t>(n[2])],
                   p[static_cast<std::size_t>(n[3])]) > 1e-12)
      tets.push_back(n);
  }
}

std::vector<Vec3> regular_tet_nodes() { return {{1, 1, 1}, {1, -1, -1}, {-1, 1, -1}, {-1, -1, 1}}; }
std::vector<Tet> regular_tet(const std::vector<Vec3>& p) {
  return {tet_volume(p[0], p[1], p[2], p[3]) > 0 ? Tet{0, 1, 2, 3} : Tet{0, 2, 1, 3}};
}

// The tets with a new last node at d, every tet holding d (inside or on its boundary) split at
// it; the tet of d that holds none of the nodes in `apart` goes to region 2, the others to 1.
Mesh with_node(std::vector<Vec3> p, std::vector<Tet> tets, const Vec3& d, std::vector<std::int32_t> apart = {}) {
  const auto id = static_cast<std::int32_t>(p.size());
  p.push_back(d);
  for (const Tet& t : std::vector<Tet>(tets)) {
    bool inside = true;  // no face of t has d strictly outside
    for (int k = 0; k < 4; ++k) {
      Tet n = t;
      n[static_cast<std::size_t>(k)] = id;
      inside = inside && tet_volume(p[static_cast<std::size_t>(n[0])], p[static_cast<std::size_t>(n[1])],
                                    p[static_cast<std::size_t>(n[2])], p[static_cast<std::size_t>(n[3])]) > -1e-12;
    }
    if (inside) split_at(tets, t, id, p);
  }
  Mesh m;
  m.nodes = p;
  auto& b = m.block(ElemType::Tet4);
  for (const Tet& t : tets) {
    const bool holds_d = std::find(t.begin(), t.end(), id) != t.end();
    const bool apart_from_all = std::none_of(apart.begin(), apart.end(), [&](std::int32_t v) { return std::find(t.begin(), t.end(), v) != t.end(); });
    b.add(std::span<const std::int32_t>(t), holds_d && !apart.empty() && apart_from_all ? 2 : 1);
  }
  return m;
}

Mesh octahedron_with(const Vec3& d, std::vector<std::int32_t> apart = {}) {
  const auto p = octahedron_nodes();
  return with_node(p, octahedron_tets(p), d, std::move(apart));
}
Mesh regular_tet_with(const Vec3& d) {
  const auto p = regular_tet_nodes();
  return with_node(p, regular_tet(p), d);
}
// The regular tet with its face (0, 1, 2) split at a node h above it near node 0.
Mesh regular_tet_bump(double h);

// A point of the face (0, 1, 2) of the regular tet near node 0, and the face's outward normal.
const Vec3 kNearCorner = regular_tet_nodes()[0] * 0.8 + regular_tet_nodes()[1] * 0.1 + regular_tet_nodes()[2] * 0.1;
const Vec3 kFaceOut = normalized(regular_tet_nodes()[0] + regular_tet_nodes()[1] + regular_tet_nodes()[2]);

double min_tet_sj(const Mesh& m) {
  const auto q = element_min_scaled_jacobians(m);
  return q.empty() ? 1.0 : *std::min_element(q.begin(), q.end());
}

Mesh octahedron() {
  Mesh m;
  m.nodes = octahedron_nodes();
  auto& b = m.block(ElemType::Tet4);
  for (const Tet& t : octahedron_tets(m.nodes)) b.add(std::span<const std::int32_t>(t), 1);
  return m;
}

void expect_octahedron(const Mesh& m) {
  EXPECT_EQ(m.nodes.size(), 7u);
  EXPECT_EQ(m.num_elements(ElemType::Tet4), 8u);
  EXPECT_EQ(boundary_geometry(m), boundary_geometry(octahedron()));
  EXPECT_NEAR(measure_quality(m).total_volume, 4.0 / 3.0, 1e-12);
  EXPECT_NEAR(min_tet_sj(m), min_tet_sj(octahedron()), 1e-12);
  const CheckReport cr = check_mesh(m);
  EXPECT_TRUE(cr.passed()) << format_check_report(cr);
}

TEST(CollapseEdges, ANodeNextToTheCentreIsMergedIntoIt) {
  Mesh m = octahedron_with({0.08, 0.05, 0.04});
  ASSERT_EQ(m.num_elements(), 11u);
  ASSERT_TRUE(check_mesh(m).passed());
  ASSERT_LT(min_tet_sj(m), 0.25);
  CollapseReport r;
  collapse_edges(m, {}, &r);
  EXPECT_EQ(r.collapses, 1u);
  EXPECT_EQ(r.boundary_collapses, 0u);
  EXPECT_EQ(r.elements_removed, 3u);
  expect_octahedron(m);
  EXPECT_EQ(m.nodes[kC], (Vec3{0, 0, 0}));  // the centre stays where it was: the new node went
}

void expect_regular_tet(const Mesh& m) {
  EXPECT_EQ(m.nodes.size(), 4u);
  ASSERT_EQ(m.num_elements(ElemType::Tet4), 1u);
  EXPECT_NEAR(min_tet_sj(m), std::sqrt(0.5), 1e-12);
  EXPECT_TRUE(check_mesh(m).passed());
}

Mesh regular_tet_bump(double h) {
  auto p = regular_tet_nodes();
  auto tets = regular_tet(p);
  p.push_back(kNearCorner + kFaceOut * h);
  const Tet whole = tets.front();
  split_at(tets, whole, 4, p);
  Mesh m;
  m.nodes = p;
  for (const Tet& t : tets) m.block(ElemType::Tet4).add(std::span<const std::int32_t>(t), 1);
  return m;
}

TEST(CollapseEdges, ANodeOnAFlatFaceIsMergedAlongTheFaceOnlyWhenBoundaryMovesAreAllowed) {
  Mesh m = regular_tet_with(kNearCorner);
  ASSERT_EQ(m.num_elements(), 3u);
  ASSERT_LT(min_tet_sj(m), 0.25);
  CollapseReport r;
  collapse_edges(m, {}, &r);  // max_boundary_move = 0: boundary nodes stay
  EXPECT_EQ(r.collapses, 0u);
  EXPECT_EQ(m.num_elements(), 3u);

  CollapseOptions opt;
  opt.max_boundary_move = 0.01;
  collapse_edges(m, opt, &r);
  EXPECT_EQ(r.collapses, 1u);
  EXPECT_EQ(r.boundary_collapses, 1u);
  EXPECT_EQ(r.elements_removed, 2u);
  expect_regular_tet(m);  // merged into the corner, which stays: across the face would cut into it
}

TEST(CollapseEdges, ABoundaryNodeOffTheFaceStaysWhenItsRemovalMovesTheBoundaryTooFar) {
  Mesh m = regular_tet_bump(0.02);  // a bump 0.02 high
  ASSERT_EQ(m.num_elements(), 3u);
  const auto before = boundary_geometry(m);
  CollapseOptions opt;
  opt.max_boundary_move = 0.01;
  CollapseReport r;
  collapse_edges(m, opt, &r);
  EXPECT_EQ(r.collapses, 0u);
  EXPECT_EQ(boundary_geometry(m), before);
  opt.max_boundary_move = 0.05;
  collapse_edges(m, opt, &r);
  EXPECT_EQ(r.boundary_collapses, 1u);
  expect_regular_tet(m);
}

TEST(CollapseEdges, ABoundaryNodeStaysWhenTheNewFacesWouldLeaveTheInput) {
  // The input given is the regular tet or the same tet 10% larger: the merged face lies on the
  // first and about 0.06 off the second.
  const auto p = regular_tet_nodes();
  Surface same, larger;
  for (const Vec3& v : p) same.vertices.push_back(v), larger.vertices.push_back(v * 1.1);
  for (Surface* s : {&same, &larger}) s->triangles = {{0, 2, 1}, {0, 1, 3}, {1, 2, 3}, {2, 0, 3}};
  CollapseOptions opt;
  opt.max_boundary_move = 0.01;
  CollapseReport r;
  Mesh m = regular_tet_with(kNearCorner);
  opt.input = &larger;
  collapse_edges(m, opt, &r);
  EXPECT_EQ(r.collapses, 0u);
  opt.input = &same;
  collapse_edges(m, opt, &r);
  EXPECT_EQ(r.boundary_collapses, 1u);
  expect_regular_tet(m);
}

TEST(CollapseEdges, ACornerStays) {
  // The bump with every edge around it sharp: a corner.
  Mesh m = regular_tet_bump(0.02);
  CollapseOptions opt;
  opt.max_boundary_move = 0.05;
  opt.feature_angle_deg = 1;
  CollapseReport r;
  collapse_edges(m, opt, &r);
  EXPECT_EQ(r.collapses, 0u);
  EXPECT_EQ(m.num_elements(), 3u);
}

TEST(CollapseEdges, ANodeOnASharpEdgeIsMergedAlongThatEdge) {
  // On the edge (0, 1), between faces whose normals are 109 degrees apart.
  const auto p = regular_tet_nodes();
  Mesh m = regular_tet_with(p[0] * 0.8 + p[1] * 0.2);
  ASSERT_EQ(m.num_elements(), 2u);
  CollapseOptions opt;
  opt.max_boundary_move = 0.01;
  CollapseReport r;
  collapse_edges(m, opt, &r);
  EXPECT_EQ(r.boundary_collapses, 1u);
  expect_regular_tet(m);
}

TEST(CollapseEdges, AnInteriorNodeMayGoToTheBoundary) {
  // The octahedron's centre merged into a node on one of its faces: the boundary stays.
  Mesh m = octahedron_with({0.8, 0.1, 0.1});
  const auto before = boundary_geometry(m);
  CollapseReport r;
  collapse_edges(m, {}, &r);
  EXPECT_EQ(r.collapses, 1u);
  EXPECT_EQ(r.boundary_collapses, 0u);
  EXPECT_EQ(m.num_elements(ElemType::Tet4), 7u);  // one tet from the face node to each other face
  EXPECT_EQ(boundary_geometry(m), before);
  EXPECT_NEAR(measure_quality(m).total_volume, 4.0 / 3.0, 1e-12);
  EXPECT_TRUE(check_mesh(m).passed());
}

TEST(CollapseEdges, ANodeOnARegionInterfaceStays) {
  // The tet of d holding the centre but not +x in region 2: d and the centre are on an interface.
  Mesh m = octahedron_with({0.08, 0.05, 0.04}, {kXp});
  CollapseReport r;
  collapse_edges(m, {}, &r);
  EXPECT_EQ(r.collapses, 0u);
  EXPECT_EQ(m.num_elements(), 11u);
}

TEST(CollapseEdges, AJitteredLatticeGetsNoWorseTetAndKeepsItsBoundaryAndVolume) {
  Mesh m = jittered_lattice_tets(6, 6, 6, 0.45, 11);
  const auto before = boundary_geometry(m);
  const double vol = measure_quality(m).total_volume, q0 = min_tet_sj(m);
  CollapseReport r;
  std::vector<double> q;
  collapse_edges(m, {}, &r, &q);
  EXPECT_GT(r.collapses, 0u);
  EXPECT_EQ(r.boundary_collapses, 0u);
  EXPECT_EQ(q, element_min_scaled_jacobians(m));  // bit for bit, in global order
  EXPECT_GE(min_tet_sj(m), q0);
  EXPECT_NEAR(r.min_tet_after, min_tet_sj(m), 1e-15);
  EXPECT_EQ(boundary_geometry(m), before);
  EXPECT_NEAR(measure_quality(m).total_volume, vol, 1e-9 * vol);
  const CheckReport cr = check_mesh(m);
  EXPECT_TRUE(cr.passed()) << format_check_report(cr);
}

}  // namespace
