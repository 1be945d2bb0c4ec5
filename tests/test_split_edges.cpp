// split_edges: a sliver inside five tets is mended by a node on its longest edge (exact volume,
// unchanged boundary, the check passes); boundary edges are split only onto the input surface.
#include <gtest/gtest.h>

#include <utility>
#include <array>

#include "boundary_geometry.h"
#include "positive_tet.h"
#include "check/check_mesh.h"
#include "mesh/geometry.h"
#include "mesher/split_edges.h"
#include "mesher/triangle_search.h"
#include "quality/mesh_quality.h"

namespace {

using namespace hc;

// The classic sliver a b c d: a and b (one diagonal of the unit square) at z = 0, c and d (the
// other) at z = eps. Above the edge c d stands apex P, below the edge a b apex Q, each with the
// two tets on the sliver's faces on its side: five tets, a b and c d inner edges.
Mesh sliver_in_five(double eps) {
  Mesh m;
  m.nodes = {{0, 0, 0}, {1, 1, 0}, {1, 0, eps}, {0, 1, eps}, {0.5, 0.5, 1}, {0.5, 0.5, -1}};  // a b c d P Q
  const auto add = [&](std::array<std::int32_t, 4> t) { add_positive_tet(m, t); };
  add({0, 1, 2, 3});  // the sliver
  add({2, 3, 0, 4});
  add({2, 3, 1, 4});
  add({0, 1, 2, 5});
  add({0, 1, 3, 5});
  return m;
}

// All the meshes here are tets only.
double min_sj(const Mesh& m) { return measure_quality(m).family(ElemFamily::Tet).min_scaled_jacobian; }

TEST(SplitEdges, ANodeOnTheSliversLongestEdgeMendsItAndKeepsTheVolumeAndBoundary) {
  Mesh m = sliver_in_five(0.02);
  ASSERT_TRUE(check_mesh(m).passed());
  const double q0 = min_sj(m), v0 = measure_quality(m).total_volume;
  ASSERT_LT(q0, 0.05);
  const auto boundary = boundary_geometry(m);
  SplitReport r;
  split_edges(m, {}, &r);
  EXPECT_GE(r.splits, 1u);
  EXPECT_EQ(r.boundary_splits, 0u);
  EXPECT_NEAR(r.min_tet_before, q0, 1e-12);
  EXPECT_NEAR(r.min_tet_after, min_sj(m), 1e-12);
  // Each split turns the three tets around a b (or c d) into six.
  EXPECT_EQ(m.num_elements(), 5u + 3u * r.splits);
  EXPECT_EQ(m.nodes.size(), 6u + r.splits);
  EXPECT_GT(min_sj(m), 0.2);
  EXPECT_NEAR(measure_quality(m).total_volume, v0, 1e-12);
  EXPECT_EQ(boundary_geometry(m), boundary);  // the same faces, as the new node is inside
  const CheckReport cr = check_mesh(m);
  EXPECT_TRUE(cr.passed()) << format_check_report(cr);
  // Nothing is left below the target to split again.
  split_edges(m, {}, &r);
  EXPECT_EQ(r.splits, 0u);
}

TEST(SplitEdges, BoundaryEdgesAreSplitOnlyOntoTheInputSurface) {
  // The sliver alone: all its edges are on the boundary.
  Mesh m = sliver_in_five(0.02);
  m.blocks[0].conn.resize(4);
  SplitReport r;
  split_edges(m, {}, &r);
  EXPECT_EQ(r.splits, 0u);
  EXPECT_EQ(m.num_elements(), 1u);
  EXPECT_EQ(m.nodes.size(), 6u);

  // With the input: a plane facing down 0.3 below a b (the sliver's faces on a b face down), the
  // middle of the edge goes down onto it and the sliver becomes two tets of which neither is flat.
  Surface floor;
  floor.vertices = {{-1, -1, -0.3}, {-1, 2, -0.3}, {2, 2, -0.3}, {2, -1, -0.3}};
  floor.triangles = {{0, 1, 2}, {0, 2, 3}};
  const TriangleSearch search(floor, 0.5);
  SplitOptions so;
  so.surface = &floor;
  so.input = &search;
  split_edges(m, so, &r);
  ASSERT_EQ(r.splits, 1u);
  EXPECT_EQ(r.boundary_splits, 1u);
  ASSERT_EQ(m.nodes.size(), 7u);
  const Vec3 mid = m.nodes[6];
  EXPECT_LT(norm(search.closest(mid).point - mid), 1e-12);
  EXPECT_EQ(m.num_elements(), 2u);
  EXPECT_NEAR(mid.z, -0.3, 1e-12);
  EXPECT_GT(min_sj(m), 0.2);
  EXPECT_TRUE(check_mesh(m).passed());

  // Facing up, the plane is another sheet of the surface: nothing goes onto it.
  Mesh again = sliver_in_five(0.02);
  again.blocks[0].conn.resize(4);
  for (auto& t : floor.triangles) std::swap(t[1], t[2]);
  const TriangleSearch up(floor, 0.5);
  so.input = &up;
  split_edges(again, so, &r);
  EXPECT_EQ(r.splits, 0u);
}

}  // namespace
