// The mesher: surface checks and repairs on tiny inline surfaces, the TetGen wrapper on a cube,
// the points/tets stages on samples, the `mesh` command's contract, and the whole pipeline on
// every sample (output checked, volume, boundary distance, outside readers).
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <fmt/format.h>
#include <nlohmann/json.hpp>
#include <string>

#include "positive_tet.h"
#include "check/check_mesh.h"
#include "io/mesh_io.h"
#include "mesh/geometry.h"
#include "mesh/topology.h"
#include "mesher/improve_nodes.h"
#include "mesher/mesh_pipeline.h"
#include "mesher/fit_boundary.h"
#include "mesher/mesh_size.h"
#include "mesher/peel_slivers.h"
#include "mesher/pillow_boundary.h"
#include "mesher/place_points.h"
#include "mesher/prepare_surface.h"
#include "mesher/stage_progress.h"
#include "mesher/surface_distance.h"
#include "mesher/tetrahedralize.h"
#include "mesher/triangle_search.h"
#include "quality/mesh_quality.h"
#include "util/error.h"
#include "box_surface.h"

namespace fs = std::filesystem;
using namespace hc;

namespace {

fs::path tmp(const std::string& name) { return fs::path(HC_TEST_TMP) / ("mesher_" + name); }

// Axis-aligned box surface, outward.
Surface box(Vec3 lo, Vec3 hi, std::int32_t first = 0) {
  Surface s;
  for (int i = 0; i < 8; ++i) s.vertices.push_back({i & 1 ? hi.x : lo.x, i & 2 ? hi.y : lo.y, i & 4 ? hi.z : lo.z});
  const std::array<std::array<std::int32_t, 4>, 6> quads{{{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4},
                                                          {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}}};
  for (const auto& q : quads) {
    s.triangles.push_back({first + q[0], first + q[1], first + q[2]});
    s.triangles.push_back({first + q[0], first + q[2], first + q[3]});
  }
  return s;
}

Surface unit_cube() { return box({0, 0, 0}, {1, 1, 1}); }

Surface join(const Surface& a, const Surface& b) {
  Surface s = a;
  const auto off = static_cast<std::int32_t>(a.vertices.size());
  s.vertices.insert(s.vertices.end(), b.vertices.begin(), b.vertices.end());
  for (auto t : b.triangles) s.triangles.push_back({t[0] + off, t[1] + off, t[2] + off});
  return s;
}

// A sphere about the origin: the faces of an n x n x n box of unit squares projected onto it.
Surface sphere(double radius, int n) {
  return unit_square_box(n, [&](Vec3 p) {
    const Vec3 c = p - Vec3{n / 2.0, n / 2.0, n / 2.0};
    return c * (radius / norm(c));
  });
}

// A spherical shell of radii 1 and 0.7, its inner sphere facing into the void (or outward, the
// way some exporters write it).
Surface spherical_shell(bool void_faces_inward = true) {
  Surface inner = sphere(0.7, 12);
  if (void_faces_inward)
    for (auto& t : inner.triangles) std::swap(t[1], t[2]);
  return join(sphere(1.0, 16), inner);
}

// Runs f, expects hc::Error of this kind whose message contains every needle.
template <class F>
void expect_error(F&& f, ErrorKind kind, std::initializer_list<const char*> needles) {
  try {
    f();
    ADD_FAILURE() << "no error";
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), kind) << e.what();
    for (const char* n : needles) EXPECT_NE(std::string(e.what()).find(n), std::string::npos) << "'" << n << "' not in: " << e.what();
  }
}

double mesh_volume(const Mesh& m) {
  double v = 0;
  for_each_element(m, [&](ElemRef, std::span<const std::int32_t> nodes, ElemType t) { v += element_volume(t, nodes, m.nodes); });
  return v;
}

std::string run_capture(const std::string& cmd, int* rc) {
  std::string out;
  FILE* p = popen((cmd + " 2>&1").c_str(), "r");
  if (!p) return out;
  char buf[4096];
  while (std::fgets(buf, sizeof buf, p)) out += buf;
  const int st = pclose(p);
  *rc = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
  return out;
}

}  // namespace

// ---- surface checks ----------------------------------------------------------------------

TEST(PrepareSurface, ClosedCubePassesUnchanged) {
  PrepareReport r;
  const Surface s = prepare_surface(unit_cube(), {}, &r);
  EXPECT_EQ(s.triangles.size(), 12u);
  EXPECT_NEAR(r.volume, 1.0, 1e-12);
  EXPECT_EQ(r.components, 1u);
  EXPECT_EQ(r.flipped_triangles, 0u);
}

TEST(PrepareSurface, OpenSurfaceIsRefusedNamingTheEdges) {
  Surface s = unit_cube();
  s.triangles.pop_back();  // removes triangle 11 (0-based): a hole with edges 1-7, 7-5, 5-1
  expect_error([&] { prepare_surface(s); }, ErrorKind::BadInput, {"not closed", "3 found", "edge 1-7", "--repair"});
  PrepareOptions o;
  o.repair = true;
  // Half a face is no small hole: refused even with repair, unless the limit allows it.
  expect_error([&] { prepare_surface(s, o); }, ErrorKind::BadInput, {"holes too large", "3 edges"});
  o.max_hole_perimeter = 2.5;  // x the bounding-box diagonal
  PrepareReport r;
  const Surface fixed = prepare_surface(s, o, &r);
  EXPECT_EQ(r.filled_holes, 1u);
  EXPECT_TRUE(analyse_surface(fixed).closed());
  EXPECT_NEAR(r.volume, 1.0, 1e-12);
}

TEST(PrepareSurface, OneFlippedTriangleIsNamedAndRepaired) {
  Surface s = unit_cube();
  std::swap(s.triangles[5][1], s.triangles[5][2]);
  expect_error([&] { prepare_surface(s); }, ErrorKind::BadInput, {"not consistently oriented", "triangle 5"});
  PrepareOptions o;
  o.repair = true;
  PrepareReport r;
  const Surface fixed = prepare_surface(s, o, &r);
  EXPECT_EQ(r.flipped_triangles, 1u);
  EXPECT_NEAR(r.volume, 1.0, 1e-12);
}

TEST(PrepareSurface, InwardNormalsAreNamedAndRepaired) {
  Surface s = unit_cube();
  for (auto& t : s.triangles) std::swap(t[1], t[2]);
  expect_error([&] { prepare_surface(s); }, ErrorKind::BadInput, {"not outward oriented", "inward"});
  PrepareOptions o;
  o.repair = true;
  PrepareReport r;
  prepare_surface(s, o, &r);
  EXPECT_EQ(r.flipped_triangles, 12u);
  EXPECT_NEAR(r.volume, 1.0, 1e-12);
}

TEST(PrepareSurface, SelfIntersectionIsRefusedEvenWithRepair) {
  // Two interpenetrating boxes, each closed and outward: together they intersect.
  const Surface s = join(unit_cube(), box({0.5, 0.5, 0.5}, {1.5, 1.5, 1.5}));
  PrepareOptions o;
  o.repair = true;
  expect_error([&] { prepare_surface(s, o); }, ErrorKind::BadInput, {"intersects itself", "triangle", "centroid"});
}

TEST(PrepareSurface, DuplicateTriangleIsNamedAndRemoved) {
  Surface s = unit_cube();
  s.triangles.push_back(s.triangles[3]);
  expect_error([&] { prepare_surface(s); }, ErrorKind::BadInput, {"duplicate", "triangle 12", "repeats triangle 3"});
  PrepareOptions o;
  o.repair = true;
  PrepareReport r;
  const Surface fixed = prepare_surface(s, o, &r);
  EXPECT_EQ(r.removed_duplicates, 1u);
  EXPECT_EQ(fixed.triangles.size(), 12u);
}

TEST(PrepareSurface, NonManifoldEdgeIsRefused) {
  // Two boxes sharing the edge x=1,y=1 (z in [0,1]) through the same vertex ids.
  Surface s = join(unit_cube(), box({1, 1, 0}, {2, 2, 1}));
  // Merge the second box's vertices 0 (1,1,0) and 4 (1,1,1) into the first's 3 and 7.
  for (auto& t : s.triangles)
    for (auto& v : t) v = v == 8 ? 3 : (v == 12 ? 7 : v);
  expect_error([&] { prepare_surface(s); }, ErrorKind::BadInput, {"not manifold", "edge 3-7"});
}

TEST(PrepareSurface, DegenerateTriangleIsRefused) {
  Surface s = unit_cube();
  s.vertices.push_back({0.5, 0, 0});
  s.triangles.push_back({0, 8, 1});
  expect_error([&] { prepare_surface(s); }, ErrorKind::BadInput, {"degenerate", "triangle 12"});
}

TEST(PrepareSurface, InnerVoidIsKeptAndMeshedAround) {
  Surface inner = box({0.25, 0.25, 0.25}, {0.75, 0.75, 0.75});
  for (auto& t : inner.triangles) std::swap(t[1], t[2]);  // faces into the void
  const Surface s = join(unit_cube(), inner);
  PrepareReport r;
  std::vector<Vec3> voids;
  const Surface p = prepare_surface(s, {}, &r, &voids);
  EXPECT_EQ(r.voids, 1u);
  ASSERT_EQ(voids.size(), 1u);
  const Mesh m = tetrahedralize(p, {}, voids);
  EXPECT_NEAR(mesh_volume(m), 1.0 - 0.125, 1e-12);
}

// The void's point for TetGen comes from the remeshed surface: the remeshed inner sphere's chords
// lie inside the input's, so a point just off an input triangle was in the solid, and the shell
// came out as its hollow (volume 1.44 for 2.75).
TEST(PrepareSurface, CurvedVoidIsKeptEmptyAfterRemeshing) {
  PrepareOptions o;
  o.target_edge = 0.3;
  PrepareReport r;
  std::vector<Vec3> voids;
  const Surface p = prepare_surface(spherical_shell(), o, &r, &voids);
  ASSERT_TRUE(r.remeshed) << r.remesh_note;
  EXPECT_EQ(r.voids, 1u);
  ASSERT_EQ(voids.size(), 1u);
  EXPECT_LT(norm(voids[0]), 0.6);  // well inside the hollow, not at its wall
  const Mesh m = tetrahedralize(p, {}, voids);
  EXPECT_NEAR(mesh_volume(m), enclosed_volume(p), 1e-9 * enclosed_volume(p));
  EXPECT_NEAR(mesh_volume(m), 4 * M_PI / 3 * (1 - 0.343), 0.03 * 4 * M_PI / 3 * (1 - 0.343));
}

// Triangles of the surface with an angle over 150 degrees whose long edge is no crease (its two
// triangles turn less than 20 degrees): the caps the remeshing leaves, which flip_caps takes out.
std::size_t flat_caps(const Surface& s) {
  std::map<std::pair<std::int32_t, std::int32_t>, std::vector<std::size_t>> edge_tris;
  for (std::size_t t = 0; t < s.triangles.size(); ++t)
    for (int k = 0; k < 3; ++k) {
      const std::int32_t a = s.triangles[t][static_cast<std::size_t>(k)], b = s.triangles[t][static_cast<std::size_t>((k + 1) % 3)];
      edge_tris[{std::min(a, b), std::max(a, b)}].push_back(t);
    }
  const auto at = [&](std::int32_t v) { return s.vertices[static_cast<std::size_t>(v)]; };
  std::size_t caps = 0;
  for (std::size_t t = 0; t < s.triangles.size(); ++t)
    for (int k = 0; k < 3; ++k) {
      const auto& tr = s.triangles[t];
      const Vec3 apex = at(tr[static_cast<std::size_t>(k)]), u = at(tr[static_cast<std::size_t>((k + 1) % 3)]) - apex,
                 v = at(tr[static_cast<std::size_t>((k + 2) % 3)]) - apex;
      if (dot(u, v) / (norm(u) * norm(v)) > std::cos(150 * M_PI / 180)) continue;
      const std::int32_t a = tr[static_cast<std::size_t>((k + 1) % 3)], b = tr[static_cast<std::size_t>((k + 2) % 3)];
      const auto& two = edge_tris[{std::min(a, b), std::max(a, b)}];
      if (two.size() == 2 && dot(triangle_normal(s, two[0]), triangle_normal(s, two[1])) > std::cos(20 * M_PI / 180)) ++caps;
    }
  return caps;
}

// conrod_linkrod2 and coupling at their default sizes: the remeshing left caps of 168.5 and 169.9
// degrees (each a sliver tet that the conversion's tet split repeats in the output).
TEST(PrepareSurface, RemeshingLeavesNoFlatCaps) {
  for (const char* sample : {"conrod_linkrod2.stl", "coupling.stl"}) {
    const Surface in = read_stl(fs::path(HC_SAMPLES) / sample);
    PrepareOptions o;
    o.target_edge = 2 * default_mesh_size(in);
    o.measure_distance = false;
    PrepareReport r;
    const Surface p = prepare_surface(in, o, &r);
    EXPECT_GE(r.flipped_caps, 1u) << sample;
    EXPECT_EQ(flat_caps(p), 0u) << sample;
  }
}

// Tets that do not fill what the surface encloses are refused, not passed on: here the hole
// point sits in the solid between the two boxes, so TetGen empties the solid and keeps the void.
TEST(Tetrahedralize, TetsThatDoNotFillTheSurfaceAreRefused) {
  Surface inner = box({0.25, 0.25, 0.25}, {0.75, 0.75, 0.75});
  for (auto& t : inner.triangles) std::swap(t[1], t[2]);
  const Surface s = join(unit_cube(), inner);
  const std::vector<Vec3> in_the_solid{{0.1, 0.5, 0.5}};
  expect_error([&] { tetrahedralize(s, {}, in_the_solid); }, ErrorKind::Internal, {"fill a volume of 0.125", "encloses 0.875"});
}

TEST(PrepareSurface, RemeshingKeepsTheCubeAndItsEdges) {
  PrepareOptions o;
  o.target_edge = 0.1;
  PrepareReport r;
  const Surface s = prepare_surface(unit_cube(), o, &r);
  EXPECT_TRUE(r.remeshed);
  EXPECT_EQ(r.feature_edges, 12u);  // the cube edges; face diagonals are flat
  EXPECT_GT(s.triangles.size(), 500u);
  EXPECT_NEAR(r.volume, 1.0, 1e-9);  // sharp edges kept: the cube stays a cube
  EXPECT_LT(r.distance_output_to_input, 1e-9);
  EXPECT_LT(r.distance_input_to_output, 1e-9);
  EXPECT_GT(r.mean_edge, 0.07);
  EXPECT_LT(r.mean_edge, 0.13);
}

// A unit cube whose corner (1,1,1) is cut by a tiny chamfer of leg d: three corners d apart, as
// CAD tessellations bunch them where fillet lines meet.
Surface chamfered_cube(double d) {
  Surface s = unit_cube();
  s.vertices.resize(7);  // drop (1,1,1)
  const std::int32_t A = 7, B = 8, C = 9;
  s.vertices.push_back({1 - d, 1, 1});
  s.vertices.push_back({1, 1 - d, 1});
  s.vertices.push_back({1, 1, 1 - d});
  s.triangles = {{0, 2, 3}, {0, 3, 1}, {0, 1, 5}, {0, 5, 4}, {0, 4, 6}, {0, 6, 2},  // faces without it
                 {4, 5, B}, {4, B, A}, {4, A, 6},                                   // z = 1
                 {2, 6, A}, {2, A, C}, {2, C, 3},                                   // y = 1
                 {1, 3, C}, {1, C, B}, {1, B, 5},                                   // x = 1
                 {A, B, C}};                                                        // the chamfer
  return s;
}

TEST(PrepareSurface, BunchedCornersAreMergedBeforeRemeshing) {
  const double d = 0.01;
  const Surface in = chamfered_cube(d);
  ASSERT_NEAR(enclosed_volume(in), 1 - d * d * d / 6, 1e-12);
  PrepareOptions o;
  o.target_edge = 0.1;  // edges below 0.015 are collapsed: the chamfer's three
  PrepareReport r;
  const Surface s = prepare_surface(in, o, &r);
  EXPECT_EQ(r.collapsed_edges, 2u);  // the third goes with the chamfer triangle
  EXPECT_GT(r.min_edge, 0.05);       // without the merge the chamfer's 0.01 edges stay
  EXPECT_LE(r.distance_input_to_output, d * std::sqrt(2.0) + 1e-9);
  EXPECT_LE(r.distance_output_to_input, d + 1e-9);
  EXPECT_NEAR(r.volume, 1.0, d);  // the faces at the merged corner tilt by up to d
}

// A scanned bone's few sharp edges are isolated wrinkles (hip_bone.stl: five edges of 61-80
// degrees, none touching another), which the remeshing must not keep; a machined part's sharp
// edges run between corners and are all kept.
TEST(PrepareSurface, IsolatedWrinklesAreNotKeptAsFeatures) {
  const auto prepared = [](const char* file) {
    const Surface in = read_stl(fs::path(HC_SAMPLES) / file);
    PrepareOptions o;
    o.target_edge = 2 * default_mesh_size(in);
    o.measure_distance = false;
    PrepareReport r;
    prepare_surface(in, o, &r);
    return r;
  };
  const PrepareReport hip = prepared("hip_bone.stl");
  EXPECT_EQ(hip.dropped_feature_edges, 5u);
  EXPECT_EQ(hip.feature_edges, 0u);
  EXPECT_EQ(hip.corners, 0u);
  const PrepareReport block = prepared("pillow_block_prt2.stl");
  EXPECT_EQ(block.dropped_feature_edges, 0u);
  EXPECT_EQ(block.feature_edges, 330u);
  EXPECT_EQ(block.corners, 16u);
}

// Remeshed as coarsely as the coarse CcxSamples test does (--size 0.0487), elephant's thin parts
// collapse to fins: faces folded onto each other around vertices of four faces. CGAL 5.5's
// tangential relaxation dereferences a null halfedge (a segmentation fault) when a vertex it
// moves ends with every face degenerate, which such a vertex can; the refinement leaves them out
// of its patches, so the preparation ends with a closed surface.
TEST(PrepareSurface, ACoarseRemeshWhoseThinPartsCollapseToFinsEnds) {
  const Surface in = read_stl(fs::path(HC_SAMPLES) / "elephant.stl");
  PrepareOptions o;
  o.target_edge = 2 * 0.0487;
  o.measure_distance = false;
  PrepareReport r;
  const Surface out = prepare_surface(in, o, &r);
  EXPECT_TRUE(r.remeshed);
  EXPECT_GT(out.triangles.size(), 100u);
  EXPECT_NEAR(r.volume, r.input_volume, 0.1 * r.input_volume);
}

// ---- TetGen wrapper ------------------------------------------------------------------------

TEST(Tetrahedralize, CubeWithoutRefinementUsesOnlyItsCorners) {
  TetgenOptions o;
  o.radius_edge = 0;
  TetgenReport r;
  const Mesh m = tetrahedralize(unit_cube(), {}, {}, o, &r);
  EXPECT_EQ(m.nodes.size(), 8u);
  EXPECT_GE(m.num_elements(ElemType::Tet4), 5u);
  EXPECT_LE(m.num_elements(ElemType::Tet4), 6u);
  EXPECT_NEAR(mesh_volume(m), 1.0, 1e-14);
  EXPECT_TRUE(check_mesh(m).passed());
  EXPECT_EQ(boundary_faces(m).size(), 12u);  // Y: the surface triangles stay as they are
}

TEST(Tetrahedralize, InsertedPointsAreUsed) {
  std::vector<Vec3> pts;
  for (int i = 1; i <= 3; ++i)
    for (int j = 1; j <= 3; ++j)
      for (int k = 1; k <= 3; ++k) pts.push_back({i * 0.25, j * 0.25, k * 0.25});
  TetgenOptions o;
  o.radius_edge = 0;
  TetgenReport r;
  const Mesh m = tetrahedralize(unit_cube(), pts, {}, o, &r);
  EXPECT_EQ(m.nodes.size(), 8u + 27u);
  EXPECT_EQ(r.inserted_points, 27u);
  for (int i = 0; i < 8; ++i) EXPECT_EQ(m.nodes[static_cast<std::size_t>(i)], unit_cube().vertices[static_cast<std::size_t>(i)]);
  EXPECT_NEAR(mesh_volume(m), 1.0, 1e-14);
  EXPECT_TRUE(check_mesh(m).passed());
}

// ---- fitting the boundary, peeling slivers ------------------------------------------------

// A 4x4x4 grid of hexes filling the unit cube.
Mesh cube_of_hexes() {
  Mesh m;
  const int n = 4;
  const auto id = [&](int i, int j, int k) { return static_cast<std::int32_t>(i + (n + 1) * (j + (n + 1) * k)); };
  for (int k = 0; k <= n; ++k)
    for (int j = 0; j <= n; ++j)
      for (int i = 0; i <= n; ++i) m.nodes.push_back({i / double(n), j / double(n), k / double(n)});
  for (int k = 0; k < n; ++k)
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i)
        m.block(ElemType::Hex8).add(std::array<std::int32_t, 8>{id(i, j, k), id(i + 1, j, k), id(i + 1, j + 1, k), id(i, j + 1, k),
                                                                id(i, j, k + 1), id(i + 1, j, k + 1), id(i + 1, j + 1, k + 1),
                                                                id(i, j + 1, k + 1)});
  return m;
}

TEST(FitBoundary, NodesOffTheSurfaceGoBackOntoItAndNothingInverts) {
  Mesh m = cube_of_hexes();
  // Nodes inside the cube's faces pushed inward, as on the chords of a coarse surface.
  std::size_t pushed = 0;
  for (Vec3& p : m.nodes) {
    int on = 0;
    for (int d = 0; d < 3; ++d) on += p[d] == 0 || p[d] == 1;
    if (on != 1) continue;
    for (int d = 0; d < 3; ++d)
      if (p[d] == 0 || p[d] == 1) p[d] += p[d] == 0 ? 0.03 : -0.03;
    ++pushed;
  }
  ASSERT_EQ(pushed, 6u * 9u);
  FitReport r;
  fit_boundary(m, unit_cube(), {}, &r);
  EXPECT_EQ(r.boundary_nodes, 98u);
  EXPECT_EQ(r.corner_nodes, 8u);
  EXPECT_EQ(r.feature_nodes, 12u * 3u);
  EXPECT_EQ(r.taken_back, 0u);
  EXPECT_NEAR(r.max_move, 0.03, 1e-12);
  EXPECT_LT(r.max_distance_after, 1e-12);
  EXPECT_NEAR(mesh_volume(m), 1.0, 1e-9);
  EXPECT_TRUE(check_mesh(m).passed());
  EXPECT_GT(r.min_sj_after, 0.5);
}

TEST(FitBoundary, PolishNeverLowersTheMinimum) {
  // Interior nodes jittered (seeded), face nodes pushed inward: the polish starts from poor hexes.
  std::uint64_t seed = 12345;
  const auto rnd = [&] {
    seed = seed * 6364136223846793005ull + 1442695040888963407ull;
    return static_cast<double>(seed >> 11) / 9007199254740992.0 - 0.5;
  };
  Mesh m = cube_of_hexes();
  for (Vec3& p : m.nodes) {
    int on = 0;
    for (int d = 0; d < 3; ++d) on += p[d] == 0 || p[d] == 1;
    if (on == 0)
      for (int d = 0; d < 3; ++d) p[d] += 0.15 * rnd();
    else if (on == 1)
      for (int d = 0; d < 3; ++d)
        if (p[d] == 0 || p[d] == 1) p[d] += p[d] == 0 ? 0.03 : -0.03;
  }
  FitOptions plain, polished;
  plain.polish_sweeps = 0;
  Mesh a = m, b = m;
  FitReport ra, rb;
  fit_boundary(a, unit_cube(), plain, &ra);
  fit_boundary(b, unit_cube(), polished, &rb);
  EXPECT_EQ(ra.polish_moves, 0u);
  EXPECT_GT(rb.polish_moves, 0u);
  EXPECT_FALSE(rb.polish_undone);
  EXPECT_LT(ra.min_sj_after, polished.polish_target);  // there was something to polish
  EXPECT_GE(rb.min_sj_after, ra.min_sj_after);
  EXPECT_TRUE(check_mesh(b).passed());
  EXPECT_NEAR(mesh_volume(b), 1.0, 1e-9);  // boundary nodes slid on the cube, corners and edges held
}

TEST(FitBoundary, AGivenSearchOverTheInputGivesTheSameFit) {
  // The pipeline shares one search over the input (pieces 4 H long) with the stages that
  // project onto it: its answers are those for the triangles whatever the pieces, so the fit is
  // the same (bit for bit here; on a CAD surface a node at an exact tie between two triangles
  // may take the other one's projection, a rounding apart).
  Mesh m = cube_of_hexes();
  for (Vec3& p : m.nodes) {
    int on = 0;
    for (int d = 0; d < 3; ++d) on += p[d] == 0 || p[d] == 1;
    if (on == 1)
      for (int d = 0; d < 3; ++d)
        if (p[d] == 0 || p[d] == 1) p[d] += p[d] == 0 ? 0.03 : -0.03;
  }
  const Surface cube = unit_cube();
  const TriangleSearch search(cube, 0.07);
  FitOptions shared;
  shared.input_search = &search;
  Mesh a = m, b = m;
  FitReport ra, rb;
  fit_boundary(a, cube, {}, &ra);
  fit_boundary(b, cube, shared, &rb);
  ASSERT_EQ(a.nodes.size(), b.nodes.size());
  for (std::size_t v = 0; v < a.nodes.size(); ++v)
    for (int d = 0; d < 3; ++d) EXPECT_EQ(a.nodes[v][d], b.nodes[v][d]) << v;
  EXPECT_EQ(ra.to_json(), rb.to_json());
  EXPECT_LT(rb.max_distance_after, 1e-12);
  // And the fit does project with the search it is given: one over a shifted cube moves the nodes.
  Surface moved = cube;
  for (Vec3& p : moved.vertices) p.x += 0.01;
  const TriangleSearch elsewhere(moved, 0.07);
  FitOptions wrong;
  wrong.input_search = &elsewhere;
  Mesh c = m;
  fit_boundary(c, cube, wrong, nullptr);
  double moved_most = 0;
  for (std::size_t v = 0; v < a.nodes.size(); ++v) moved_most = std::max(moved_most, std::abs(c.nodes[v].x - a.nodes[v].x));
  EXPECT_GT(moved_most, 0.005);
}

TEST(PeelSlivers, AFlatTetOnTwoSurfaceTrianglesIsRemoved) {
  // Two tets under the square A B C D (D raised a little) and a sliver on top of it.
  Mesh m;
  m.nodes = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0.02}, {0.5, 0.5, -1}};  // A B C D P
  const auto add = [&](std::array<std::int32_t, 4> t) { add_positive_tet(m, t); };
  add({0, 1, 2, 4});
  add({0, 2, 3, 4});
  const double below = mesh_volume(m);
  add({0, 1, 2, 3});
  ASSERT_TRUE(check_mesh(m).passed());
  PeelReport r;
  peel_boundary_slivers(m, 0.1, 60, &r);
  EXPECT_EQ(r.peeled, 1u);
  EXPECT_EQ(m.num_elements(), 2u);
  EXPECT_NEAR(mesh_volume(m), below, 1e-12);
  const CheckReport cr = check_mesh(m);
  EXPECT_TRUE(cr.passed()) << format_check_report(cr);
  EXPECT_EQ(cr.boundary_triangles, 6u);
  // The good tets that remain are never peeled.
  peel_boundary_slivers(m, 0.1, 60, &r);
  EXPECT_EQ(r.peeled, 0u);
}

// The flip stage peels the final mixed mesh: a sliver on the top triangles of two prisms goes,
// and the prisms' triangles become the boundary.
TEST(PeelSlivers, AFlatTetOnPrismsIsRemovedFromAMixedMesh) {
  Mesh m;
  m.nodes = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0.02}, {0, 0, -1}, {1, 0, -1}, {1, 1, -1}, {0, 1, -1}};  // A B C D, below them A' B' C' D'
  auto& prisms = m.block(ElemType::Prism6);
  prisms.add({4, 5, 6, 0, 1, 2});
  prisms.add({4, 6, 7, 0, 2, 3});
  const double below = mesh_volume(m);
  add_positive_tet(m, {0, 1, 2, 3});
  const CheckReport before = check_mesh(m);
  ASSERT_TRUE(before.passed()) << format_check_report(before);
  PeelReport r;
  peel_boundary_slivers(m, 0.1, 60, &r);
  EXPECT_EQ(r.peeled, 1u);
  EXPECT_EQ(m.num_elements(ElemType::Tet4), 0u);
  EXPECT_EQ(m.num_elements(ElemType::Prism6), 2u);
  EXPECT_NEAR(mesh_volume(m), below, 1e-12);
  const CheckReport cr = check_mesh(m);
  EXPECT_TRUE(cr.passed()) << format_check_report(cr);
  EXPECT_EQ(cr.boundary_triangles, 4u);  // the prisms' tops and bottoms
  // A sliver whose other faces are on the boundary too (nothing under it) is not a sliver on
  // the surface: it stays.
  Mesh alone;
  alone.nodes = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0.02}};
  add_positive_tet(alone, {0, 1, 2, 3});
  peel_boundary_slivers(alone, 0.1, 60, &r);
  EXPECT_EQ(r.peeled, 0u);
}

TEST(PeelSlivers, AFlatCapIsKeptForItsRemovalWouldFoldTheBoundary) {
  // A cap: D a hair above the triangle A B C, inside it. Its faces ACD and BCD are on the
  // surface, and tets on ABC (below), on ABD (above) and around AB make AB an inner edge. Peeling
  // it would put ABC and ABD on the surface, folded onto each other.
  Mesh m;
  m.nodes = {{0, 0, 0}, {1, 0, 0}, {0.5, 1, 0}, {0.5, 0.3, 0.02}, {0.5, -0.3, -1}, {0.5, -0.2, 0.5}};  // A B C D P Q
  const auto add = [&](std::array<std::int32_t, 4> t) { add_positive_tet(m, t); };
  add({0, 1, 2, 3});  // the cap
  add({0, 1, 3, 5});
  add({0, 1, 5, 4});
  add({0, 1, 4, 2});
  const CheckReport before = check_mesh(m);
  ASSERT_TRUE(before.passed()) << format_check_report(before);
  PeelReport r;
  peel_boundary_slivers(m, 0.1, 60, &r);
  EXPECT_EQ(r.peeled, 0u);
  EXPECT_EQ(m.num_elements(), 4u);
  // Without the guard (any turn allowed) it would go.
  peel_boundary_slivers(m, 0.1, 180, &r);
  EXPECT_EQ(r.peeled, 1u);
}

// ---- pillowing the boundary -----------------------------------------------------------------

std::vector<double> sorted_boundary_coordinates(const Mesh& m) {
  std::vector<double> c;
  for (const ElementFace& f : boundary_faces(m))
    for (int k = 0; k < f.size; ++k)
      for (int d = 0; d < 3; ++d) c.push_back(m.nodes[static_cast<std::size_t>(f.nodes[static_cast<std::size_t>(k)])][d]);
  std::sort(c.begin(), c.end());
  return c;
}

TEST(PillowBoundary, CubeOfHexesGetsAHexOnEveryBoundaryQuad) {
  Mesh m = cube_of_hexes();
  const std::vector<double> surface_before = sorted_boundary_coordinates(m);
  PillowReport r;
  pillow_boundary(m, {}, &r);
  EXPECT_EQ(r.boundary_faces, 96u);
  EXPECT_EQ(r.layer_faces, 96u);
  EXPECT_EQ(r.hexes, 96u);
  EXPECT_EQ(r.prisms, 0u);
  EXPECT_EQ(r.new_nodes, 98u);
  EXPECT_EQ(r.left_out, 0u);
  EXPECT_EQ(r.shortened, 0u);
  EXPECT_EQ(m.nodes.size(), 125u + 98u);
  EXPECT_EQ(m.num_elements(ElemType::Hex8), 64u + 96u);
  EXPECT_NEAR(mesh_volume(m), 1.0, 1e-12);
  const CheckReport cr = check_mesh(m);
  EXPECT_TRUE(cr.passed()) << format_check_report(cr);
  // The surface is where it was, and only the layer touches it.
  EXPECT_EQ(sorted_boundary_coordinates(m), surface_before);
  for (const ElementFace& f : boundary_faces(m)) EXPECT_GE(f.elem.index, 64u);
  // The old corner node went in by 0.3 of an edge (0.25) over each face: the old hexes are
  // boxes again, the layer's corner hexes have the cube corner's 1/sqrt(3).
  EXPECT_NEAR(norm(m.nodes[0] - Vec3{0.075, 0.075, 0.075}), 0.0, 1e-12);
  EXPECT_NEAR(r.min_sj_after, 1 / std::sqrt(3.0), 1e-9);
}

TEST(PillowBoundary, ALayerThatWouldLowerTheWorstIsRefusedAndTheMeshKept) {
  // The layer's corner hexes have 1/sqrt(3); with a floor of 0.9 that lowers the worst hex (1).
  const Mesh before = cube_of_hexes();
  Mesh m = before;
  PillowOptions o;
  o.floor = 0.9;
  EXPECT_THROW(pillow_boundary(m, o), Error);
  EXPECT_EQ(m.nodes.size(), before.nodes.size());
  EXPECT_EQ(m.blocks[0].conn, before.blocks[0].conn);
  o.floor = 0.5;  // 0.577 >= min(1 - 0.01, 0.5): taken
  EXPECT_NO_THROW(pillow_boundary(m, o));
  EXPECT_EQ(m.num_elements(), 64u + 96u);
}

TEST(PillowBoundary, ARefusedLayerIsRescuedByLeavingOutWhatLowersTheWorst) {
  // femur at the default size, its poor hexes among tets kept (which by default go back to tets,
  // and then the layer needs no rescue): laid whole, the layer would lower a type's worst.
  // Rescued, it leaves those elements out, lowers no type's worst and raises one.
  PipelineOptions o;
  o.quiet = true;
  o.among_tets_min_scaled_jacobian = 0;
  const PipelineResult r = mesh_stl(fs::path(HC_SAMPLES) / "femur.stl", {}, o);
  const nlohmann::json* fitted = nullptr;
  const nlohmann::json* layered = nullptr;
  for (const auto& st : r.report["stages"]) {
    if (st["name"] == "fit boundary") fitted = &st["stats"];
    if (st["name"] == "pillow boundary") layered = &st["stats"];
  }
  ASSERT_TRUE(fitted && layered);
  ASSERT_FALSE(layered->contains("dropped")) << (*layered)["dropped"];
  EXPECT_GE((*layered)["rescue_rounds"].get<int>(), 1);
  EXPECT_GT((*layered)["left_out"].get<std::size_t>(), 0u);
  bool raised = false;
  for (const auto& [family, worst] : (*fitted)["mesh"]["min_scaled_jacobian"].items()) {
    const double after = (*layered)["mesh"]["min_scaled_jacobian"][family].get<double>();
    EXPECT_GE(after, worst.get<double>() - 0.001) << family;
    raised |= after > worst.get<double>() + 0.001;
  }
  EXPECT_TRUE(raised);
  const CheckReport cr = check_mesh(r.mesh);
  EXPECT_TRUE(cr.passed()) << format_check_report(cr);
}

// Below the retry bound the layer and the flips are done again from the fitted mesh at the
// other thicknesses, in turn, and the mesh whose worst element is best is kept. pillow_block's
// worst is 0.200 at the default size on the plain lattice: a bound of 0.25 makes it try again,
// 0.2 not.
TEST(PillowBoundary, ALayerShortOfTheTargetIsLaidAgainAtOtherThicknessesAndTheBestKept) {
  PipelineOptions o;
  o.quiet = true;
  o.grid_planar_faces = false;
  o.layer_retry_below = 0.25;
  const PipelineResult r = mesh_stl(fs::path(HC_SAMPLES) / "pillow_block_prt2.stl", {}, o);
  ASSERT_TRUE(r.report.contains("layer_attempts"));
  const auto& attempts = r.report["layer_attempts"];
  ASSERT_GE(attempts.size(), 2u);  // fewer than all when one leaves the worst where it was
  ASSERT_LE(attempts.size(), 1 + o.layer_thicknesses_to_retry.size());
  EXPECT_DOUBLE_EQ(attempts[0]["thickness"].get<double>(), o.pillow_thickness);
  double best = -1, chosen = -1;
  for (const auto& a : attempts) {
    const double w = a["min_scaled_jacobian"].get<double>();
    if (w > best) best = w, chosen = a["thickness"].get<double>();
  }
  std::printf("worst element per layer thickness:");
  for (const auto& a : attempts) std::printf(" %g: %.4f", a["thickness"].get<double>(), a["min_scaled_jacobian"].get<double>());
  std::printf("; kept %g\n", r.report["layer_thickness"].get<double>());
  EXPECT_DOUBLE_EQ(r.report["layer_thickness"].get<double>(), chosen);
  const std::vector<double> q = element_min_scaled_jacobians(r.mesh);
  EXPECT_DOUBLE_EQ(*std::min_element(q.begin(), q.end()), best);  // the kept mesh is that attempt's
  int flip_stages = 0;
  for (const auto& st : r.report["stages"])
    flip_stages += st["name"].get<std::string>().starts_with("flip tets");
  EXPECT_EQ(flip_stages, static_cast<int>(attempts.size()));
  const CheckReport cr = check_mesh(r.mesh);
  EXPECT_TRUE(cr.passed()) << format_check_report(cr);

  o.layer_retry_below = 0.2;  // reached the first time: laid once
  const PipelineResult once = mesh_stl(fs::path(HC_SAMPLES) / "pillow_block_prt2.stl", {}, o);
  EXPECT_FALSE(once.report.contains("layer_attempts"));
  EXPECT_DOUBLE_EQ(attempts[0]["min_scaled_jacobian"].get<double>(),
                   [&] { const auto v = element_min_scaled_jacobians(once.mesh); return *std::min_element(v.begin(), v.end()); }());
}

TEST(PillowBoundary, MixedElementsStayConformalAndKeepTheirRegions) {
  // A hex, a prism on its x = 1 face, a tet on the prism's top triangle; regions 1, 2, 3.
  Mesh m;
  m.nodes = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}, {0, 0, 1}, {1, 0, 1}, {1, 1, 1}, {0, 1, 1},
             {1.5, 0.5, 0}, {1.5, 0.5, 1}, {1.2, 0.5, 1.6}};
  m.block(ElemType::Hex8).add({0, 1, 2, 3, 4, 5, 6, 7}, 1);
  m.block(ElemType::Prism6).add({1, 8, 2, 5, 9, 6}, 2);
  m.block(ElemType::Tet4).add({5, 9, 6, 10}, 3);
  ASSERT_TRUE(check_mesh(m).passed()) << format_check_report(check_mesh(m));
  const double volume = mesh_volume(m);
  const std::vector<double> surface_before = sorted_boundary_coordinates(m);
  PillowReport r;
  pillow_boundary(m, {}, &r);
  EXPECT_EQ(r.left_out, 0u);
  EXPECT_EQ(r.hexes, 5u + 2u);   // the hex's free quads, the prism's
  EXPECT_EQ(r.prisms, 1u + 3u);  // the prism's bottom triangle, the tet's free ones
  EXPECT_EQ(m.nodes.size(), 22u);
  EXPECT_NEAR(mesh_volume(m), volume, 1e-12);
  const CheckReport cr = check_mesh(m);
  EXPECT_TRUE(cr.passed()) << format_check_report(cr);
  EXPECT_EQ(sorted_boundary_coordinates(m), surface_before);
  EXPECT_GT(r.min_sj_after, 0);
  // Each layer element is in the region of the element it stands on: the one sharing its
  // inner face (the old node ids).
  const auto region_of = [&](ElemRef e) { return m.blocks[e.block].region[e.index]; };
  const auto groups = group_faces(m);
  std::size_t checked = 0;
  for (std::size_t g = 0; g < groups.num_groups(); ++g) {
    if (groups.group_begin[g + 1] - groups.group_begin[g] != 2) continue;
    const ElementFace &a = groups.faces[groups.group_begin[g]], &b = groups.faces[groups.group_begin[g] + 1];
    const bool a_layer = a.elem.index > 0, b_layer = b.elem.index > 0;  // old elements are first in their blocks
    if (a_layer == b_layer) continue;
    const bool inner_face = std::all_of(a.nodes.begin(), a.nodes.begin() + a.size, [](std::int32_t v) { return v < 11; });
    if (!inner_face) continue;
    EXPECT_EQ(region_of(a.elem), region_of(b.elem));
    ++checked;
  }
  EXPECT_EQ(checked, 11u);
}

// ---- points and tets on samples ------------------------------------------------------------

struct StageCase {
  const char* file;
  double size_fraction;  // H / bounding-box diagonal
};

class PointsAndTets : public ::testing::TestWithParam<StageCase> {};

TEST_P(PointsAndTets, LatticeTetsFillTheSurfaceExactly) {
  const Surface in = read_stl(fs::path(HC_SAMPLES) / GetParam().file);
  const double diag = bounding_box(in.vertices).diagonal();
  const double h = 2 * GetParam().size_fraction * diag;  // built at 2H
  PrepareOptions po;
  po.target_edge = h;
  PrepareReport pr;
  std::vector<Vec3> voids;
  const Surface s = prepare_surface(in, po, &pr, &voids);
  ASSERT_TRUE(pr.remeshed) << pr.remesh_note;
  // The fidelity target (within H/2 of the input) is the output's, asserted on every
  // sample by FullPipeline: the fit puts the boundary nodes onto the input, so this surface,
  // built at 2H, only has to be near enough for that (elephant's tip: 0.43 h here, 0.33 H out).
  const double dist = std::max(pr.distance_input_to_output, pr.distance_output_to_input);
  std::printf("%s: remeshed surface within %.3g h of the input, volume %+.2f%%\n", GetParam().file, dist / h,
              100.0 * (pr.volume - pr.input_volume) / pr.input_volume);
  EXPECT_LT(dist, 0.5 * h);
  EXPECT_NEAR(pr.volume, pr.input_volume, 0.01 * pr.input_volume);
  PointOptions pto;
  pto.spacing = h;
  PointReport ptr;
  const auto pts = place_points(s, pto, &ptr);
  // No offset layers by default (place_points.h): the grid comes within half a cell of the surface.
  EXPECT_TRUE(ptr.layer_points.empty());
  // The grid fills the inside: its points against the cells the enclosed volume holds (a cell
  // cut by the surface keeps no point, so thin parts keep a smaller share).
  const double cells = enclosed_volume(s) / (h * h * h);
  std::printf("%s: %zu grid points for %.0f cells of the volume (%.2f)\n", GetParam().file, ptr.grid_points, cells,
              static_cast<double>(ptr.grid_points) / cells);
  EXPECT_GT(static_cast<double>(ptr.grid_points), 0.5 * cells);
  TetgenReport tr;
  const Mesh m = tetrahedralize(s, pts, voids, {}, &tr);
  const CheckReport cr = check_mesh(m);
  EXPECT_TRUE(cr.passed()) << format_check_report(cr);
  EXPECT_EQ(cr.boundary_triangles, s.triangles.size());
  EXPECT_NEAR(mesh_volume(m), enclosed_volume(s), 1e-9 * enclosed_volume(s));
  // The lattice points are what TetGen meshes: refinement adds comparatively few points.
  EXPECT_LT(tr.interior_nodes, 2 * pts.size() + 100);
}

INSTANTIATE_TEST_SUITE_P(Samples, PointsAndTets,
                         ::testing::Values(StageCase{"pillow_block_prt2.stl", 0.01}, StageCase{"elephant.stl", 0.01}),
                         [](const auto& info) { return fs::path(info.param.file).stem().string(); });

// ---- the mesh command ----------------------------------------------------------------------

TEST(MeshCommand, StopAfterTetsWritesACheckedMeshAndAReport) {
  const fs::path out = tmp("cli_tets.vtu"), rep = tmp("cli_tets.json"), keep = tmp("cli_keep");
  fs::remove(out);
  fs::remove_all(keep);
  int rc = -1;
  const std::string log = run_capture(std::string(HC_EXE) + " mesh " + HC_SAMPLES + "/coupling.stl -o " + out.string() +
                                          " --size 0.04 --stop-after tets --report " + rep.string() + " --keep " +
                                          keep.string(),
                                      &rc);
  ASSERT_EQ(rc, 0) << log;
  for (const char* stage : {"read surface", "prepare surface", "place points", "tetrahedralize", "check", "write"})
    EXPECT_NE(log.find(stage), std::string::npos) << stage << " missing in\n" << log;
  const Mesh m = read_mesh(out);
  EXPECT_TRUE(check_mesh(m).passed());
  EXPECT_TRUE(fs::exists(keep / "surface.stl"));
  EXPECT_TRUE(fs::exists(keep / "tets.vtu"));
  std::ifstream f(rep);
  const auto j = nlohmann::json::parse(f);
  EXPECT_EQ(j["status"], "ok");
  EXPECT_EQ(j["stages"].size(), 6u);
  EXPECT_EQ(j["stages"][3]["name"], "tetrahedralize");
  EXPECT_EQ(j["stages"][3]["stats"]["mesh"]["elements"].get<std::size_t>(), m.num_elements());
  EXPECT_TRUE(j["check"]["accepted"].get<bool>());
  // The tets fill the prepared surface exactly; the difference to the STL is the remeshing's.
  EXPECT_NEAR(j["volume"]["mesh"].get<double>(), j["volume"]["prepared_surface"].get<double>(),
              1e-9 * j["volume"]["mesh"].get<double>());
  EXPECT_NEAR(j["volume"]["relative_difference"].get<double>(), 0.0, 0.01);
  // The prepared surface's distance from the input, measured alongside the later stages, is
  // what prepare_surface measures itself.
  PrepareOptions po;
  po.target_edge = 2 * 0.04;
  PrepareReport pr;
  prepare_surface(read_stl(fs::path(HC_SAMPLES) / "coupling.stl"), po, &pr);
  const auto& ps = j["stages"][1]["stats"];
  ASSERT_EQ(j["stages"][1]["name"], "prepare surface");
  EXPECT_GT(pr.distance_input_to_output, 0);
  EXPECT_NEAR(ps["distance_input_to_output"].get<double>(), pr.distance_input_to_output, 1e-12);
  EXPECT_NEAR(ps["distance_output_to_input"].get<double>(), pr.distance_output_to_input, 1e-12);
  // The written mesh's boundary against the input, as the user is told it.
  const Surface in = read_stl(fs::path(HC_SAMPLES) / "coupling.stl");
  const SurfaceDistance d = hausdorff_distance(in, boundary_surface(m), 0.04);  // samples H apart
  const auto& bd = j["boundary_distance"];
  EXPECT_NEAR(bd["input_to_mesh"].get<double>(), d.a_to_b, 1e-12);
  EXPECT_NEAR(bd["mesh_to_input"].get<double>(), d.b_to_a, 1e-12);
  EXPECT_NEAR(bd["max_over_size"].get<double>(), d.max() / 0.04, 1e-9);
  EXPECT_GT(d.max(), 0);
  EXPECT_NE(log.find("boundary within"), std::string::npos) << log;
}

namespace {

// A mesh run the check refused: exit 1, no output, the message; returns the report, which says so.
nlohmann::json expect_refused(const std::string& log, int rc, const fs::path& out, const fs::path& report, const std::string& message) {
  EXPECT_EQ(rc, 1) << log;
  EXPECT_FALSE(fs::exists(out));
  EXPECT_NE(log.find(message), std::string::npos) << log;
  std::ifstream f(report);
  const auto j = nlohmann::json::parse(f);
  EXPECT_FALSE(j["check"]["accepted"].get<bool>());
  return j;
}

}  // namespace

TEST(MeshCommand, ABoundaryFartherThanAskedIsRefusedWithExitOneAndNothingWritten) {
  const fs::path out = tmp("far.vtu"), rep = tmp("far.json");
  fs::remove(out);
  int rc = -1;
  const std::string log = run_capture(std::string(HC_EXE) + " mesh " + HC_SAMPLES + "/coupling.stl -o " + out.string() +
                                          " --size 0.04 --stop-after tets --max-boundary-distance 0.01 --report " + rep.string(),
                                      &rc);
  const auto j = expect_refused(log, rc, out, rep, "more than --max-boundary-distance 0.01 H");
  const double far = j["boundary_distance"]["max_over_size"].get<double>();
  EXPECT_GT(far, 0.01);
  // The same run with the limit above that distance writes the mesh.
  const std::string ok = run_capture(std::string(HC_EXE) + " mesh " + HC_SAMPLES + "/coupling.stl -o " + out.string() +
                                         " --size 0.04 --stop-after tets -q --max-boundary-distance " + std::to_string(far + 0.01),
                                     &rc);
  EXPECT_EQ(rc, 0) << ok;
  EXPECT_TRUE(fs::exists(out));
}

// A void written facing outward, repaired: the default size and the report's volume are those of
// the repaired solid (the unrepaired surface counts the hollow twice: 3.4 times the volume).
TEST(MeshCommand, ARepairedVoidIsSizedAndMeasuredAsTheSolidItBounds) {
  const fs::path in = tmp("shell.stl"), out = tmp("shell.vtu"), rep = tmp("shell.json");
  write_stl(in, spherical_shell(false));
  int rc = -1;
  const std::string log = run_capture(std::string(HC_EXE) + " mesh " + in.string() + " --repair -q --stop-after hexdom -o " +
                                          out.string() + " --report " + rep.string(),
                                      &rc);
  ASSERT_EQ(rc, 0) << log;
  std::ifstream f(rep);
  const auto j = nlohmann::json::parse(f);
  const double solid = enclosed_volume(spherical_shell(true));
  EXPECT_NEAR(j["size"].get<double>(), default_mesh_size(spherical_shell(true)), 1e-6 * j["size"].get<double>());  // float STL
  EXPECT_NEAR(j["volume"]["surface"].get<double>(), solid, 1e-6 * solid);
  EXPECT_LT(std::abs(j["volume"]["relative_difference"].get<double>()), 0.01);
}

TEST(MeshCommand, AnElementWorseThanAskedIsRefusedWithExitOneAndNothingWritten) {
  const fs::path out = tmp("poor.vtu"), rep = tmp("poor.json");
  fs::remove(out);
  const std::string mesh = std::string(HC_EXE) + " mesh " + HC_SAMPLES + "/fandisk.stl -o " + out.string() + " --size 0.06 --no-flip --report " + rep.string();
  int rc = -1;
  std::string log = run_capture(mesh + " --min-scaled-jacobian 0.9", &rc);
  expect_refused(log, rc, out, rep, "below scaled Jacobian 0.9 (--min-scaled-jacobian), so the mesh was not written; the worst element");

  // Below its worst element (without the flips, under 0.2), the mesh is written: a note names
  // the worst element and the closing line gives each type's worst.
  log = run_capture(mesh + " --min-scaled-jacobian 0.05", &rc);
  EXPECT_EQ(rc, 0) << log;
  EXPECT_TRUE(fs::exists(out));
  std::ifstream g(rep);
  const auto j = nlohmann::json::parse(g);
  EXPECT_TRUE(j["check"]["accepted"].get<bool>());
  std::string worst, lowest_type;
  double lowest = 1;
  for (const char* type : {"hex", "prism", "tet"}) {
    const auto& f = j["quality"]["families"][type];
    const double sj = f["min_scaled_jacobian"].get<double>();
    worst += fmt::format("{}{} {:.3f}", worst.empty() ? "" : ", ", type, sj);
    if (sj < lowest) lowest = sj, lowest_type = fmt::format("{} {} ({:.3f})", type, f["worst_jacobian_element"].get<long>(), sj);
  }
  ASSERT_LT(lowest, 0.2);
  EXPECT_EQ(j["check"]["worst_element"]["scaled_jacobian"].get<double>(), lowest);
  EXPECT_EQ(j["check"]["worst_element"]["at"].size(), 3u);
  EXPECT_NE(log.find(" below scaled Jacobian 0.2; the worst element, " + lowest_type + ", is near ("), std::string::npos) << log;
  EXPECT_NE(log.find(" of the volume; worst scaled Jacobian " + worst + "\n"), std::string::npos) << log;
}

TEST(MeshCommand, BoundaryEdgeRemovalsAreCountedAndTurnedOffByNoBoundarySwap) {
  const fs::path out = tmp("swap.vtu"), rep = tmp("swap.json");
  const std::string mesh = std::string(HC_EXE) + " mesh " + HC_SAMPLES + "/pillow_block_prt2.stl -o " + out.string() +
                           " --size 8 --report " + rep.string();
  const auto removals = [&](bool& option) {
    std::ifstream g(rep);
    const auto j = nlohmann::json::parse(g);
    option = j["options"]["boundary_edge_removal"].get<bool>();
    std::size_t n = 0;
    for (const auto& st : j["stages"])
      if (st["name"].get<std::string>().starts_with("flip tets")) n += st["stats"]["boundary_edge_removals"].get<std::size_t>();
    return n;
  };
  int rc = -1;
  std::string log = run_capture(mesh, &rc);
  ASSERT_EQ(rc, 0) << log;
  bool on = false;
  const std::size_t swapped = removals(on);
  EXPECT_TRUE(on);
  EXPECT_GT(swapped, 0u);  // 93 on 2026-12-24
  EXPECT_NE(log.find(" on the boundary), "), std::string::npos) << log;
  log = run_capture(mesh + " --no-boundary-swap", &rc);
  ASSERT_EQ(rc, 0) << log;
  EXPECT_EQ(removals(on), 0u);
  EXPECT_FALSE(on);
}

TEST(SurfaceDistance, TheFarthestSampleIsWhereTheSurfacesPartMost) {
  // A 4-cube with one corner pulled out by 0.3 along its diagonal, against the cube.
  const Surface bumped = unit_square_box(4, [](Vec3 p) { return p.x == 4 && p.y == 4 && p.z == 4 ? Vec3{4.3, 4.3, 4.3} : p; });
  const Surface cube = box({0, 0, 0}, {4, 4, 4});
  const SurfaceDistance d = hausdorff_distance(bumped, cube, 0.02);
  const double tip = 0.3 * std::sqrt(3.0);
  EXPECT_LE(d.a_to_b, tip + 1e-9);
  EXPECT_GT(d.a_to_b, 0.9 * tip);
  EXPECT_LT(norm(d.a_farthest - Vec3{4.3, 4.3, 4.3}), 0.1 * tip / 0.3);
  EXPECT_LT(d.b_to_a, d.a_to_b);
  EXPECT_EQ(norm(d.farthest() - d.a_farthest), 0.0);
}

// What a StageProgress (quiet or not, of 9 stages) printed while `use` ran it.
template <class F>
std::string progress_log(bool quiet, F&& use) {
  std::FILE* f = std::tmpfile();
  if (!f) return "no temporary file";
  {
    StageProgress p(quiet, 9, f);
    use(p);
  }
  std::rewind(f);
  std::string s;
  for (int c; (c = std::fgetc(f)) != EOF;) s.push_back(static_cast<char>(c));
  std::fclose(f);
  return s;
}

TEST(StageProgress, LinesKeepOneColumnAndANoteWaitsForItsStage) {
  const std::string log = progress_log(false, [](StageProgress& p) {
    p.begin("read surface");
    p.end("12 triangles");
    p.note("between stages");
    p.begin("pillow boundary");
    p.note("given while the stage runs");
    p.end("layer 0.2: no layer");
  });
  // The stage's line is whole, its time in the same column as the line before; the note follows.
  const std::size_t first = log.find('\n'), note = log.find("      note: between stages\n");
  ASSERT_NE(note, std::string::npos) << log;
  EXPECT_EQ(note, first + 1) << log;
  const std::size_t second = log.find("[2/9] pillow boundary"), second_end = log.find('\n', second);
  ASSERT_NE(second, std::string::npos) << log;
  EXPECT_EQ(log.substr(second_end + 1), "      note: given while the stage runs\n") << log;
  EXPECT_EQ(log.find(" s  12 triangles"), log.find(" s  layer 0.2: no layer") - second) << log;
  EXPECT_NE(log.find("s  layer 0.2: no layer\n"), std::string::npos) << log;
}

TEST(StageProgress, QuietPrintsNothingNotEvenNotes) {
  EXPECT_EQ(progress_log(true, [](StageProgress& p) {
              p.begin("read surface");
              p.note("held");
              p.end("done");
              p.note("after");
            }),
            "");
}

TEST(MeshCommand, QuietPrintsNothing) {
  int rc = -1;
  const std::string log = run_capture(std::string(HC_EXE) + " mesh " + HC_SAMPLES + "/pillow_block_prt2.stl -o " +
                                          tmp("quiet.mesh").string() + " --size 8 --stop-after tets --quiet",
                                      &rc);
  EXPECT_EQ(rc, 0) << log;
  EXPECT_EQ(log, "");
}

TEST(MeshCommand, BadSurfaceExitsTwoAndWritesNothing) {
  Surface s = unit_cube();
  std::swap(s.triangles[2][1], s.triangles[2][2]);
  const fs::path in = tmp("flipped.stl"), out = tmp("flipped.inp"), rep = tmp("flipped.json");
  write_stl(in, s);
  fs::remove(out);
  int rc = -1;
  std::string log = run_capture(std::string(HC_EXE) + " mesh " + in.string() + " -o " + out.string() + " --report " +
                                    rep.string() + " --stop-after tets",
                                &rc);
  EXPECT_EQ(rc, 2) << log;
  EXPECT_NE(log.find("not consistently oriented"), std::string::npos) << log;
  EXPECT_FALSE(fs::exists(out));
  std::ifstream f(rep);
  EXPECT_EQ(nlohmann::json::parse(f)["status"], "bad input");
  // --repair fixes it.
  log = run_capture(std::string(HC_EXE) + " mesh " + in.string() + " -o " + out.string() + " --repair --stop-after tets --size 0.2", &rc);
  EXPECT_EQ(rc, 0) << log;
  EXPECT_TRUE(fs::exists(out));
}

TEST(MeshCommand, UsageErrorsExitTwo) {
  int rc = -1;
  const std::string stl = std::string(HC_SAMPLES) + "/elephant.stl";
  run_capture(std::string(HC_EXE) + " mesh " + stl + " -o " + tmp("x.xyz").string(), &rc);
  EXPECT_EQ(rc, 2);
  run_capture(std::string(HC_EXE) + " mesh " + stl + " -o " + tmp("x.inp").string() + " --stop-after nothing", &rc);
  EXPECT_EQ(rc, 2);
  run_capture(std::string(HC_EXE) + " mesh " + stl + " -o " + tmp("x.inp").string() + " --size -1", &rc);
  EXPECT_EQ(rc, 2);
  run_capture(std::string(HC_EXE) + " mesh " + stl + " -o " + tmp("x.inp").string() + " --pillow 1.5", &rc);
  EXPECT_EQ(rc, 2);
  run_capture(std::string(HC_EXE) + " mesh " + stl + " -o " + tmp("x.inp").string() + " --face-grid --no-face-grid", &rc);
  EXPECT_EQ(rc, 2);
  run_capture(std::string(HC_EXE) + " mesh " + stl + " -o " + tmp("x.inp").string() + " --max-boundary-distance -0.5", &rc);
  EXPECT_EQ(rc, 2);
  run_capture(std::string(HC_EXE) + " mesh " + stl + " -o " + tmp("x.inp").string() + " --min-scaled-jacobian 1.5", &rc);
  EXPECT_EQ(rc, 2);
  run_capture(std::string(HC_EXE) + " mesh " + tmp("does_not_exist.stl").string() + " -o " + tmp("x.inp").string(), &rc);
  EXPECT_EQ(rc, 2);
}

// ---- the whole pipeline on every sample ------------------------------------------------------

namespace {

const char* const kSamples[] = {"pillow_block_prt2.stl", "housing_t13.stl", "coupling.stl",
                                "fandisk.stl",           "elephant.stl",    "aortic_arch.stl",
                                "hip_bone.stl",          "femur.stl",       "conrod_linkrod2.stl"};

std::string sample_name(const ::testing::TestParamInfo<const char*>& info) { return fs::path(info.param).stem().string(); }

// Meshes the sample and checks what a user relies on: the output passes the checker, holds the
// enclosed volume within 1%, its boundary lies within 0.5 H of the input surface both ways, its
// hexes and prisms have a scaled Jacobian of at least 0.2, and meshio and gmsh read the files.
// Fidelity and quality are the targets: the default suite (coarser meshes) prints them;
// they are asserted when `fidelity` is set (the full suite, at the default size and half of it).
void verify_sample(const std::string& file, const PipelineOptions& opt, const std::string& tag,
                   bool fidelity) {
  const fs::path stl = fs::path(HC_SAMPLES) / file;
  const fs::path msh = tmp(tag + "_" + fs::path(file).stem().string() + ".msh");
  const fs::path vtu = fs::path(msh).replace_extension(".vtu");
  const Surface in = read_stl(stl);
  const PipelineResult r = mesh_stl(stl, {msh, vtu}, opt);
  const double H = r.size;
  const CheckReport cr = check_mesh(r.mesh);
  ASSERT_TRUE(cr.passed()) << format_check_report(cr);
  EXPECT_EQ(r.mesh.num_elements(ElemType::Pyramid5), 0u);
  // The flip stage keeps the volume (up to what removing or sliding boundary nodes changes) and lets no
  // element type's worst get worse.
  const nlohmann::json* before_flips = nullptr;
  bool flipped = false;
  for (const auto& st : r.report["stages"]) {
    if (!st["stats"].is_object() || !st["stats"].contains("mesh")) continue;
    if (st["name"] != "flip tets") {
      before_flips = &st["stats"]["mesh"];
      continue;
    }
    flipped = true;
    ASSERT_NE(before_flips, nullptr);
    const auto& after = st["stats"]["mesh"];
    const bool boundary_moved = st["stats"]["boundary_collapses"].get<std::size_t>() > 0 ||
                                st["stats"]["boundary_slides"].get<std::size_t>() > 0;
    EXPECT_NEAR(after["volume"].get<double>(), (*before_flips)["volume"].get<double>(),
                (boundary_moved ? 1e-3 : 1e-9) * std::abs((*before_flips)["volume"].get<double>()));
    // The contraction's path that moves prism and hex nodes, which the check then vouches for.
    if (file == "pillow_block_prt2.stl") {
      EXPECT_GT(st["stats"]["prisms_hexes_changed"].get<std::size_t>(), 0u);
    }
    for (const auto& [family, worst] : (*before_flips)["min_scaled_jacobian"].items())
      EXPECT_GE(after["min_scaled_jacobian"][family].get<double>(), worst.get<double>()) << family;
    // More rounds only while some type is still below 0.2.
    const int rounds = st["stats"]["rounds"].get<int>();
    EXPECT_GE(rounds, 1);
    EXPECT_LE(rounds, r.report["options"]["flip_rounds"].get<int>());
    if (rounds > 1) {  // the first round left a type below 0.2, so it was below before
      double worst = 1;
      for (const auto& [family, v] : (*before_flips)["min_scaled_jacobian"].items()) worst = std::min(worst, v.get<double>());
      EXPECT_LT(worst, 0.2);
    }
    break;
  }
  EXPECT_TRUE(flipped) << "no flip tets stage in the report";
  // At the sizes the issue names, the fit, the layer and the flips keep each attempt's mesh
  // valid: none was given up for the mesh before them (coupling's face grid was, at the default
  // size, when a node slid onto another sheet of the surface). The coarse coupling's face grid
  // still is: printed.
  const bool dropped = r.report.contains("fit_boundary_dropped") || r.report.contains("pillow_boundary_dropped");
  bool fell_back = false;
  if (r.report.contains("lattice_attempts"))
    for (const auto& a : r.report["lattice_attempts"]) fell_back = fell_back || a.contains("fallback");
  if (dropped || fell_back) std::printf("%s %s: a mesh failed the check and the one before it stood in: %s\n", tag.c_str(), file.c_str(),
                                        r.report.value("lattice_attempts", nlohmann::json{}).dump().c_str());
  if (fidelity) {
    EXPECT_FALSE(dropped) << file;
    EXPECT_FALSE(fell_back) << file;
  }
  const double v_in = enclosed_volume(in), v = mesh_volume(r.mesh);
  const SurfaceDistance d = hausdorff_distance(boundary_surface(r.mesh), in, H / 4);
  // What the user is told (samples H apart) is near this (H/4).
  EXPECT_NEAR(r.report["boundary_distance"]["max_over_size"].get<double>(), d.max() / H, 0.1);
  const QualityReport q = measure_quality(r.mesh);
  const auto min_sj = [&](ElemFamily f) { return q.family(f).count ? q.family(f).min_scaled_jacobian : 1.0; };
  std::printf("%s %s: H %.4g, volume error %+.2f%%, boundary distance %.2f H (mesh->input %.3g, input->mesh %.3g), "
              "min SJ hex %.3f prism %.3f tet %.3f, max warp %.1f deg, max tet radius ratio %.3g\n",
              tag.c_str(), file.c_str(), H, 100.0 * (v - v_in) / v_in, d.max() / H, d.a_to_b, d.b_to_a,
              min_sj(ElemFamily::Hex), min_sj(ElemFamily::Prism), min_sj(ElemFamily::Tet), q.max_quad_warp_deg,
              q.max_radius_ratio);
  if (fidelity) {
    EXPECT_NEAR(v, v_in, 0.01 * v_in) << file;
    EXPECT_LT(d.max(), 0.5 * H) << file << ": mesh->input " << d.a_to_b << ", input->mesh " << d.b_to_a;
    // The paper's Table 1 level, for every type (the target).
    EXPECT_GE(min_sj(ElemFamily::Hex), 0.2) << file;
    EXPECT_GE(min_sj(ElemFamily::Prism), 0.2) << file;
    EXPECT_GE(min_sj(ElemFamily::Tet), 0.2) << file;
  }
  int rc = -1;
  const std::string cells = run_capture(
      "/usr/bin/python3 -c \"import meshio,sys; m=meshio.read(sys.argv[1]); print(sum(len(c.data) for c in m.cells))\" " +
          vtu.string(),
      &rc);
  EXPECT_EQ(rc, 0) << cells;
  EXPECT_EQ(std::stoul(cells.empty() ? "0" : cells), r.mesh.num_elements()) << cells;
  const std::string g = run_capture("gmsh " + msh.string() + " -check", &rc);
  EXPECT_NE(g.find("Done checking mesh coherence"), std::string::npos) << g.substr(0, 2000);
  EXPECT_EQ(g.find("Error"), std::string::npos) << g.substr(0, 2000);
}

bool full_runs() { return std::getenv("HC_FULL") != nullptr; }

}  // namespace

// Default suite: every sample, coarser than the default size (about 20,000 elements instead of
// 100,000) to keep the suite short; the default and half sizes run under LABELS full.
class WholePipeline : public ::testing::TestWithParam<const char*> {};

TEST_P(WholePipeline, CoarseOutputIsValidAndReadable) {
  PipelineOptions o;
  o.quiet = true;
  o.target_elements = 20000;
  verify_sample(GetParam(), o, "coarse", false);
}

INSTANTIATE_TEST_SUITE_P(Samples, WholePipeline, ::testing::ValuesIn(kSamples), sample_name);

// The face grid (the default): the planar faces of a machined part take the lattice's columns,
// so more of the hex-dominant mesh is hexes; the output is still valid and read by meshio and gmsh.
TEST(FaceGrid, MachinedPartGetsMoreHexVolumeAndStaysValid) {
  const auto hex_volume = [](const PipelineResult& r) {
    double v = -1;
    for (const auto& st : r.report["stages"])
      if (st["name"].get<std::string>().starts_with("recombine")) v = st["stats"]["hex_volume_ratio"].get<double>();
    return v;
  };
  PipelineOptions o;
  o.quiet = true;
  o.target_elements = 20000;
  o.stop_after = StopAfter::HexDominant;
  const fs::path stl = fs::path(HC_SAMPLES) / "pillow_block_prt2.stl";
  o.grid_planar_faces = false;
  const PipelineResult plain = mesh_stl(stl, {}, o);
  o.grid_planar_faces = true;
  const PipelineResult gridded = mesh_stl(stl, {}, o);
  EXPECT_FALSE(gridded.report.contains("lattice_attempts"));  // no quality to judge before the conversion
  std::size_t faces = 0;
  for (const auto& st : gridded.report["stages"])
    if (st["name"] == "place points") faces = st["stats"]["planar_faces"]["faces"].get<std::size_t>();
  EXPECT_GE(faces, 5u);
  std::printf("pillow_block_prt2 at 20,000 elements: hex volume %.1f%% -> %.1f%% with --face-grid (%zu faces)\n",
              100 * hex_volume(plain), 100 * hex_volume(gridded), faces);
  EXPECT_GT(hex_volume(gridded), hex_volume(plain) + 0.03);
  o.stop_after = StopAfter::Conformal;
  verify_sample("pillow_block_prt2.stl", o, "face_grid", false);
}

// Below the target the mesh is built again on the plain lattice and the better one kept.
// pillow_block at 20,000 elements (H about 4.3, its thin webs one element thick) is short of
// 0.2 either way; the bound of 0.3 keeps the test trying the plain lattice should it ever reach
// 0.2. The layer is laid once, for time.
TEST(FaceGrid, AMeshShortOfTheTargetIsBuiltAgainOnThePlainLatticeAndTheBetterKept) {
  PipelineOptions o;
  o.quiet = true;
  o.target_elements = 20000;
  o.layer_thicknesses_to_retry.clear();
  const fs::path stl = fs::path(HC_SAMPLES) / "pillow_block_prt2.stl";
  const auto worst = [](const Mesh& m) {
    const std::vector<double> q = element_min_scaled_jacobians(m);
    return *std::min_element(q.begin(), q.end());
  };
  o.grid_planar_faces = false;
  const double plain = worst(mesh_stl(stl, {}, o).mesh);
  o.grid_planar_faces = true;
  o.lattice_retry = false;
  const PipelineResult gridded = mesh_stl(stl, {}, o);
  EXPECT_FALSE(gridded.report.contains("lattice_attempts"));
  const double grid = worst(gridded.mesh);

  o.lattice_retry = true;
  o.layer_retry_below = 0.3;
  o.keep_dir = tmp("lattice_keep");
  fs::remove_all(o.keep_dir);
  const PipelineResult r = mesh_stl(stl, {}, o);
  ASSERT_TRUE(r.report.contains("lattice_attempts"));
  const auto& attempts = r.report["lattice_attempts"];
  ASSERT_EQ(attempts.size(), 2u);
  std::printf("worst element: face grid %.4f, plain lattice %.4f\n", grid, plain);
  EXPECT_DOUBLE_EQ(attempts[0]["min_scaled_jacobian"].get<double>(), grid);
  EXPECT_DOUBLE_EQ(attempts[1]["min_scaled_jacobian"].get<double>(), plain);
  EXPECT_EQ(attempts[1]["kept"].get<bool>(), plain > grid);
  EXPECT_EQ(r.report["face_grid"].get<bool>(), !(plain > grid));
  EXPECT_DOUBLE_EQ(worst(r.mesh), std::max(plain, grid));  // the kept mesh is that attempt's
  int plain_stages = 0;
  for (const auto& st : r.report["stages"]) plain_stages += st["name"].get<std::string>().ends_with("(plain lattice)");
  EXPECT_EQ(plain_stages, 7);  // place points, tetrahedralize, recombine, convert, fit, layer, flips
  // --keep: the kept attempt's stages under the usual names, the other's beside them.
  EXPECT_TRUE(fs::exists(o.keep_dir / (plain > grid ? "conformal.face-grid.vtu" : "conformal.plain.vtu")));
  EXPECT_EQ(read_mesh(o.keep_dir / "conformal.vtu").num_elements(), r.mesh.num_elements());
  const CheckReport cr = check_mesh(r.mesh);
  EXPECT_TRUE(cr.passed()) << format_check_report(cr);
}

// Run by tests/scripts/mesher.cmake with HC_FULL=1 (LABELS full); skipped otherwise.
class FullPipeline : public ::testing::TestWithParam<const char*> {};

TEST_P(FullPipeline, DefaultSize) {
  if (!full_runs()) GTEST_SKIP() << "HC_FULL not set";
  PipelineOptions o;
  o.quiet = true;
  verify_sample(GetParam(), o, "default", true);
}

TEST_P(FullPipeline, HalfDefaultSize) {
  if (!full_runs()) GTEST_SKIP() << "HC_FULL not set";
  const Surface in = read_stl(fs::path(HC_SAMPLES) / GetParam());
  PipelineOptions o;
  o.quiet = true;
  o.size = 0.5 * default_mesh_size(in);
  verify_sample(GetParam(), o, "half", true);
}

INSTANTIATE_TEST_SUITE_P(Samples, FullPipeline, ::testing::ValuesIn(kSamples), sample_name);
