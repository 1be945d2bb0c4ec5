// The lattice the tetrahedralizer's interior points come from: its frame and offset on boxes
// whose answer is known, and a box whose lattice recombines into hexes only.
#include <gtest/gtest.h>

#include <cmath>
#include <map>

#include "box_surface.h"
#include "mesh/geometry.h"
#include "mesher/lattice_frame.h"
#include "mesher/place_points.h"
#include "mesher/recombine.h"
#include "mesher/tetrahedralize.h"

using namespace hc;

namespace {

Vec3 rotate(const Vec3& p, double ax, double ay, double az) {
  Vec3 q{p.x, p.y * std::cos(ax) - p.z * std::sin(ax), p.y * std::sin(ax) + p.z * std::cos(ax)};
  q = {q.x * std::cos(ay) + q.z * std::sin(ay), q.y, -q.x * std::sin(ay) + q.z * std::cos(ay)};
  return {q.x * std::cos(az) - q.y * std::sin(az), q.x * std::sin(az) + q.y * std::cos(az), q.z};
}

double signed_volume(const Surface& s) {
  double v = 0;
  for (const auto& t : s.triangles)
    v += triple(s.vertices[static_cast<std::size_t>(t[0])], s.vertices[static_cast<std::size_t>(t[1])],
                s.vertices[static_cast<std::size_t>(t[2])]);
  return v / 6;
}

}  // namespace

TEST(LatticeFrame, AxisAlignedBoxKeepsTheCoordinateAxes) {
  const Surface s = unit_square_box(2, [](Vec3 p) { return Vec3{2 * p.x, p.y, 3 * p.z}; });
  ASSERT_NEAR(signed_volume(s), 48.0, 1e-12);
  const Frame f = lattice_frame(s);
  EXPECT_EQ(f[0], (Vec3{1, 0, 0}));
  EXPECT_EQ(f[1], (Vec3{0, 1, 0}));
  EXPECT_EQ(f[2], (Vec3{0, 0, 1}));
  EXPECT_DOUBLE_EQ(frame_alignment(s, f), 1.0);
}

TEST(LatticeFrame, RotatedBoxGivesItsOwnAxes) {
  const double ax = 0.35, ay = -0.6, az = 0.2;
  const Surface s = unit_square_box(2, [&](Vec3 p) { return rotate(Vec3{2 * p.x, p.y, 3 * p.z}, ax, ay, az); });
  const Frame f = lattice_frame(s);
  EXPECT_NEAR(frame_alignment(s, f), 1.0, 1e-12);
  for (const Vec3 e : {Vec3{1, 0, 0}, Vec3{0, 1, 0}, Vec3{0, 0, 1}}) {
    const Vec3 r = rotate(e, ax, ay, az);
    double best = 0;
    for (const Vec3& g : f) best = std::max(best, std::abs(dot(g, r)));
    EXPECT_NEAR(best, 1.0, 1e-12);
  }
  EXPECT_NEAR(triple(f[0], f[1], f[2]), 1.0, 1e-12);  // right-handed
}

TEST(LatticeOffset, PutsTheFirstPlaneAGapInsideEachFace) {
  // Faces at z = 0.25 (facing -z) and 2.25 (facing +z): planes at 0.75 + m are 0.5 inside both.
  const Surface s = unit_square_box(1, [](Vec3 p) { return Vec3{p.x, p.y, 0.25 + 2 * p.z}; });
  EXPECT_DOUBLE_EQ(lattice_offset(s, {0, 0, 1}, 1.0, 0.5), 0.75);
  // With no gap required the planes may lie on the faces.
  EXPECT_DOUBLE_EQ(lattice_offset(s, {0, 0, 1}, 1.0, 0.0), 0.25);
}

TEST(PlacePoints, BoxLatticeRecombinesIntoHexesOnly) {
  // A 4-cell box whose surface lies on the lattice: the interior lattice points are the 27 nodes
  // at depth 1 or more, and TetGen's tets of the whole lattice recombine into its 64 cubes.
  const Surface s = unit_square_box(4, [](Vec3 p) { return p; });
  PointOptions po;
  po.spacing = 1;
  po.align_grid = false;  // centred in the box: on the surface's lattice
  PointReport pr;
  const auto pts = place_points(s, po, &pr);
  EXPECT_EQ(pts.size(), 27u);
  EXPECT_EQ(pr.grid_points, 27u);
  EXPECT_EQ(pr.grid_pushed, 0u);
  for (const Vec3& p : pts)
    for (int k = 0; k < 3; ++k) EXPECT_EQ(p[k], std::round(p[k]));
  TetgenOptions to;
  to.radius_edge = 0;  // no refinement: the lattice is all TetGen meshes
  const Mesh tets = tetrahedralize(s, pts, {}, to);
  EXPECT_EQ(tets.nodes.size(), 125u);
  RecombineReport rr;
  const Mesh m = recombine(tets, {}, &rr);
  EXPECT_EQ(m.num_elements(ElemType::Hex8), 64u);
  EXPECT_EQ(m.num_elements(ElemType::Tet4), 0u);
  EXPECT_EQ(m.num_elements(ElemType::Prism6), 0u);
  EXPECT_DOUBLE_EQ(rr.hex_volume_ratio, 1.0);
}

TEST(PlacePoints, RotatedBoxGridFollowsTheBox) {
  // The same box turned: the grid turns with it, so every interior point sits a whole number of
  // cells (plus the common offset) along the box's axes.
  const double ax = 0.3, ay = 0.5, az = -0.4;
  const Surface s = unit_square_box(4, [&](Vec3 p) { return rotate(p * 2.0, ax, ay, az); });
  PointOptions po;
  po.spacing = 2;
  PointReport pr;
  const auto pts = place_points(s, po, &pr);
  // Planes half a cell inside the faces: 4 x 4 x 4 points.
  EXPECT_EQ(pts.size(), 64u);
  EXPECT_NEAR(pr.grid_alignment, 1.0, 1e-12);
  for (const Vec3& p : pts)
    for (int k = 0; k < 3; ++k) {
      const double c = dot(p, pr.grid_axes[static_cast<std::size_t>(k)]) / po.spacing - pr.grid_offset[k];
      EXPECT_NEAR(c, std::round(c), 1e-9);
    }
  // No point nearer the surface than the clearance after the push.
  for (const Vec3& p : pts) {
    double d = 1e300;
    const Vec3 q = rotate(p, 0, 0, -az);  // back to the box frame, step by step
    const Vec3 r = rotate(Vec3{q.x, q.y, q.z}, 0, -ay, 0);
    const Vec3 b = rotate(r, -ax, 0, 0);
    for (int k = 0; k < 3; ++k) d = std::min({d, b[k], 8.0 - b[k]});
    EXPECT_GE(d, po.grid_clearance * po.spacing * 0.9 - 1e-9);
  }
}
