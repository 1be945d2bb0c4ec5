// Planar faces triangulated through the lattice's columns: exact counts on boxes, the surface
// stays closed, outward and of the same volume, faces off the axes stay, and the hexes reach the
// faces after recombination.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <numbers>

#include "box_surface.h"
#include "mesh/geometry.h"
#include "mesher/grid_planar_faces.h"
#include "mesher/mesh_size.h"
#include "mesher/place_points.h"
#include "mesher/recombine.h"
#include "mesher/tetrahedralize.h"

using namespace hc;

namespace {

// unit_square_box scaled by `scale` and its corners then mapped by f.
template <class F>
Surface box(int n, double scale, F&& f) {
  return unit_square_box(n, [&](const Vec3& p) { return f(p * scale); });
}

Surface box(int n, double scale) {
  return box(n, scale, [](const Vec3& p) { return p; });
}

Lattice unit_lattice(const Vec3& base) {
  Lattice l;
  l.base = base;
  l.spacing = 1;
  l.count = {8, 8, 8};
  return l;
}

// Closed and consistently oriented: every directed edge once, its reverse once.
void expect_closed(const Surface& s) {
  std::map<std::pair<std::int32_t, std::int32_t>, int> directed;
  for (const auto& t : s.triangles)
    for (int k = 0; k < 3; ++k) ++directed[{t[static_cast<std::size_t>(k)], t[static_cast<std::size_t>((k + 1) % 3)]}];
  for (const auto& [e, n] : directed) {
    EXPECT_EQ(n, 1);
    EXPECT_EQ(directed.count({e.second, e.first}), 1u) << e.first << "-" << e.second;
  }
}

double frac(double x) { return x - std::floor(x); }

}  // namespace

TEST(GridPlanarFaces, BoxFacesTakeTheLatticeColumns) {
  // 4x4 unit squares a face: 9 inner vertices each; columns at 0.25 + m: 1.25, 2.25, 3.25 keep
  // 0.5 from the outline (0.25 does not).
  Surface s = box(4, 1);
  ASSERT_EQ(s.vertices.size(), 98u);
  PlanarGridReport r;
  PlanarGridOptions o;
  o.fill_rounds = 0;  // the columns alone (the fill: below)
  grid_planar_faces(s, unit_lattice({0.25, 0.25, 0.25}), o, &r);
  EXPECT_EQ(r.faces, 6u);
  EXPECT_EQ(r.grid_vertices, 54u);
  EXPECT_EQ(r.removed_vertices, 54u);
  EXPECT_EQ(r.triangles_before, 192u);
  EXPECT_EQ(r.triangles_after, 192u);  // 25 vertices, 16 on the outline: 32 triangles a face
  EXPECT_NEAR(r.area_fraction, 1.0, 1e-12);
  EXPECT_EQ(s.vertices.size(), 98u);
  expect_closed(s);
  EXPECT_NEAR(enclosed_volume(s), 64.0, 1e-9);
  // Every vertex off the box's edges is a lattice column on its face.
  std::size_t on_columns = 0;
  for (const Vec3& p : s.vertices) {
    int on_faces = 0, on_column = 0;
    for (int k = 0; k < 3; ++k) {
      on_faces += std::abs(p[k]) < 1e-12 || std::abs(p[k] - 4) < 1e-12;
      on_column += std::abs(frac(p[k]) - 0.25) < 1e-12;
    }
    if (on_faces == 1 && on_column == 2) ++on_columns;
  }
  EXPECT_EQ(on_columns, 54u);
  for (const auto& t : s.triangles) {
    const Vec3 n = normalized(cross(s.vertices[static_cast<std::size_t>(t[1])] - s.vertices[static_cast<std::size_t>(t[0])],
                                    s.vertices[static_cast<std::size_t>(t[2])] - s.vertices[static_cast<std::size_t>(t[0])]));
    EXPECT_NEAR(std::abs(n.x) + std::abs(n.y) + std::abs(n.z), 1.0, 1e-12);
  }
}

TEST(GridPlanarFaces, TheStripAlongADenseOutlineIsFilled) {
  // An 8-cube with vertices 0.25 apart on its edges, columns from 1.45 (0.45 is too near): without
  // the fill the 1.45 wide strips are fans of thin triangles from the outermost columns; the
  // fill's vertices keep 0.3 from the outline and widen the smallest angle.
  const auto smallest_angle = [](const Surface& s) {
    double worst = 180;
    for (const auto& t : s.triangles)
      for (int k = 0; k < 3; ++k) {
        const Vec3& p = s.vertices[static_cast<std::size_t>(t[static_cast<std::size_t>(k)])];
        const Vec3 u = normalized(s.vertices[static_cast<std::size_t>(t[static_cast<std::size_t>((k + 1) % 3)])] - p);
        const Vec3 v = normalized(s.vertices[static_cast<std::size_t>(t[static_cast<std::size_t>((k + 2) % 3)])] - p);
        worst = std::min(worst, std::acos(std::clamp(dot(u, v), -1.0, 1.0)) * 180 / std::numbers::pi);
      }
    return worst;
  };
  const Lattice l = unit_lattice({0.45, 0.45, 0.45});
  PlanarGridOptions bare;
  bare.fill_rounds = 0;
  Surface plain = box(32, 0.25), filled = plain;
  PlanarGridReport rp, rf;
  grid_planar_faces(plain, l, bare, &rp);
  grid_planar_faces(filled, l, {}, &rf);
  EXPECT_EQ(rp.faces, 6u);
  EXPECT_EQ(rf.faces, 6u);
  EXPECT_EQ(rp.grid_vertices, 6u * 49u);  // 1.45 .. 7.45
  EXPECT_GT(rf.grid_vertices, rp.grid_vertices);
  expect_closed(filled);
  EXPECT_NEAR(enclosed_volume(filled), 512.0, 1e-9);
  std::printf("smallest angle %.1f without the fill, %.1f with (%zu vertices added)\n", smallest_angle(plain),
              smallest_angle(filled), rf.grid_vertices - rp.grid_vertices);
  EXPECT_GT(smallest_angle(filled), smallest_angle(plain) + 5);
  // Every vertex off the cube's edges keeps 0.3 from them (the outline).
  for (const Vec3& p : filled.vertices) {
    double to_edge = 8;
    int on_faces = 0;
    for (int k = 0; k < 3; ++k) on_faces += std::abs(p[k]) < 1e-12 || std::abs(p[k] - 8) < 1e-12;
    if (on_faces != 1) continue;
    for (int k = 0; k < 3; ++k)
      if (std::abs(p[k]) > 1e-12 && std::abs(p[k] - 8) > 1e-12) to_edge = std::min({to_edge, p[k], 8 - p[k]});
    EXPECT_GE(to_edge, 0.3 - 1e-12);
  }
}

TEST(GridPlanarFaces, FacesOffTheAxesStay) {
  // Turned by 20 degrees about z: only the top and bottom face along the lattice's axes.
  const double c = std::cos(20 * std::numbers::pi / 180), sn = std::sin(20 * std::numbers::pi / 180);
  Surface s = box(1, 6, [&](const Vec3& p) { return Vec3{c * p.x - sn * p.y, sn * p.x + c * p.y, p.z}; });
  const Surface before = s;
  PlanarGridReport r;
  grid_planar_faces(s, unit_lattice({0.1, 0.1, 0.1}), {}, &r);
  EXPECT_EQ(r.faces, 2u);
  EXPECT_GT(r.grid_vertices, 2u * 9u);
  EXPECT_NEAR(r.area_fraction, 1.0 / 3.0, 1e-12);
  expect_closed(s);
  EXPECT_NEAR(enclosed_volume(s), 216.0, 1e-9);
  // The turned sides keep their two triangles each (8 vertices of the box, all kept).
  for (std::size_t v = 0; v < before.vertices.size(); ++v) EXPECT_EQ(norm(s.vertices[v] - before.vertices[v]), 0.0);
  std::size_t side_triangles = 0;
  for (const auto& t : s.triangles) {
    const Vec3 n = cross(s.vertices[static_cast<std::size_t>(t[1])] - s.vertices[static_cast<std::size_t>(t[0])],
                         s.vertices[static_cast<std::size_t>(t[2])] - s.vertices[static_cast<std::size_t>(t[0])]);
    side_triangles += std::abs(n.z) < 1e-9;
  }
  EXPECT_EQ(side_triangles, 8u);
}

TEST(GridPlanarFaces, SmallFacesStay) {
  Surface s = box(1, 1.2);
  PlanarGridReport r;
  grid_planar_faces(s, unit_lattice({0.6, 0.6, 0.6}), {}, &r);  // 1.44 < 2 spacing^2 a face
  EXPECT_EQ(r.faces, 0u);
  EXPECT_EQ(s.triangles.size(), 12u);
}

TEST(GridPlanarFaces, HexesReachTheFaces) {
  // A 4-cell cube triangulated by its corners only, lattice planes on its faces: the 27 inner
  // points alone give (almost) no hex with a face on the surface; through the face columns the 2x2 cells
  // under each face become hexes too.
  const auto hexes = [](bool grid) {
    Surface s = box(1, 4);
    const Lattice l = unit_lattice({0, 0, 0});
    PlanarGridOptions o;
    o.fill_rounds = 0;  // the columns alone: the exact count below
    if (grid) grid_planar_faces(s, l, o);
    PointOptions po;
    po.spacing = 1;
    po.lattice = l;
    const auto pts = place_points(s, po);
    EXPECT_EQ(pts.size(), 27u);
    const Mesh tets = tetrahedralize(s, pts, {}, {});
    const Mesh m = recombine(tets, {});
    std::size_t n = 0, touching = 0;
    for (const auto& b : m.blocks)
      if (b.type == ElemType::Hex8)
        for (std::size_t e = 0; e < b.size(); ++e) {
          ++n;
          int on_top = 0;
          for (const auto v : b.element(e)) on_top += std::abs(m.nodes[static_cast<std::size_t>(v)].z - 4) < 1e-12;
          touching += on_top == 4;
        }
    return std::pair{n, touching};
  };
  const auto [plain, plain_touching] = hexes(false);
  const auto [gridded, gridded_touching] = hexes(true);
  EXPECT_EQ(gridded_touching, 4u);
  EXPECT_LT(plain_touching, gridded_touching);  // without: at most one hex on the face's corners
  EXPECT_EQ(gridded, 32u);  // the 8 inner cells and 4 under each face
  EXPECT_LT(plain, gridded);
}
