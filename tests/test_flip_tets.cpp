// flip_tets: edge removal and 2-3 flips on tiny inline meshes (exact counts, volume, unchanged
// boundary, conformity with a neighbouring prism, regions kept apart), boundary edge removal
// (a flat boundary quad's diagonal swapped, only on the input and only between tets), and on a
// jittered TetGen lattice (fewer bad tets, never a worse one, same boundary).
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <cmath>
#include <numbers>
#include <set>

#include "boundary_geometry.h"
#include "positive_tet.h"
#include "check/check_mesh.h"
#include "mesh/geometry.h"
#include "mesh/topology.h"
#include "mesher/flip_tets.h"
#include "mesher/improve_nodes.h"
#include "mesher/sample_tet_meshes.h"
#include "mesher/surface_distance.h"
#include "mesher/triangle_search.h"
#include "quality/mesh_quality.h"

namespace {

using namespace hc;

// An equilateral triangle r0 r1 r2 (side 1) in z = 0 and two apexes on its axis at -h and +h.
Mesh bipyramid_nodes(double h) {
  Mesh m;
  const double s3 = std::sqrt(3.0);
  m.nodes = {{0, 0, 0}, {1, 0, 0}, {0.5, s3 / 2, 0}, {0.5, s3 / 6, -h}, {0.5, s3 / 6, h}};
  return m;
}
constexpr std::int32_t kP = 3, kS = 4;  // the apexes below and above

// The three tets around the axis edge (p, s).
Mesh three_around_the_axis(double h, bool one_in_another_region = false) {
  Mesh m = bipyramid_nodes(h);
  auto& b = m.block(ElemType::Tet4);
  for (std::int32_t i = 0; i < 3; ++i) b.add({kP, kS, i, (i + 1) % 3}, one_in_another_region && i == 0 ? 2 : 1);
  return m;
}

// The two tets on the triangle.
Mesh two_on_the_triangle(double h) {
  Mesh m = bipyramid_nodes(h);
  auto& b = m.block(ElemType::Tet4);
  b.add({0, 1, 2, kS});
  b.add({1, 0, 2, kP});
  return m;
}

std::set<FaceKey> boundary_keys(const Mesh& m) {
  std::set<FaceKey> s;
  for (const ElementFace& f : boundary_faces(m)) s.insert(face_key(f));
  return s;
}

// Elements of any type below scaled Jacobian t.
std::ptrdiff_t below(const Mesh& m, double t) {
  const auto q = element_min_scaled_jacobians(m);
  return std::count_if(q.begin(), q.end(), [t](double v) { return v < t; });
}

double min_sj(const Mesh& m) {
  const auto q = element_min_scaled_jacobians(m);
  return q.empty() ? 1.0 : *std::min_element(q.begin(), q.end());
}

FlipOptions eager() {
  FlipOptions o;
  o.target = 0.7;  // every tet is a candidate
  return o;
}

TEST(FlipTets, ThreeTetsAroundAShortRingBecomeTwo) {
  Mesh m = three_around_the_axis(1.0);
  const auto before = boundary_keys(m);
  const double vol = measure_quality(m).total_volume, q0 = min_sj(m);
  FlipReport r;
  flip_tets(m, eager(), &r);
  EXPECT_EQ(r.edge_removals, 1u);
  EXPECT_EQ(r.flips23, 0u);
  ASSERT_EQ(m.num_elements(ElemType::Tet4), 2u);
  EXPECT_EQ(r.tets_before, 3u);
  EXPECT_EQ(r.tets_after, 2u);
  EXPECT_EQ(boundary_keys(m), before);
  EXPECT_NEAR(measure_quality(m).total_volume, vol, 1e-12);
  EXPECT_GT(min_sj(m), q0 + 0.3);  // 0.217 -> 0.562
  EXPECT_NEAR(r.min_after, min_sj(m), 1e-15);
  EXPECT_TRUE(check_mesh(m).passed());
  // The regions stay with the tets: both new ones take the ring's region.
  EXPECT_EQ(m.blocks[0].region, (std::vector<std::int32_t>{1, 1}));
}

TEST(FlipTets, TwoFlatTetsBecomeThree) {
  Mesh m = two_on_the_triangle(0.1);
  const auto before = boundary_keys(m);
  const double q0 = min_sj(m);
  FlipReport r;
  flip_tets(m, eager(), &r);
  EXPECT_EQ(r.flips23, 1u);
  EXPECT_EQ(r.edge_removals, 0u);
  ASSERT_EQ(m.num_elements(ElemType::Tet4), 3u);
  EXPECT_EQ(boundary_keys(m), before);
  EXPECT_GT(min_sj(m), q0 + 0.01);  // 0.148 -> 0.168
  EXPECT_TRUE(check_mesh(m).passed());
}

TEST(FlipTets, NoFlipWhenNothingGetsBetter) {
  Mesh three = three_around_the_axis(0.1);  // two tets would be worse (0.148 < 0.168)
  Mesh two = two_on_the_triangle(1.0);      // three tets would be worse (0.217 < 0.562)
  FlipReport r3, r2;
  flip_tets(three, eager(), &r3);
  flip_tets(two, eager(), &r2);
  EXPECT_EQ(r3.flips23 + r3.edge_removals, 0u);
  EXPECT_EQ(r2.flips23 + r2.edge_removals, 0u);
  EXPECT_EQ(three.num_elements(), 3u);
  EXPECT_EQ(two.num_elements(), 2u);
}

TEST(FlipTets, TetsOfTwoRegionsAreNotMerged) {
  Mesh m = three_around_the_axis(1.0, true);
  FlipReport r;
  flip_tets(m, eager(), &r);
  EXPECT_EQ(r.edge_removals + r.flips23, 0u);
  EXPECT_EQ(m.num_elements(ElemType::Tet4), 3u);
}

TEST(FlipTets, AnOpenRingIsABoundaryEdgeAndStays) {
  Mesh m = three_around_the_axis(1.0);
  auto& b = m.blocks[0];
  b.conn.resize(8);  // two of the three tets: the axis edge is now on the boundary
  b.region.resize(2);
  const auto before = boundary_keys(m);
  FlipReport r;
  flip_tets(m, eager(), &r);
  EXPECT_EQ(r.edge_removals, 0u);
  EXPECT_EQ(boundary_keys(m), before);
  EXPECT_TRUE(check_mesh(m).passed());
}

TEST(FlipTets, AFaceSharedWithAPrismStaysConformal) {
  // A prism on the outer face (s, r0, r1) of the ring: the flip must keep that face whole.
  Mesh m = three_around_the_axis(1.0);
  m.blocks[0].region.clear();
  const std::int32_t base = static_cast<std::int32_t>(m.nodes.size());
  // The prism's far triangle: the face's nodes moved outwards along its normal.
  const Vec3 a = m.nodes[kS], b = m.nodes[0], c = m.nodes[1];
  Vec3 n = cross(b - a, c - a);
  n = n * (0.5 / norm(n));
  const Vec3 centre = (m.nodes[0] + m.nodes[1] + m.nodes[2] + m.nodes[kP] + m.nodes[kS]) * 0.2;
  if (dot(n, (a + b + c) * (1.0 / 3) - centre) < 0) n = n * -1.0;
  m.nodes.push_back(a + n);
  m.nodes.push_back(b + n);
  m.nodes.push_back(c + n);
  auto& pb = m.block(ElemType::Prism6);
  pb.add({kS, 0, 1, base, base + 1, base + 2});
  if (min_scaled_jacobian(ElemType::Prism6, pb.element(0), m.nodes) < 0) {
    pb.conn = {kS, 1, 0, base, base + 2, base + 1};
  }
  ASSERT_GT(min_scaled_jacobian(ElemType::Prism6, pb.element(0), m.nodes), 0);
  ASSERT_TRUE(check_mesh(m).passed());
  const auto before = boundary_keys(m);
  FlipReport r;
  flip_tets(m, eager(), &r);
  EXPECT_EQ(r.edge_removals, 1u);
  EXPECT_EQ(m.num_elements(ElemType::Tet4), 2u);
  EXPECT_EQ(m.num_elements(ElemType::Prism6), 1u);
  EXPECT_EQ(boundary_keys(m), before);
  const CheckReport cr = check_mesh(m);
  EXPECT_TRUE(cr.passed()) << format_check_report(cr);
}

// The kite p a s b in z = 0 (long diagonal p s, short a b) under apex c: the tets (p, s, a, c)
// and (p, s, c, b) around the boundary edge p s. b is raised by b_z.
constexpr std::int32_t kKiteP = 0, kKiteS = 1, kKiteA = 2, kKiteB = 3, kKiteC = 4;
Mesh kite_under_apex(double b_z = 0) {
  Mesh m;
  m.nodes = {{-1, 0, 0}, {1, 0, 0}, {0, -0.4, 0}, {0, 0.4, b_z}, {0, 0, 0.6}};
  add_positive_tet(m, {kKiteP, kKiteS, kKiteA, kKiteC});
  add_positive_tet(m, {kKiteP, kKiteS, kKiteC, kKiteB});
  return m;
}

// The input: the plane z = lift, or two planes rising at slope from it along the x axis (a
// crease along p s).
Surface floor_under_kite(double slope = 0, double lift = 0) {
  Surface s;
  const double y = 3 * slope + lift, x = lift;
  s.vertices = {{-3, -3, y}, {3, -3, y}, {3, 0, x}, {-3, 0, x}, {3, 3, y}, {-3, 3, y}};
  s.triangles = {{0, 2, 1}, {0, 3, 2}, {3, 4, 2}, {3, 5, 4}};
  return s;
}

FaceKey key_of(std::int32_t a, std::int32_t b, std::int32_t c) {
  ElementFace f;
  f.size = 3;
  f.nodes = {a, b, c, -1};
  return face_key(f);
}

TEST(FlipTets, AFlatBoundaryQuadSwapsItsLongDiagonalWhenTheInputIsThere) {
  Mesh m = kite_under_apex();
  const Surface input = floor_under_kite();
  const TriangleSearch search(input, 1.0);
  const double vol = measure_quality(m).total_volume, q0 = min_sj(m);
  FlipOptions opt = eager();
  opt.input_search = &search;
  FlipReport r;
  flip_tets(m, opt, &r);
  EXPECT_EQ(r.boundary_edge_removals, 1u);
  EXPECT_EQ(r.edge_removals + r.flips23, 0u);
  ASSERT_EQ(m.num_elements(ElemType::Tet4), 2u);
  const auto after = boundary_keys(m);
  EXPECT_TRUE(after.count(key_of(kKiteP, kKiteA, kKiteB)) && after.count(key_of(kKiteS, kKiteA, kKiteB)));
  EXPECT_FALSE(after.count(key_of(kKiteP, kKiteS, kKiteA)) || after.count(key_of(kKiteP, kKiteS, kKiteB)));
  EXPECT_EQ(after.size(), 6u);
  EXPECT_NEAR(measure_quality(m).total_volume, vol, 1e-12);  // the quad is flat
  std::printf("worst tet %.3f -> %.3f\n", q0, min_sj(m));
  EXPECT_GT(min_sj(m), q0 + 0.1);
  const CheckReport cr = check_mesh(m);
  EXPECT_TRUE(cr.passed()) << format_check_report(cr);

  // Without the input to check against, the boundary stays.
  Mesh held = kite_under_apex();
  const auto before = boundary_keys(held);
  flip_tets(held, eager(), &r);
  EXPECT_EQ(r.boundary_edge_removals, 0u);
  EXPECT_EQ(boundary_keys(held), before);
}

TEST(FlipTets, ABoundaryQuadKeepsItsDiagonalWhenFoldedOffTheInputOrHeldByAPrism) {
  // Flips m against the input: no boundary edge may be removed, the boundary stays.
  const auto expect_no_swap = [](Mesh m, const Surface& input) {
    const TriangleSearch search(input, 1.0);
    FlipOptions opt = eager();
    opt.input_search = &search;
    const auto before = boundary_keys(m);
    FlipReport r;
    flip_tets(m, opt, &r);
    EXPECT_EQ(r.boundary_edge_removals, 0u);
    EXPECT_EQ(boundary_keys(m), before);
    return m;
  };
  // Folded: b raised, the quad's two faces 51 degrees apart. The input 2 above (as where the
  // fit took its moves back): the new diagonal is no farther from it than the old.
  expect_no_swap(kite_under_apex(0.5), floor_under_kite(0, 2));
  // On a crease of the input along p s (faces 16 degrees apart, under the 20 allowed): the new
  // diagonal a b would leave the input by 0.05, the old one lies on it.
  {
    Mesh m = kite_under_apex();
    const double slope = std::tan(8 * std::numbers::pi / 180);
    m.nodes[kKiteA].z = m.nodes[kKiteB].z = 0.4 * slope;
    expect_no_swap(m, floor_under_kite(slope));
  }
  // A prism under the face (p, s, b): that face is no boundary face, the edge not a boundary edge.
  {
    Mesh m = kite_under_apex();
    const auto base = static_cast<std::int32_t>(m.nodes.size());
    for (const std::int32_t v : {kKiteP, kKiteS, kKiteB}) m.nodes.push_back(m.nodes[static_cast<std::size_t>(v)] + Vec3{0, 0, -0.5});
    auto& pb = m.block(ElemType::Prism6);
    pb.add({kKiteP, kKiteS, kKiteB, base, base + 1, base + 2});
    if (min_scaled_jacobian(ElemType::Prism6, pb.element(0), m.nodes) < 0) pb.conn = {kKiteP, kKiteB, kKiteS, base, base + 2, base + 1};
    ASSERT_TRUE(check_mesh(m).passed());
    EXPECT_TRUE(check_mesh(expect_no_swap(m, floor_under_kite())).passed());
  }
}

TEST(FlipTets, AJitteredLatticeGetsFewerBadTetsAndNoWorseOne) {
  Mesh m = jittered_lattice_tets(6, 6, 6, 0.45, 11);
  const auto before = boundary_geometry(m);  // interior nodes may go: ids change
  const double vol = measure_quality(m).total_volume, q0 = min_sj(m);
  const auto bad0 = below(m, 0.2);
  ASSERT_GT(bad0, 10);
  FlipOptions opt;
  std::vector<double> fractions;
  opt.progress = [&](double f) { fractions.push_back(f); };
  const FlipReport r = flip_and_smooth_tets(m, opt);
  ASSERT_FALSE(fractions.empty());
  EXPECT_TRUE(std::is_sorted(fractions.begin(), fractions.end()));
  EXPECT_GE(fractions.front(), 0.0);
  EXPECT_DOUBLE_EQ(fractions.back(), 1.0);
  EXPECT_GT(r.edge_removals, 0u);
  EXPECT_GT(r.collapses, 0u);  // 19, all inside
  EXPECT_EQ(r.boundary_collapses, 0u);
  EXPECT_GT(r.joint_improved, 0u);  // moved together around the elements still below 0.2
  EXPECT_LE(r.joint_improved, r.joint_patches);
  std::printf("below 0.2: %td -> %td, worst %.4f -> %.4f, joint patches %zu (%zu improved)\n", bad0, below(m, 0.2), q0,
              min_sj(m), r.joint_patches, r.joint_improved);
  EXPECT_LT(below(m, 0.2), bad0 / 4);  // 218 -> 28
  EXPECT_GT(min_sj(m), 5 * q0);         // 0.006 -> 0.060
  EXPECT_NEAR(r.min_after, min_sj(m), 1e-15);
  EXPECT_EQ(boundary_geometry(m), before);
  EXPECT_NEAR(measure_quality(m).total_volume, vol, 1e-9 * vol);
  const CheckReport cr = check_mesh(m);
  EXPECT_TRUE(cr.passed()) << format_check_report(cr);
}

// The whole sequence runs again while some type's worst is still below the joint target and
// the last round raised it: more rounds never leave a type's worst lower, and they stop at once
// where nothing is below the target.
TEST(FlipTets, AnotherRoundRunsOnlyWhileItRaisesAWorstBelowTheTarget) {
  const Mesh start = jittered_lattice_tets(6, 6, 6, 0.45, 11);
  const double vol = measure_quality(start).total_volume;
  Mesh one = start, more = start;
  FlipOptions opt;
  opt.rounds = 1;
  const FlipReport r1 = flip_and_smooth_tets(one, opt);
  EXPECT_EQ(r1.rounds, 1);
  opt.rounds = 3;
  const FlipReport r3 = flip_and_smooth_tets(more, opt);
  std::printf("one round: worst %.4f, %td below 0.2; %d rounds: worst %.4f, %td below 0.2\n", min_sj(one), below(one, 0.2),
              r3.rounds, min_sj(more), below(more, 0.2));
  ASSERT_LT(min_sj(one), 0.2);  // the first round leaves some below the target
  EXPECT_GE(r3.rounds, 2);
  EXPECT_LE(r3.rounds, 3);
  EXPECT_GE(min_sj(more), min_sj(one));
  EXPECT_LT(below(more, 0.2), below(one, 0.2));
  EXPECT_GE(r3.edge_removals, r1.edge_removals);  // counts add up over the rounds
  EXPECT_NEAR(r3.min_after, min_sj(more), 1e-15);
  EXPECT_NEAR(measure_quality(more).total_volume, vol, 1e-9 * vol);
  const CheckReport cr = check_mesh(more);
  EXPECT_TRUE(cr.passed()) << format_check_report(cr);

  Mesh regular = jittered_lattice_tets(4, 4, 4, 0.0, 11);  // Kuhn tets, 0.41: nothing below 0.2
  ASSERT_GE(min_sj(regular), 0.2);
  EXPECT_EQ(flip_and_smooth_tets(regular, opt).rounds, 1);
}

// The joint moves, splits and rounds aim a little above the 0.2 the pipeline needs (the
// default joint_target): fewer elements are left just above the bar, where the next change of
// the mesh would take them below it, and the worst is no lower. (The count below 0.2 itself may
// rise a little, 21 -> 25 here, as the moves share their freedom with more elements; the
// pipeline asks for each type's worst.)
TEST(FlipTets, TheDefaultAimLeavesHeadroomOverTheBar) {
  const Mesh start = jittered_lattice_tets(6, 6, 6, 0.45, 11);
  Mesh at_bar = start, with_margin = start;
  FlipOptions bar;
  bar.joint_target = 0.2;
  flip_and_smooth_tets(at_bar, bar);
  const FlipOptions defaults;
  ASSERT_GT(defaults.joint_target, 0.2);
  const FlipReport r = flip_and_smooth_tets(with_margin, defaults);
  std::printf("below 0.2 / 0.22 / 0.25: aim 0.2 %td / %td / %td, worst %.4f; aim %.2f %td / %td / %td, worst %.4f\n",
              below(at_bar, 0.2), below(at_bar, 0.22), below(at_bar, 0.25), min_sj(at_bar), defaults.joint_target,
              below(with_margin, 0.2), below(with_margin, 0.22), below(with_margin, 0.25), min_sj(with_margin));
  EXPECT_LT(below(with_margin, 0.22), below(at_bar, 0.22));  // 48 -> 40
  EXPECT_LT(below(with_margin, 0.25), below(at_bar, 0.25));  // 114 -> 85
  EXPECT_GE(min_sj(with_margin), min_sj(at_bar));
  EXPECT_NEAR(r.min_after, min_sj(with_margin), 1e-15);
  const CheckReport cr = check_mesh(with_margin);
  EXPECT_TRUE(cr.passed()) << format_check_report(cr);
}

// With the input surface given, the boundary nodes on the box's flat faces slide on them: the
// worst elements, which have nodes on the surface, get better than with the boundary held; the
// nodes stay on their faces, those on the box's edges and corners stay put, and the volume stays.
TEST(FlipTets, BoundaryNodesSlideOnTheSmoothSurfaceOnly) {
  const Mesh start = jittered_lattice_tets(6, 6, 6, 0.45, 11);
  const Surface box = boundary_surface(start);
  const TriangleSearch search(box, 1.0);
  Mesh held = start, slid = start;
  FlipOptions opt;
  opt.split = false;  // the slides alone (the input would let boundary edges be split and swapped too)
  opt.boundary_max_turn_deg = 0;
  const FlipReport rh = flip_and_smooth_tets(held, opt);
  opt.input = &box;
  opt.input_search = &search;
  const FlipReport rs = flip_and_smooth_tets(slid, opt);
  EXPECT_EQ(rh.boundary_slides, 0u);
  EXPECT_GT(rs.boundary_slides, 0u);
  std::printf("worst with the boundary held %.4f, slid %.4f (%zu moves)\n", min_sj(held), min_sj(slid), rs.boundary_slides);
  EXPECT_GT(min_sj(slid), min_sj(held) + 0.01);
  EXPECT_NEAR(measure_quality(slid).total_volume, 216.0, 1e-9);
  const auto on_box_edges = [](const Mesh& m) {  // positions of the nodes on two or three box faces
    std::set<std::array<double, 3>> out;
    for (const ElementFace& f : boundary_faces(m))
      for (int k = 0; k < f.size; ++k) {
        const Vec3& p = m.nodes[static_cast<std::size_t>(f.nodes[static_cast<std::size_t>(k)])];
        int on_faces = 0;
        for (int a = 0; a < 3; ++a) on_faces += std::abs(p[a]) < 1e-12 || std::abs(p[a] - 6) < 1e-12;
        EXPECT_GE(on_faces, 1) << "off the box: " << p.x << " " << p.y << " " << p.z;
        if (on_faces >= 2) out.insert({p.x, p.y, p.z});
      }
    return out;
  };
  EXPECT_EQ(on_box_edges(slid), on_box_edges(start));
  EXPECT_NE(boundary_geometry(slid), boundary_geometry(start));
  const CheckReport cr = check_mesh(slid);
  EXPECT_TRUE(cr.passed()) << format_check_report(cr);
}

}  // namespace
