// The mesh model, element tables, topology and geometry on tiny inline meshes.
#include <gtest/gtest.h>

#include <numeric>

#include "mesh/element_tables.h"
#include "mesh/geometry.h"
#include "mesh/mesh.h"
#include "mesh/topology.h"

using namespace hc;

namespace {
// Two unit hexes sharing the face x = 1.
Mesh two_hexes() {
  Mesh m;
  for (int k = 0; k <= 1; ++k)
    for (int j = 0; j <= 1; ++j)
      for (int i = 0; i <= 2; ++i) m.nodes.push_back({double(i), double(j), double(k)});
  auto id = [](int i, int j, int k) { return i + 3 * (j + 2 * k); };
  auto& b = m.block(ElemType::Hex8);
  for (int i = 0; i < 2; ++i)
    b.add({id(i, 0, 0), id(i + 1, 0, 0), id(i + 1, 1, 0), id(i, 1, 0), id(i, 0, 1), id(i + 1, 0, 1),
           id(i + 1, 1, 1), id(i, 1, 1)});
  return m;
}
}  // namespace

TEST(ElementTables, EveryFaceIsWoundOutward) {
  // Reference elements with positive orientation; each face normal must point away from the centroid.
  const std::vector<std::pair<ElemType, std::vector<Vec3>>> refs = {
      {ElemType::Tet4, {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}}},
      {ElemType::Pyramid5, {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}, {0.5, 0.5, 1}}},
      {ElemType::Prism6, {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}, {1, 0, 1}, {0, 1, 1}}},
      {ElemType::Hex8, {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}, {0, 0, 1}, {1, 0, 1}, {1, 1, 1}, {0, 1, 1}}}};
  for (const auto& [t, xyz] : refs) {
    std::vector<std::int32_t> nodes(xyz.size());
    std::iota(nodes.begin(), nodes.end(), 0);
    Vec3 c{};
    for (const auto& p : xyz) c += p / double(xyz.size());
    for (const auto& f : element_table(t).faces) {
      Vec3 fc{}, n{};
      for (int i = 0; i < f.size; ++i) fc += xyz[f.v[i]] / double(f.size);
      for (int i = 0; i < f.size; ++i) n += cross(xyz[f.v[i]] - fc, xyz[f.v[(i + 1) % f.size]] - fc);
      EXPECT_GT(dot(n, fc - c), 0) << to_string(t);
    }
    for (int k = 0; k < int(element_table(t).corner_triples.size()); ++k)
      EXPECT_GT(corner_jacobian(t, nodes, xyz, k), 0) << to_string(t) << " corner " << k;
    EXPECT_GT(element_volume(t, nodes, xyz), 0);
  }
}

TEST(Geometry, VolumesAreExact) {
  const std::vector<Vec3> hex = {{0, 0, 0}, {2, 0, 0}, {2, 1, 0}, {0, 1, 0},
                                 {0, 0, 3}, {2, 0, 3}, {2, 1, 3}, {0, 1, 3}};
  const std::vector<std::int32_t> h = {0, 1, 2, 3, 4, 5, 6, 7};
  EXPECT_NEAR(element_volume(ElemType::Hex8, h, hex), 6.0, 1e-14);
  EXPECT_DOUBLE_EQ(min_scaled_jacobian(ElemType::Hex8, h, hex), 1.0);
  const std::vector<Vec3> pri = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 2}, {1, 0, 2}, {0, 1, 2}};
  const std::vector<std::int32_t> p = {0, 1, 2, 3, 4, 5};
  EXPECT_NEAR(element_volume(ElemType::Prism6, p, pri), 1.0, 1e-14);
  // A sheared (non-affine) hex: top face tilted; its volume is the trilinear integral.
  auto skew = hex;
  skew[6] = {2.5, 1.5, 3.5};
  // Split the trilinear hex into 6 tets would not be exact; compare with a fine midpoint sum instead.
  double fine = 0;
  const int N = 40;
  for (int a = 0; a < N; ++a)
    for (int b = 0; b < N; ++b)
      for (int c = 0; c < N; ++c) {
        const double u = (a + 0.5) / N, v = (b + 0.5) / N, w = (c + 0.5) / N;
        auto X = [&](double uu, double vv, double ww) {
          return skew[0] * ((1 - uu) * (1 - vv) * (1 - ww)) + skew[1] * (uu * (1 - vv) * (1 - ww)) +
                 skew[2] * (uu * vv * (1 - ww)) + skew[3] * ((1 - uu) * vv * (1 - ww)) +
                 skew[4] * ((1 - uu) * (1 - vv) * ww) + skew[5] * (uu * (1 - vv) * ww) +
                 skew[6] * (uu * vv * ww) + skew[7] * ((1 - uu) * vv * ww);
        };
        const double e = 1e-6;
        const Vec3 du = (X(u + e, v, w) - X(u - e, v, w)) / (2 * e);
        const Vec3 dv = (X(u, v + e, w) - X(u, v - e, w)) / (2 * e);
        const Vec3 dw = (X(u, v, w + e) - X(u, v, w - e)) / (2 * e);
        fine += triple(du, dv, dw) / (N * N * N);
      }
  EXPECT_NEAR(element_volume(ElemType::Hex8, h, skew), fine, 1e-6);
}

TEST(Topology, TwoHexesShareOneFace) {
  const Mesh m = two_hexes();
  EXPECT_EQ(m.num_elements(), 2u);
  const auto g = group_faces(m);
  EXPECT_EQ(g.num_groups(), 11u);
  EXPECT_EQ(boundary_faces(m).size(), 10u);
  EXPECT_EQ(unique_edges(m).size(), 20u);
  const auto nb = face_neighbours(m);
  EXPECT_EQ(nb[0][3], 1);  // face S4 (1,2,6,5) of the first hex is x = 1
  EXPECT_EQ(nb[1][5], 0);
  const auto n2e = node_to_elements(m);
  EXPECT_EQ(n2e[1].size(), 2u);
  EXPECT_EQ(n2e[0].size(), 1u);
}

TEST(MeshModel, BlocksAndGlobalIds) {
  Mesh m = two_hexes();
  m.block(ElemType::Tet4).add({0, 1, 3, 6});
  EXPECT_EQ(m.num_elements(ElemType::Tet4), 1u);
  EXPECT_EQ(m.global_id(ElemRef{1, 0}), 2u);
  EXPECT_EQ(m.ref(2), (ElemRef{1, 0}));
  EXPECT_FALSE(m.has_regions());
  m.block(ElemType::Tet4).add({0, 1, 3, 6}, 7);
  EXPECT_EQ(m.blocks[1].region, (std::vector<std::int32_t>{0, 7}));
}
