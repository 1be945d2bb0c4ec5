// Quadratic conversion, surface projection, boundary patches and face loads on small meshes
// built inline (no solver needed; the CalculiX runs are in test_fe_ccx.cpp).
#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <set>

#include "fe/fe_meshes.h"
#include "io/fe_analysis.h"
#include "mesh/boundary_patches.h"
#include "mesh/element_tables.h"
#include "mesh/face_loads.h"
#include "mesh/geometry.h"
#include "mesh/make_quadratic.h"
#include "mesh/quadratic_jacobian.h"
#include "mesh/surface_projector.h"
#include "mesh/topology.h"
#include "util/error.h"

#include <nlohmann/json.hpp>

using namespace hc;
using namespace hc::fe_test;

TEST(MakeQuadratic, OneNodePerUniqueEdgeSharedByNeighbours) {
  const Mesh lin = hex_block(2, 1, 1, 2, 1, 1);  // 12 nodes, 20 unique edges
  QuadraticReport rep;
  const Mesh q = make_quadratic(lin, {}, &rep);
  EXPECT_EQ(rep.new_nodes, 20u);
  ASSERT_EQ(q.nodes.size(), 32u);
  ASSERT_EQ(q.blocks.size(), 1u);
  EXPECT_EQ(q.blocks[0].type, ElemType::Hex20);
  ASSERT_EQ(q.blocks[0].size(), 2u);
  // Every mid-edge node sits at the middle of its edge (table order), and the shared face x = 1
  // has the same four mid-edge nodes in both hexes.
  std::map<std::pair<int, int>, int> seen;
  for (std::size_t e = 0; e < 2; ++e) {
    const auto n = q.blocks[0].element(e);
    const auto& edges = element_table(ElemType::Hex8).edges;
    for (std::size_t k = 0; k < edges.size(); ++k) {
      const int a = n[edges[k][0]], b = n[edges[k][1]], mid = n[8 + k];
      const Vec3 expect = (q.nodes[a] + q.nodes[b]) * 0.5;
      EXPECT_LT(norm(q.nodes[mid] - expect), 1e-15);
      auto [it, inserted] = seen.emplace(std::minmax(a, b), mid);
      if (!inserted) {
        EXPECT_EQ(it->second, mid) << "edge " << a << "-" << b << " got two mid nodes";
      }
    }
  }
  EXPECT_EQ(seen.size(), 20u);
}

TEST(MakeQuadratic, MixedTypesKeepBlocksRegionsAndShareEdges) {
  Mesh m = tet_block(2, 2, 1, 2, 2, 1);
  const std::size_t ntet = m.blocks[0].size();
  m.blocks[0].region.assign(ntet, 7);
  const Mesh p = prism_block(1, 1, 1, 1, 1, 1);
  // Put a prism layer on top (z in [1, 2]) sharing no nodes: two blocks, different types.
  const auto off = static_cast<std::int32_t>(m.nodes.size());
  for (auto v : p.nodes) m.nodes.push_back(v + Vec3{0, 0, 1.5});
  for (std::size_t e = 0; e < p.blocks[0].size(); ++e) {
    std::vector<std::int32_t> n(p.blocks[0].element(e).begin(), p.blocks[0].element(e).end());
    for (auto& x : n) x += off;
    m.block(ElemType::Prism6).add(n);
  }
  const std::size_t edges = unique_edges(m).size();
  QuadraticReport rep;
  const Mesh q = make_quadratic(m, {}, &rep);
  EXPECT_EQ(rep.new_nodes, edges);
  EXPECT_EQ(q.nodes.size(), m.nodes.size() + edges);
  ASSERT_EQ(q.blocks.size(), 2u);
  EXPECT_EQ(q.blocks[0].type, ElemType::Tet10);
  EXPECT_EQ(q.blocks[1].type, ElemType::Prism15);
  EXPECT_EQ(q.blocks[0].region, std::vector<std::int32_t>(ntet, 7));
  // Converting again keeps everything (already quadratic).
  const Mesh q2 = make_quadratic(q);
  EXPECT_EQ(q2.nodes.size(), q.nodes.size());
  EXPECT_EQ(q2.blocks[0].conn, q.blocks[0].conn);
}

TEST(MakeQuadratic, RefusesPyramids) {
  Mesh m;
  m.nodes = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}, {0.5, 0.5, 1}};
  m.block(ElemType::Pyramid5).add({0, 1, 2, 3, 4});
  try {
    make_quadratic(m);
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), ErrorKind::BadInput);
  }
}

TEST(MakeQuadratic, BoundaryMidNodesGoOntoTheSurface) {
  const double r = 1, h = 1;
  const Mesh lin = hex_cylinder(r, h, 2, 2, 1);  // 8 segments around: chords well inside the circle
  const Surface s = cylinder_surface(r, h, 720);
  const SurfaceProjector proj(s);
  QuadraticOptions opt;
  opt.boundary_midpoint = project_to_surface(lin, proj);
  QuadraticReport rep;
  const Mesh q = make_quadratic(lin, opt, &rep);
  EXPECT_GT(rep.moved, 0u);
  EXPECT_EQ(rep.kept_straight, 0u);
  // Mid-edge nodes of edges on the lateral surface: radius r up to the STL's chord error.
  const double chord_err = r * (1 - std::cos(M_PI / 720));
  int lateral = 0;
  const auto& edges = element_table(ElemType::Hex8).edges;
  for (std::size_t e = 0; e < q.blocks[0].size(); ++e) {
    const auto n = q.blocks[0].element(e);
    for (std::size_t k = 0; k < edges.size(); ++k) {
      const Vec3 a = q.nodes[n[edges[k][0]]], b = q.nodes[n[edges[k][1]]], mid = q.nodes[n[8 + k]];
      const double ra = std::hypot(a.x, a.y), rb = std::hypot(b.x, b.y);
      if (std::abs(ra - r) < 1e-12 && std::abs(rb - r) < 1e-12) {
        EXPECT_NEAR(std::hypot(mid.x, mid.y), r, chord_err + 1e-12);
        EXPECT_NEAR(mid.z, 0.5 * (a.z + b.z), 1e-9);
        ++lateral;
      } else if (std::abs(a.z - b.z) < 1e-12 && (a.z == 0 || a.z == h)) {
        // Edges in the flat end caps stay straight (the cap is planar).
        EXPECT_LT(norm(mid - (a + b) * 0.5), 1e-12);
      }
    }
  }
  EXPECT_GT(lateral, 0);
}

TEST(SurfaceProjector, NearestMatchesBruteForce) {
  const Surface s = cylinder_surface(1, 2, 37);
  const SurfaceProjector proj(s);
  std::uint32_t seed = 12345;
  auto rnd = [&] { return (seed = seed * 1664525u + 1013904223u) / 4294967296.0; };
  for (int i = 0; i < 300; ++i) {
    const Vec3 p{4 * rnd() - 2, 4 * rnd() - 2, 4 * rnd() - 1};
    double best = 1e300;
    for (const auto& t : s.triangles)
      best = std::min(best, norm(closest_point_on_triangle(p, s.vertices[t[0]], s.vertices[t[1]], s.vertices[t[2]]) - p));
    const SurfacePoint q = proj.nearest(p);
    EXPECT_NEAR(q.distance, best, 1e-12) << "query " << i;
    EXPECT_NEAR(norm(q.point - p), q.distance, 1e-12);
  }
}

TEST(BoundaryPatches, BoxSplitsIntoSixSidesWithAndWithoutSurface) {
  const Mesh m = hex_block(4, 2, 2, 4, 1, 1);
  const Surface s = box_surface(4, 1, 1, 3);
  for (const Surface* surf : {static_cast<const Surface*>(nullptr), &s}) {
    PatchOptions po;
    po.surface = surf;
    const auto patches = boundary_patches(m, po);
    ASSERT_EQ(patches.size(), 6u) << (surf ? "with STL" : "mesh only");
    std::multiset<double> areas;
    std::size_t faces = 0;
    for (const auto& p : patches) {
      areas.insert(std::round(p.area * 1e9) / 1e9);
      faces += p.faces.size();
      EXPECT_NEAR(norm(p.mean_normal), 1.0, 1e-12) << p.name << " is flat";
      for (const auto& f : p.faces)
        EXPECT_NEAR(dot(normalized(face_normal(f, m.nodes)), p.mean_normal), 1.0, 1e-12) << p.name;
    }
    EXPECT_EQ(faces, boundary_faces(m).size());
    EXPECT_EQ(areas, (std::multiset<double>{1, 1, 4, 4, 4, 4}));
    EXPECT_EQ(patches[0].name, "P1");
  }
}

TEST(BoundaryPatches, SolidsSplitPatchesAndCarryTheirNames) {
  const Mesh m = hex_block(4, 1, 1, 4, 1, 1);
  Surface s = box_surface(4, 1, 1, 4);
  // The STL triangles with centroid x < 2 belong to solid "left", the others to "right".
  s.solid_names = {"left", "right"};
  for (const auto& t : s.triangles) {
    const double cx = (s.vertices[t[0]].x + s.vertices[t[1]].x + s.vertices[t[2]].x) / 3;
    s.solid.push_back(cx < 2 ? 0 : 1);
  }
  PatchOptions po;
  po.surface = &s;
  const auto patches = boundary_patches(m, po);
  // Four long sides split in two, plus two ends.
  ASSERT_EQ(patches.size(), 10u);
  std::map<std::string, double> area;
  for (const auto& p : patches) area[p.solid] += p.area;
  EXPECT_NEAR(area["left"], 9.0, 1e-12);
  EXPECT_NEAR(area["right"], 9.0, 1e-12);
}

TEST(FaceLoads, WeightsAreTheIntegralsOfTheShapeFunctions) {
  // One hex20 and one tet10 with flat faces: quad8 corners get -A/12, mid nodes A/3; tri6 corners 0,
  // mid nodes A/3.
  const Mesh hex = make_quadratic(hex_block(1, 1, 1, 2, 3, 1));
  const auto hf = boundary_faces(hex);
  for (const auto& f : hf) {
    const double a = face_area(f, hex.nodes);
    const auto w = face_node_weights(hex, f);
    ASSERT_EQ(w.size(), 8u);
    for (int i = 0; i < 4; ++i) EXPECT_NEAR(w[i], -a / 12, 1e-12);
    for (int i = 4; i < 8; ++i) EXPECT_NEAR(w[i], a / 3, 1e-12);
    // The face's mid nodes are the midpoints of its corner edges, in order.
    const auto n = face_all_nodes(hex, f);
    for (int i = 0; i < 4; ++i)
      EXPECT_LT(norm(hex.nodes[n[4 + i]] - (hex.nodes[n[i]] + hex.nodes[n[(i + 1) % 4]]) * 0.5), 1e-14);
  }
  const Mesh tet = make_quadratic(tet_block(1, 1, 1, 1, 1, 1));
  for (const auto& f : boundary_faces(tet)) {
    const double a = face_area(f, tet.nodes);
    const auto w = face_node_weights(tet, f);
    ASSERT_EQ(w.size(), 6u);
    for (int i = 0; i < 3; ++i) EXPECT_NEAR(w[i], 0, 1e-12);
    for (int i = 3; i < 6; ++i) EXPECT_NEAR(w[i], a / 3, 1e-12);
  }
  // Linear faces: equal shares; the total of consistent forces is the given force.
  const Mesh lin = hex_block(3, 2, 1, 3, 2, 1);
  std::vector<ElementFace> top;
  for (const auto& f : boundary_faces(lin))
    if (face_normal(f, lin.nodes).z > 0.1) top.push_back(f);
  const auto forces = consistent_nodal_forces(lin, top, {0, 0, -6});
  Vec3 sum{};
  for (const auto& [n, F] : forces) sum += F;
  EXPECT_NEAR(sum.z, -6, 1e-12);
  EXPECT_NEAR(forces.at(static_cast<std::int32_t>(lin.nodes.size() - 1)).z, -6.0 / 6 / 4, 1e-12);  // a corner node
}

TEST(FeAnalysis, ParsesTheSchemaAndRejectsMistakes) {
  const auto j = nlohmann::json::parse(R"({
    "title": "beam", "material": {"name": "steel", "E": 210000, "nu": 0.3, "density": 7.85e-9},
    "surfaces": {"TOP_END": {"from": ["P2", "P3"], "box": {"min": [9, -1, -1], "max": [11, 2, 2]},
                 "half_space": {"point": [0, 0, 0.5], "normal": [0, 0, 1]}, "normal": [0, 0, 1]}},
    "fixed": [{"surface": "P1"}, {"surface": "P4", "dofs": [2]}],
    "pressure": [{"surface": "P5", "value": 2.5}],
    "force": [{"surface": "TOP_END", "total": [0, 0, -1]}],
    "output": {"print_u": ["TOP_END"]}})");
  const FeAnalysis a = parse_fe_analysis(j);
  EXPECT_EQ(a.material.name, "steel");
  EXPECT_DOUBLE_EQ(*a.material.density, 7.85e-9);
  ASSERT_EQ(a.surfaces.size(), 1u);
  EXPECT_EQ(a.surfaces[0].from, (std::vector<std::string>{"P2", "P3"}));
  ASSERT_TRUE(a.surfaces[0].box.has_value());
  EXPECT_EQ(a.fixed[0].dofs, (std::vector<int>{1, 2, 3}));
  EXPECT_EQ(a.fixed[1].dofs, (std::vector<int>{2}));
  EXPECT_EQ(a.print_u, (std::vector<std::string>{"TOP_END"}));
  EXPECT_TRUE(a.frd);
  const char* bad[] = {
      R"({"material": {"E": 1, "nu": 0.3}, "pressure": [{"surface": "P1", "value": 1}]})",  // no support
      R"({"material": {"E": 1, "nu": 0.3}, "fixed": [{"surface": "P1"}]})",                 // no load
      R"({"material": {"E": 1, "nu": 0.6}, "fixed": [{"surface": "P1"}], "pressure": [{"surface": "P1", "value": 1}]})",
      R"({"material": {"E": 1, "nu": 0.3}, "fixed": [{"surface": "P1", "dofs": [4]}], "pressure": [{"surface": "P1", "value": 1}]})",
      R"({"material": {"E": 1, "nu": 0.3}, "fixed": [{"surface": "P1"}], "presure": []})",  // misspelt key
  };
  for (const char* b : bad) {
    try {
      parse_fe_analysis(nlohmann::json::parse(b));
      ADD_FAILURE() << "accepted: " << b;
    } catch (const Error& e) {
      EXPECT_EQ(e.kind(), ErrorKind::BadInput);
    }
  }
}

TEST(QuadraticJacobian, StraightIsOneAndFoldingIsNegative) {
  for (const Mesh& lin : {tet_block(1, 1, 1, 1, 1, 1), prism_block(1, 1, 1, 1, 1, 1), hex_block(1, 1, 1, 1, 1, 1)}) {
    Mesh q = make_quadratic(lin);
    const auto& b = q.blocks[0];
    for (std::size_t i = 0; i < b.size(); ++i) {
      const auto e = b.element(i);
      EXPECT_NEAR(jacobian_ratio(b.type, e, q.nodes), 1.0, 1e-6) << to_string(b.type);
      EXPECT_NEAR(jacobian_ratio(lin.blocks[0].type, lin.blocks[0].element(i), lin.nodes), 1.0, 1e-6);
    }
    // Push the first mid-edge node of element 0 across the element: it folds.
    const auto e = b.element(0);
    const int nc = corners_per_element(b.type);
    Vec3 c{};
    for (int k = 0; k < nc; ++k) c += q.nodes[e[k]] / nc;
    const std::int32_t mid = e[nc];
    q.nodes[mid] = q.nodes[mid] + (c - q.nodes[mid]) * 2.5;
    EXPECT_LT(jacobian_ratio(b.type, e, q.nodes), 0.0) << to_string(b.type);
  }
}

TEST(MakeQuadratic, MovesThatFoldElementsAreReverted) {
  const Mesh lin = tet_block(2, 2, 2, 1, 1, 1);
  QuadraticOptions opt;
  opt.max_relative_move = 10;
  // A hostile "surface": every boundary mid-edge node pulled deep inside, toward the block centre.
  opt.boundary_midpoint = [](std::int32_t, std::int32_t, const Vec3& a, const Vec3& b) {
    const Vec3 mid = (a + b) * 0.5;
    return mid + (Vec3{0.5, 0.5, 0.5} - mid) * 0.9;
  };
  QuadraticReport rep;
  const Mesh q = make_quadratic(lin, opt, &rep);
  EXPECT_GT(rep.reverted, 0u);
  for (std::size_t i = 0; i < q.blocks[0].size(); ++i)
    EXPECT_GT(jacobian_ratio(ElemType::Tet10, q.blocks[0].element(i), q.nodes), 0.0) << "element " << i;
}
