// The conformity checker on tiny inline meshes, each with its exact expected verdict.
#include <gtest/gtest.h>

#include <chrono>
#include <map>
#include <nlohmann/json.hpp>

#include "check/check_mesh.h"
#include "mesh/element_tables.h"
#include "mesh/mesh.h"
#include "mesh/topology.h"
#include "util/error.h"

using namespace hc;

namespace {

std::int32_t node(Mesh& m, Vec3 p) {
  m.nodes.push_back(p);
  return static_cast<std::int32_t>(m.nodes.size() - 1);
}

// Hex [lo, hi], reusing any existing node at the same position (exact match), so that
// neighbouring hexes share nodes unless `fresh` asks for new ones.
void add_box(Mesh& m, Vec3 lo, Vec3 hi, bool fresh = false) {
  const Vec3 p[8] = {{lo.x, lo.y, lo.z}, {hi.x, lo.y, lo.z}, {hi.x, hi.y, lo.z}, {lo.x, hi.y, lo.z},
                     {lo.x, lo.y, hi.z}, {hi.x, lo.y, hi.z}, {hi.x, hi.y, hi.z}, {lo.x, hi.y, hi.z}};
  std::vector<std::int32_t> ids;
  for (const Vec3& x : p) {
    std::int32_t id = -1;
    if (!fresh)
      for (std::size_t i = 0; i < m.nodes.size(); ++i)
        if (m.nodes[i] == x) id = static_cast<std::int32_t>(i);
    ids.push_back(id >= 0 ? id : node(m, x));
  }
  m.block(ElemType::Hex8).add(ids);
}

std::size_t count(const CheckReport& r, CheckRule rule) { return r.count(rule); }

// Every rule other than the listed ones has count 0.
void expect_only(const CheckReport& r, std::initializer_list<CheckRule> rules) {
  for (int k = 0; k < kNumCheckRules; ++k) {
    const auto rule = static_cast<CheckRule>(k);
    if (std::find(rules.begin(), rules.end(), rule) == rules.end()) {
      EXPECT_EQ(r.count(rule), 0u) << to_string(rule) << "\n" << format_check_report(r);
    }
  }
}

const CheckIssue* first_issue(const CheckReport& r, CheckRule rule) {
  for (const auto& is : r.issues)
    if (is.rule == rule) return &is;
  return nullptr;
}

}  // namespace

TEST(Check, TwoHexesSharingAFacePass) {
  Mesh m;
  add_box(m, {0, 0, 0}, {1, 1, 1});
  add_box(m, {1, 0, 0}, {2, 1, 1});
  const CheckReport r = check_mesh(m);
  EXPECT_TRUE(r.passed()) << format_check_report(r);
  EXPECT_EQ(r.boundary_quads, 10u);
  EXPECT_EQ(r.boundary_triangles, 0u);
  EXPECT_EQ(r.interior_faces, 1u);
  EXPECT_TRUE(r.issues.empty());
  expect_only(r, {});
}

TEST(Check, HexFaceTouchedByTwoTetsFails) {
  // Top face 4-5-6-7 of the unit hex, split by the diagonal 4-6 into two tets with apex 8.
  Mesh m;
  add_box(m, {0, 0, 0}, {1, 1, 1});
  const auto a = node(m, {0.5, 0.5, 2});
  m.block(ElemType::Tet4).add({4, 5, 6, a});
  m.block(ElemType::Tet4).add({4, 6, 7, a});
  const CheckReport r = check_mesh(m);
  EXPECT_FALSE(r.passed());
  EXPECT_FALSE(r.conformal());
  EXPECT_EQ(count(r, CheckRule::QuadTouchesTriangles), 1u);  // one quad face
  expect_only(r, {CheckRule::QuadTouchesTriangles});
  const CheckIssue* is = first_issue(r, CheckRule::QuadTouchesTriangles);
  ASSERT_NE(is, nullptr);
  EXPECT_EQ(is->element, 0);  // the hex
  EXPECT_EQ(is->other_element, 1);  // the first tet
  EXPECT_EQ(r.boundary_quads, 6u);  // the touched face is not matched
  EXPECT_EQ(r.boundary_triangles, 6u);
  EXPECT_EQ(r.interior_faces, 1u);  // the tets share 4-6-apex
}

TEST(Check, HexFaceTouchedByOneTetAndHalfExposedFails) {
  Mesh m;
  add_box(m, {0, 0, 0}, {1, 1, 1});
  const auto a = node(m, {0.5, 0.5, 2});
  m.block(ElemType::Tet4).add({4, 5, 6, a});
  const CheckReport r = check_mesh(m);
  EXPECT_FALSE(r.passed());
  EXPECT_EQ(count(r, CheckRule::QuadTouchesTriangles), 1u);
  expect_only(r, {CheckRule::QuadTouchesTriangles});
}

TEST(Check, QuadSharingThreeNodesWithAnotherQuadFails) {
  // The upper hex uses 4, 5, 6 of the lower hex's top face and its own fourth node, raised
  // out of the plane so that no node lies inside the other face.
  Mesh m;
  add_box(m, {0, 0, 0}, {1, 1, 1});
  const auto d = node(m, {0, 1, 1.3});
  const auto t0 = node(m, {0, 0, 2}), t1 = node(m, {1, 0, 2}), t2 = node(m, {1, 1, 2}), t3 = node(m, {0, 1, 2});
  m.block(ElemType::Hex8).add({4, 5, 6, d, t0, t1, t2, t3});
  const CheckReport r = check_mesh(m);
  EXPECT_FALSE(r.passed());
  EXPECT_EQ(count(r, CheckRule::QuadSharesThreeNodes), 1u);
  expect_only(r, {CheckRule::QuadSharesThreeNodes});
  const CheckIssue* is = first_issue(r, CheckRule::QuadSharesThreeNodes);
  ASSERT_NE(is, nullptr);
  EXPECT_EQ(is->element, 0);
  EXPECT_EQ(is->other_element, 1);
  EXPECT_EQ(r.boundary_quads, 12u);
}

TEST(Check, PyramidFailsAndIsCounted) {
  Mesh m;
  m.nodes = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}, {0.5, 0.5, 1}};
  m.block(ElemType::Pyramid5).add({0, 1, 2, 3, 4});
  const CheckReport r = check_mesh(m);
  EXPECT_TRUE(r.conformal());
  EXPECT_FALSE(r.passed());
  EXPECT_EQ(count(r, CheckRule::Pyramid), 1u);
  expect_only(r, {CheckRule::Pyramid});
  EXPECT_EQ(r.boundary_quads, 1u);
  EXPECT_EQ(r.boundary_triangles, 4u);
}

TEST(Check, InvertedTetFails) {
  Mesh m;
  m.nodes = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
  m.block(ElemType::Tet4).add({0, 2, 1, 3});
  const CheckReport r = check_mesh(m);
  EXPECT_TRUE(r.conformal());
  EXPECT_FALSE(r.passed());
  EXPECT_EQ(count(r, CheckRule::Inverted), 1u);
  expect_only(r, {CheckRule::Inverted});
  EXPECT_EQ(r.boundary_triangles, 4u);
}

// A hex the mesher once wrote (pillow_block_prt2, coarse): every corner positive, but its
// trilinear map folds between them and CalculiX stopped with "nonpositive jacobian".
TEST(Check, HexFoldedBetweenPositiveCornersFails) {
  Mesh m;
  m.nodes = {{20.35238111, 7.7223729, 19.22416723}, {22.9893996, 6.25, 13.80775003},   {22.8300838, 10.43668539, 15.4617511},
             {22.29266314, 8.31015694, 16.93005269}, {21.54905509, 8.73489241, 19.41254248}, {23.67957239, 8.48606597, 17.72262099},
             {23.17874412, 9.5613921, 16.96139756},  {20.14823023, 8.94130461, 18.16835916}};
  m.block(ElemType::Hex8).add({0, 1, 2, 3, 4, 5, 6, 7});
  const CheckReport r = check_mesh(m);
  EXPECT_FALSE(r.passed());
  EXPECT_EQ(count(r, CheckRule::Inverted), 1u);
  expect_only(r, {CheckRule::Inverted});
  ASSERT_NE(first_issue(r, CheckRule::Inverted), nullptr);
  EXPECT_NE(first_issue(r, CheckRule::Inverted)->detail.find("folds inside"), std::string::npos)
      << first_issue(r, CheckRule::Inverted)->detail;
  // Its quadratic version with straight edges has the same map: also refused.
  Mesh q;
  q.nodes = m.nodes;
  static constexpr int e[12][2] = {{0, 1}, {1, 2}, {2, 3}, {3, 0}, {4, 5}, {5, 6}, {6, 7}, {7, 4}, {0, 4}, {1, 5}, {2, 6}, {3, 7}};
  std::vector<std::int32_t> c{0, 1, 2, 3, 4, 5, 6, 7};
  for (const auto& k : e) c.push_back(node(q, (m.nodes[static_cast<std::size_t>(k[0])] + m.nodes[static_cast<std::size_t>(k[1])]) * 0.5));
  q.block(ElemType::Hex20).add(c);
  EXPECT_EQ(count(check_mesh(q), CheckRule::Inverted), 1u);
}

// A quadratic hex whose mid-edge node is pulled deep into the element: straight corners are fine,
// the curved map folds near that edge.
TEST(Check, CurvedHexFoldedByAMidEdgeNodeFails) {
  Mesh q;
  q.nodes = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}, {0, 0, 1}, {1, 0, 1}, {1, 1, 1}, {0, 1, 1}};
  static constexpr int e[12][2] = {{0, 1}, {1, 2}, {2, 3}, {3, 0}, {4, 5}, {5, 6}, {6, 7}, {7, 4}, {0, 4}, {1, 5}, {2, 6}, {3, 7}};
  std::vector<std::int32_t> c{0, 1, 2, 3, 4, 5, 6, 7};
  for (const auto& k : e) c.push_back(node(q, (q.nodes[static_cast<std::size_t>(k[0])] + q.nodes[static_cast<std::size_t>(k[1])]) * 0.5));
  q.block(ElemType::Hex20).add(c);
  ASSERT_TRUE(check_mesh(q).passed());
  q.nodes[static_cast<std::size_t>(c[8])] = {0.5, 0.7, 0.7};  // mid-edge node of edge 0-1
  const CheckReport r = check_mesh(q);
  EXPECT_EQ(count(r, CheckRule::Inverted), 1u) << format_check_report(r);
  ASSERT_NE(first_issue(r, CheckRule::Inverted), nullptr);
  EXPECT_NE(first_issue(r, CheckRule::Inverted)->detail.find("folds inside"), std::string::npos);
}

// A twisted hex (top turned 150 degrees) is positive everywhere: not folded.
TEST(Check, StronglyTwistedButValidHexPasses) {
  Mesh m;
  for (int k = 0; k < 2; ++k)
    for (int i = 0; i < 4; ++i) {
      const double a = (i * 90.0 + 45.0 + k * 150.0) * 3.14159265358979 / 180;
      m.nodes.push_back({std::cos(a), std::sin(a), static_cast<double>(k)});
    }
  m.block(ElemType::Hex8).add({0, 1, 2, 3, 4, 5, 6, 7});
  const CheckReport r = check_mesh(m);
  EXPECT_TRUE(r.passed()) << format_check_report(r);
}

TEST(Check, HangingNodesOnEdges) {
  // One 2x1x1 hex under two unit hexes: the two middle nodes of the upper pair lie on the
  // long top edges of the lower hex.
  Mesh m;
  add_box(m, {0, 0, 0}, {2, 1, 1});
  add_box(m, {0, 0, 1}, {1, 1, 2});
  add_box(m, {1, 0, 1}, {2, 1, 2});
  const CheckReport r = check_mesh(m);
  EXPECT_FALSE(r.passed());
  EXPECT_EQ(count(r, CheckRule::HangingNode), 2u);
  expect_only(r, {CheckRule::HangingNode});
  const CheckIssue* is = first_issue(r, CheckRule::HangingNode);
  ASSERT_NE(is, nullptr);
  EXPECT_EQ(is->element, 0);
  EXPECT_NE(is->detail.find("edge"), std::string::npos) << is->detail;
}

TEST(Check, HangingNodeOnAFace) {
  // Four tets fan around a node at the centre of the hex's top face: the centre node hangs
  // inside the quad, and the coplanar triangles overlap the quad.
  Mesh m;
  add_box(m, {0, 0, 0}, {1, 1, 1});
  const auto c = node(m, {0.5, 0.5, 1}), a = node(m, {0.5, 0.5, 2});
  m.block(ElemType::Tet4).add({4, 5, c, a});
  m.block(ElemType::Tet4).add({5, 6, c, a});
  m.block(ElemType::Tet4).add({6, 7, c, a});
  m.block(ElemType::Tet4).add({7, 4, c, a});
  const CheckReport r = check_mesh(m);
  EXPECT_FALSE(r.passed());
  EXPECT_EQ(count(r, CheckRule::HangingNode), 1u);
  EXPECT_EQ(count(r, CheckRule::QuadTouchesTriangles), 1u);
  expect_only(r, {CheckRule::HangingNode, CheckRule::QuadTouchesTriangles});
  const CheckIssue* is = first_issue(r, CheckRule::HangingNode);
  ASSERT_NE(is, nullptr);
  EXPECT_EQ(is->node, c);
  EXPECT_EQ(is->element, 0);
  EXPECT_NE(is->detail.find("face S2"), std::string::npos) << is->detail;
}

TEST(Check, HangingNodesOnAFaceAndItsEdges) {
  // A 2x2x1 hex under four unit hexes: four edge midpoints and the face centre hang.
  Mesh m;
  add_box(m, {0, 0, 0}, {2, 2, 1});
  for (int i = 0; i < 2; ++i)
    for (int j = 0; j < 2; ++j) add_box(m, {double(i), double(j), 1}, {i + 1.0, j + 1.0, 2});
  const CheckReport r = check_mesh(m);
  EXPECT_EQ(count(r, CheckRule::HangingNode), 5u);
  expect_only(r, {CheckRule::HangingNode});
}

TEST(Check, ThreeElementsOnOneFace) {
  // Two hexes stacked on the same top face of a third (overlapping): the face has three users,
  // and the shorter hex's top nodes hang on the taller one's vertical edges.
  Mesh m;
  add_box(m, {0, 0, 0}, {1, 1, 1});
  add_box(m, {0, 0, 1}, {1, 1, 2});
  add_box(m, {0, 0, 1}, {1, 1, 3});
  const CheckReport r = check_mesh(m);
  EXPECT_FALSE(r.passed());
  EXPECT_EQ(count(r, CheckRule::NonmanifoldFace), 1u);
  EXPECT_EQ(count(r, CheckRule::HangingNode), 4u);
  expect_only(r, {CheckRule::NonmanifoldFace, CheckRule::HangingNode});
  const CheckIssue* is = first_issue(r, CheckRule::NonmanifoldFace);
  ASSERT_NE(is, nullptr);
  EXPECT_EQ(is->element, 0);
  EXPECT_NE(is->detail.find("3 elements"), std::string::npos) << is->detail;
}

TEST(Check, DuplicatedNodesAreACrack) {
  // Two hexes touching along x = 1 but with their own copies of the four shared nodes.
  Mesh m;
  add_box(m, {0, 0, 0}, {1, 1, 1});
  add_box(m, {1, 0, 0}, {2, 1, 1}, /*fresh=*/true);
  const CheckReport r = check_mesh(m);
  EXPECT_FALSE(r.passed());
  EXPECT_EQ(count(r, CheckRule::CoincidentNodes), 8u);  // each of the 4 pairs, both ways
  expect_only(r, {CheckRule::CoincidentNodes});
  EXPECT_EQ(r.boundary_quads, 12u);
}

TEST(Check, FoldedTetsHaveTheSameWinding) {
  // Two positive tets on the same side of their shared face 0-1-2.
  Mesh m;
  m.nodes = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0.2, 0.2, 1}, {0.2, 0.2, 0.5}};
  m.block(ElemType::Tet4).add({0, 1, 2, 3});
  m.block(ElemType::Tet4).add({0, 1, 2, 4});
  const CheckReport r = check_mesh(m);
  EXPECT_FALSE(r.passed());
  EXPECT_EQ(count(r, CheckRule::Orientation), 1u);
  expect_only(r, {CheckRule::Orientation});
}

// Hex [0,1]^3; a prism whose quad side is the hex's face x = 1 (triangle 1, 5, e at y = 0
// swept to 2, 6, f at y = 1); a tet on the prism's end triangle at y = 0, apex at y = -1.
Mesh hex_prism_tet() {
  Mesh m;
  add_box(m, {0, 0, 0}, {1, 1, 1});
  const auto e = node(m, {2, 0, 0}), f = node(m, {2, 1, 0});
  m.block(ElemType::Prism6).add({1, 5, e, 2, 6, f});
  const auto apex = node(m, {1.2, -1, 0.2});
  m.block(ElemType::Tet4).add({1, e, 5, apex});
  return m;
}

TEST(Check, ConformalHexPrismTetMeshPasses) {
  const Mesh m = hex_prism_tet();
  const CheckReport r = check_mesh(m);
  EXPECT_TRUE(r.passed()) << format_check_report(r);
  expect_only(r, {});
  EXPECT_EQ(r.interior_faces, 2u);
  EXPECT_EQ(r.boundary_quads, 5u + 2u);
  EXPECT_EQ(r.boundary_triangles, 1u + 3u);
}

TEST(Check, TheBoundaryFacesItFindsAreTopologysInItsOrder) {
  const Mesh m = hex_prism_tet();
  std::vector<ElementFace> found;
  CheckOptions opt;
  opt.boundary = &found;
  const CheckReport r = check_mesh(m, opt);
  const std::vector<ElementFace> expected = boundary_faces(m);
  ASSERT_EQ(found.size(), expected.size());
  EXPECT_EQ(found.size(), r.boundary_quads + r.boundary_triangles);
  for (std::size_t i = 0; i < found.size(); ++i) {
    EXPECT_EQ(found[i].nodes, expected[i].nodes) << i;  // outward, in the same order
    EXPECT_EQ(found[i].elem.block, expected[i].elem.block) << i;
    EXPECT_EQ(found[i].elem.index, expected[i].elem.index) << i;
  }
}

TEST(Check, CoplanarNeighboursOnAFlatBoundaryPass) {
  // A tet beside the hex sharing only the edge 1-2, its triangle 1-t-2 in the hex's bottom
  // plane z = 0: a triangle next to (not on) a quad in the same plane is no contact.
  Mesh m;
  add_box(m, {0, 0, 0}, {1, 1, 1});
  const auto t = node(m, {2, 0.5, 0});
  const auto u = node(m, {1.5, 0.5, 1});
  m.block(ElemType::Tet4).add({1, t, 2, u});
  const CheckReport r = check_mesh(m);
  EXPECT_TRUE(r.passed()) << format_check_report(r);
  expect_only(r, {});
}

TEST(Check, TriangleInsideAQuadWithoutSharedNodes) {
  // A tet whose base triangle lies inside the hex's top face, touching none of its nodes:
  // its three base nodes hang inside the face and the triangle overlaps the quad.
  Mesh m;
  add_box(m, {0, 0, 0}, {1, 1, 1});
  const auto p = node(m, {0.2, 0.2, 1}), q = node(m, {0.8, 0.2, 1}), s = node(m, {0.5, 0.8, 1});
  const auto a = node(m, {0.5, 0.4, 1.5});
  m.block(ElemType::Tet4).add({p, q, s, a});
  const CheckReport r = check_mesh(m);
  EXPECT_FALSE(r.passed());
  EXPECT_EQ(count(r, CheckRule::QuadTouchesTriangles), 1u);
  EXPECT_EQ(count(r, CheckRule::HangingNode), 3u);
  expect_only(r, {CheckRule::QuadTouchesTriangles, CheckRule::HangingNode});
  const CheckIssue* is = first_issue(r, CheckRule::QuadTouchesTriangles);
  ASSERT_NE(is, nullptr);
  EXPECT_NE(is->detail.find("coplanar"), std::string::npos) << is->detail;
}

TEST(Check, CoplanarTriangleCrossingAQuadWithNoNodeInside) {
  // The tet's base triangle lies in the plane of the hex's top face and overlaps it, but no node
  // of either lies inside the other (their edges cross): only the overlap test can see it.
  Mesh m;
  add_box(m, {0, 0, 0}, {1, 1, 1});
  const auto a = node(m, {0.5, -0.3, 1}), b = node(m, {1.3, 0.5, 1}), c = node(m, {-0.3, 0.5, 1});
  const auto apex = node(m, {0.5, 0.2, 1.5});
  m.block(ElemType::Tet4).add({a, b, c, apex});
  const CheckReport r = check_mesh(m);
  EXPECT_FALSE(r.passed());
  EXPECT_EQ(count(r, CheckRule::QuadTouchesTriangles), 1u);
  expect_only(r, {CheckRule::QuadTouchesTriangles});
  // Lifted off the plane by far more than the tolerance it is no contact.
  m.nodes[static_cast<std::size_t>(a)].z = m.nodes[static_cast<std::size_t>(b)].z =
      m.nodes[static_cast<std::size_t>(c)].z = 1.01;
  EXPECT_TRUE(check_mesh(m).passed());
}

namespace {
// Hex20 copies of the hex8 elements of m (the first `quadratic` of them), mid-edge nodes shared
// through a map keyed by the edge unless `share` is false.
Mesh make_hex20(const Mesh& m, std::size_t quadratic, bool share) {
  Mesh q;
  q.nodes = m.nodes;
  std::map<std::pair<int, int>, std::int32_t> mid;
  const auto& b = m.blocks[0];
  for (std::size_t e = 0; e < b.size(); ++e) {
    const auto n = b.element(e);
    if (e >= quadratic) {
      q.block(ElemType::Hex8).add(n);
      continue;
    }
    std::vector<std::int32_t> conn(n.begin(), n.end());
    for (const auto& ed : element_table(ElemType::Hex8).edges) {
      const auto key = std::minmax(n[ed[0]], n[ed[1]]);
      auto it = share ? mid.find(key) : mid.end();
      if (it == mid.end()) {
        q.nodes.push_back((m.nodes[n[ed[0]]] + m.nodes[n[ed[1]]]) * 0.5);
        it = mid.insert_or_assign(key, static_cast<std::int32_t>(q.nodes.size() - 1)).first;
      }
      conn.push_back(it->second);
    }
    q.block(ElemType::Hex20).add(conn);
  }
  return q;
}
}  // namespace

TEST(Check, QuadraticHexesSharingMidEdgeNodesPass) {
  Mesh m;
  add_box(m, {0, 0, 0}, {1, 1, 1});
  add_box(m, {1, 0, 0}, {2, 1, 1});
  const CheckReport r = check_mesh(make_hex20(m, 2, true));
  EXPECT_TRUE(r.passed()) << format_check_report(r);
  expect_only(r, {});
}

TEST(Check, QuadraticHexesWithTheirOwnMidEdgeNodesFail) {
  // Each hex20 has its own copy of the four mid-edge nodes of the shared face.
  Mesh m;
  add_box(m, {0, 0, 0}, {1, 1, 1});
  add_box(m, {1, 0, 0}, {2, 1, 1});
  const CheckReport r = check_mesh(make_hex20(m, 2, false));
  EXPECT_FALSE(r.passed());
  EXPECT_EQ(count(r, CheckRule::MidsideMismatch), 4u);
  expect_only(r, {CheckRule::MidsideMismatch});
}

TEST(Check, LinearNextToQuadraticFails) {
  Mesh m;
  add_box(m, {0, 0, 0}, {1, 1, 1});
  add_box(m, {1, 0, 0}, {2, 1, 1});
  const CheckReport r = check_mesh(make_hex20(m, 1, true));
  EXPECT_EQ(count(r, CheckRule::MidsideMismatch), 4u);
  expect_only(r, {CheckRule::MidsideMismatch});
  const CheckIssue* is = first_issue(r, CheckRule::MidsideMismatch);
  ASSERT_NE(is, nullptr);
  EXPECT_NE(is->detail.find("linear"), std::string::npos) << is->detail;
}

TEST(Check, EmptyMeshDoesNotPass) {
  const CheckReport r = check_mesh(Mesh{});
  EXPECT_FALSE(r.passed());
  EXPECT_TRUE(r.conformal());
}

TEST(Check, BadNodeReferenceIsBadInput) {
  Mesh m;
  m.nodes = {{0, 0, 0}};
  m.block(ElemType::Tet4).add({0, 0, 0, 7});
  EXPECT_THROW(check_mesh(m), Error);
}

TEST(Check, JsonAndTextName) {
  Mesh m;
  add_box(m, {0, 0, 0}, {1, 1, 1});
  const auto a = node(m, {0.5, 0.5, 2});
  m.block(ElemType::Tet4).add({4, 5, 6, a});
  const CheckReport r = check_mesh(m);
  const nlohmann::json j = check_to_json(r);
  EXPECT_EQ(j["passed"], false);
  EXPECT_EQ(j["counts"]["quad_touches_triangles"], 1);
  EXPECT_EQ(j["boundary_faces"]["quads"], 1 * 6);
  ASSERT_EQ(j["issues"].size(), 1u);
  EXPECT_EQ(j["issues"][0]["rule"], "quad_touches_triangles");
  EXPECT_EQ(j["issues"][0]["element"], 0);
  const std::string text = format_check_report(r);
  EXPECT_NE(text.find("FAILED"), std::string::npos);
  EXPECT_NE(text.find("[quad_touches_triangles] element 0"), std::string::npos) << text;
}

TEST(Check, LargeGridIsFastAndPasses) {
  // 60^3 = 216,000 hexes with perturbed interior nodes: conformal, so it passes; the time
  // bound keeps the checker near-linear (1M elements take a few seconds).
  const int n = 60;
  Mesh m;
  auto id = [&](int i, int j, int k) { return i + (n + 1) * (j + (n + 1) * k); };
  for (int k = 0; k <= n; ++k)
    for (int j = 0; j <= n; ++j)
      for (int i = 0; i <= n; ++i) {
        const bool inner = i > 0 && j > 0 && k > 0 && i < n && j < n && k < n;
        const double w = inner ? 0.15 * std::sin(12.9898 * i + 78.233 * j + 37.719 * k) : 0.0;
        m.nodes.push_back({i + w, j - w, k + 0.5 * w});
      }
  auto& b = m.block(ElemType::Hex8);
  for (int k = 0; k < n; ++k)
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i)
        b.add({id(i, j, k), id(i + 1, j, k), id(i + 1, j + 1, k), id(i, j + 1, k), id(i, j, k + 1),
               id(i + 1, j, k + 1), id(i + 1, j + 1, k + 1), id(i, j + 1, k + 1)});
  const auto t0 = std::chrono::steady_clock::now();
  const CheckReport r = check_mesh(m);
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_TRUE(r.passed()) << format_check_report(r);
  EXPECT_EQ(r.boundary_quads, std::size_t(6 * n * n));
  EXPECT_EQ(r.interior_faces, std::size_t(3 * n * n * (n - 1)));
  EXPECT_LT(s, 20.0);
}

TEST(Check, NonFiniteCoordinateIsBadInput) {
  Mesh m;
  m.nodes = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, std::nan("")}};
  m.block(ElemType::Tet4).add({0, 1, 2, 3});
  try {
    check_mesh(m);
    FAIL() << "expected an error";
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), ErrorKind::BadInput);
    EXPECT_NE(std::string(e.what()).find("node 3"), std::string::npos) << e.what();
  }
}
