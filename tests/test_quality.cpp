// The quality report on tiny inline meshes with hand-computed values.
#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <limits>
#include <nlohmann/json.hpp>
#include <numbers>

#include <iostream>
#include <random>

#include "mesh/element_tables.h"
#include "mesh/geometry.h"
#include "mesh/mesh.h"
#include "quality/mesh_quality.h"
#include "util/error.h"

using namespace hc;

namespace {
// Adds a hex with corners at the 8 given points (hex order) and returns its first node id.
void add_hex(Mesh& m, const std::array<Vec3, 8>& p) {
  const auto base = static_cast<std::int32_t>(m.nodes.size());
  for (const auto& x : p) m.nodes.push_back(x);
  m.block(ElemType::Hex8).add({base, base + 1, base + 2, base + 3, base + 4, base + 5, base + 6, base + 7});
}

std::array<Vec3, 8> box(Vec3 lo, Vec3 hi) {
  return {Vec3{lo.x, lo.y, lo.z}, {hi.x, lo.y, lo.z}, {hi.x, hi.y, lo.z}, {lo.x, hi.y, lo.z},
          {lo.x, lo.y, hi.z},     {hi.x, lo.y, hi.z}, {hi.x, hi.y, hi.z}, {lo.x, hi.y, hi.z}};
}

// Unit cube split into 2x2x2 hexes with shared nodes.
Mesh unit_cube_8() {
  Mesh m;
  auto id = [](int i, int j, int k) { return i + 3 * (j + 3 * k); };
  for (int k = 0; k <= 2; ++k)
    for (int j = 0; j <= 2; ++j)
      for (int i = 0; i <= 2; ++i) m.nodes.push_back({i * 0.5, j * 0.5, k * 0.5});
  auto& b = m.block(ElemType::Hex8);
  for (int k = 0; k < 2; ++k)
    for (int j = 0; j < 2; ++j)
      for (int i = 0; i < 2; ++i)
        b.add({id(i, j, k), id(i + 1, j, k), id(i + 1, j + 1, k), id(i, j + 1, k), id(i, j, k + 1),
               id(i + 1, j, k + 1), id(i + 1, j + 1, k + 1), id(i, j + 1, k + 1)});
  return m;
}
}  // namespace

TEST(Quality, UnitCubeOfEightHexesIsPerfect) {
  const QualityReport r = measure_quality(unit_cube_8());
  EXPECT_EQ(r.nodes, 27u);
  EXPECT_EQ(r.elements, 8u);
  const FamilyQuality& h = r.family(ElemFamily::Hex);
  EXPECT_EQ(h.count, 8u);
  EXPECT_EQ(h.min_scaled_jacobian, 1.0);
  EXPECT_EQ(h.mean_scaled_jacobian, 1.0);
  EXPECT_EQ(h.jacobian_histogram[10], 8u);
  EXPECT_NEAR(r.total_volume, 1.0, 1e-15);
  EXPECT_EQ(h.volume_ratio, 1.0);
  EXPECT_EQ(h.max_aspect_ratio, 1.0);
  EXPECT_EQ(r.max_quad_warp_deg, 0.0);
  EXPECT_EQ(r.quad_faces, 48u);
  EXPECT_EQ(r.tets, 0u);
  EXPECT_EQ(r.family(ElemFamily::Tet).count, 0u);
}

TEST(Quality, ShearedHexMatchesHandValue) {
  // Top face shifted by s = 0.75 in x. At every corner the three edges are two unit vectors
  // spanning the base and (±0.75, 0, ±1): triple product 1, lengths 1, 1, 1.25, so 1/1.25 = 0.8.
  // Shear keeps the volume 1; edge aspect 1.25 / 1; all faces are planar parallelograms.
  Mesh m;
  auto p = box({0, 0, 0}, {1, 1, 1});
  for (int i = 4; i < 8; ++i) p[i].x += 0.75;
  add_hex(m, p);
  const QualityReport r = measure_quality(m);
  const FamilyQuality& h = r.family(ElemFamily::Hex);
  EXPECT_DOUBLE_EQ(h.min_scaled_jacobian, 0.8);
  EXPECT_DOUBLE_EQ(h.mean_scaled_jacobian, 0.8);
  EXPECT_EQ(h.jacobian_histogram[8], 1u);  // (0.7, 0.8]
  EXPECT_NEAR(h.volume, 1.0, 1e-14);
  EXPECT_DOUBLE_EQ(h.max_aspect_ratio, 1.25);
  EXPECT_NEAR(r.max_quad_warp_deg, 0.0, 1e-12);
}

TEST(Quality, HexWithOneCornerRaisedMatchesHandValues) {
  // Corner 6 moved from (1,1,1) to (1,1,2). At corner 6 the edges are (0,-1,-1), (-1,0,-1),
  // (0,0,-2): triple product 2, lengths sqrt2 * sqrt2 * 2 = 4, so 0.5. Corners 5 and 7 give
  // 1/sqrt2, the others 1: the minimum is 0.5 at element 0.
  // Top face (0,0,1) (1,0,1) (1,1,2) (0,1,1): split along 4-6 the triangle normals are
  // (0,-1,1) and (-1,0,1), cos = 1/2, 60 deg; split along 5-7 they are (-1,-1,1) and (0,0,1),
  // cos = 1/sqrt3, 54.74 deg: warp 60 deg. The other faces stay planar.
  // Volume: z on the top is 1 + x y, so the trilinear volume is 1 + 1/4.
  Mesh m;
  auto p = box({0, 0, 0}, {1, 1, 1});
  p[6].z = 2;
  add_hex(m, p);
  const QualityReport r = measure_quality(m);
  const FamilyQuality& h = r.family(ElemFamily::Hex);
  EXPECT_DOUBLE_EQ(h.min_scaled_jacobian, 0.5);
  EXPECT_EQ(h.worst_jacobian_element, 0);
  EXPECT_NEAR(h.volume, 1.25, 1e-14);
  EXPECT_NEAR(r.max_quad_warp_deg, 60.0, 1e-12);
  EXPECT_EQ(r.worst_warp_element, 0);
  EXPECT_EQ(r.worst_warp_local_face, 1);  // S2 = top face 4-5-6-7
  EXPECT_DOUBLE_EQ(h.max_aspect_ratio, 2.0);  // edge 2-6 has length 2, the shortest 1
}

TEST(Quality, QuadWarpOfPlanarAndTwistedQuads) {
  EXPECT_EQ(quad_warp_deg({0, 0, 0}, {2, 0, 0}, {2, 1, 0}, {0, 1, 0}), 0.0);
  // Twisted by h: split 0-2 normals (0,-h,1), (-h,0,1): cos = 1/(1+h^2); split 1-3 normals
  // (-h,-h,1), (0,0,1): cos = 1/sqrt(1+2h^2). For h = 1: max(60, 54.7356) = 60 deg.
  EXPECT_NEAR(quad_warp_deg({0, 0, 0}, {1, 0, 0}, {1, 1, 1}, {0, 1, 0}), 60.0, 1e-12);
  // h = 0.5: acos(0.8) = 36.8699 deg.
  EXPECT_NEAR(quad_warp_deg({0, 0, 0}, {1, 0, 0}, {1, 1, 0.5}, {0, 1, 0}),
              std::acos(0.8) * 180 / std::numbers::pi, 1e-12);
}

TEST(Quality, TetRadiusRatio) {
  // Regular tet: the convention R / (3 r) gives exactly its ideal value 1.
  EXPECT_EQ(tet_radius_ratio({1, 1, 1}, {1, -1, -1}, {-1, 1, -1}, {-1, -1, 1}), 1.0);
  // Rotated and scaled copies agree to rounding.
  EXPECT_DOUBLE_EQ(tet_radius_ratio({2, 0, -std::sqrt(2.0)}, {-2, 0, -std::sqrt(2.0)}, {0, 2, std::sqrt(2.0)}, {0, -2, std::sqrt(2.0)}), 1.0);
  // Corner tet (0,0,0) (1,0,0) (0,1,0) (0,0,1): R = sqrt3/2, V = 1/6, faces 3 x 1/2 + sqrt3/2,
  // r = 3V/S = 1/(3+sqrt3); R/(3r) = sqrt3 (3+sqrt3) / 6 = (1+sqrt3)/2.
  EXPECT_DOUBLE_EQ(tet_radius_ratio({0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}), (1 + std::numbers::sqrt3) / 2);
  // Orientation does not matter; a flat tet is infinite.
  EXPECT_DOUBLE_EQ(tet_radius_ratio({0, 0, 0}, {0, 1, 0}, {1, 0, 0}, {0, 0, 1}), (1 + std::numbers::sqrt3) / 2);
  EXPECT_TRUE(std::isinf(tet_radius_ratio({0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {1, 1, 0})));
}

TEST(Quality, MixedMeshVolumeRatiosAndTets) {
  // A unit hex, a prism (half cube) and a corner tet, not connected: volumes 1, 0.5, 1/6.
  Mesh m;
  add_hex(m, box({0, 0, 0}, {1, 1, 1}));
  const auto b = static_cast<std::int32_t>(m.nodes.size());
  for (Vec3 q : {Vec3{2, 0, 0}, {3, 0, 0}, {2, 1, 0}, {2, 0, 1}, {3, 0, 1}, {2, 1, 1}}) m.nodes.push_back(q);
  m.block(ElemType::Prism6).add({b, b + 1, b + 2, b + 3, b + 4, b + 5});
  const auto t = static_cast<std::int32_t>(m.nodes.size());
  for (Vec3 q : {Vec3{4, 0, 0}, {5, 0, 0}, {4, 1, 0}, {4, 0, 1}}) m.nodes.push_back(q);
  m.block(ElemType::Tet4).add({t, t + 1, t + 2, t + 3});
  const QualityReport r = measure_quality(m);
  const double total = 1 + 0.5 + 1.0 / 6;
  EXPECT_NEAR(r.total_volume, total, 1e-14);
  EXPECT_NEAR(r.family(ElemFamily::Hex).volume_ratio, 1 / total, 1e-14);
  EXPECT_NEAR(r.family(ElemFamily::Prism).volume_ratio, 0.5 / total, 1e-14);
  EXPECT_NEAR(r.family(ElemFamily::Tet).volume_ratio, (1.0 / 6) / total, 1e-14);
  // Right-angled prism: corners 0 and 3 score 1, corners 1, 2, 4, 5 score sin 45 deg.
  EXPECT_DOUBLE_EQ(r.family(ElemFamily::Prism).min_scaled_jacobian, std::sqrt(0.5));
  // Corner tet: corner 0 scores 1; at corner 1 the edges are (-1,1,0), (-1,0,0), (-1,0,1):
  // triple product 1, lengths sqrt2 * 1 * sqrt2, so 1/2 (corners 2 and 3 alike).
  EXPECT_DOUBLE_EQ(r.family(ElemFamily::Tet).min_scaled_jacobian, 0.5);
  EXPECT_EQ(r.family(ElemFamily::Tet).worst_jacobian_element, 2);
  EXPECT_DOUBLE_EQ(r.max_radius_ratio, (1 + std::numbers::sqrt3) / 2);
  EXPECT_EQ(r.worst_radius_element, 2);
  EXPECT_EQ(r.quad_faces, 6u + 3u);
  EXPECT_DOUBLE_EQ(r.family(ElemFamily::Tet).max_aspect_ratio, std::sqrt(2.0));
}

TEST(Quality, InvertedElementLandsInTheNegativeBin) {
  Mesh m;
  m.nodes = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
  m.block(ElemType::Tet4).add({0, 2, 1, 3});
  const QualityReport r = measure_quality(m);
  EXPECT_LT(r.family(ElemFamily::Tet).min_scaled_jacobian, 0);
  EXPECT_EQ(r.family(ElemFamily::Tet).jacobian_histogram[0], 1u);
  EXPECT_NEAR(r.total_volume, -1.0 / 6, 1e-15);
  EXPECT_EQ(r.family(ElemFamily::Tet).volume_ratio, 0.0);  // total not positive
}

TEST(Quality, QuadraticElementsAreMeasuredOnTheirCorners) {
  Mesh m;
  const auto p = box({0, 0, 0}, {1, 1, 1});
  for (const auto& x : p) m.nodes.push_back(x);
  std::vector<std::int32_t> conn = {0, 1, 2, 3, 4, 5, 6, 7};
  // Mid-edge nodes deliberately off the edges: they must not change the corner measures.
  for (int e = 0; e < 12; ++e) {
    conn.push_back(static_cast<std::int32_t>(m.nodes.size()));
    m.nodes.push_back({0.3, 0.3, 0.3});
  }
  m.block(ElemType::Hex20).add(conn);
  const QualityReport r = measure_quality(m);
  EXPECT_EQ(r.family(ElemFamily::Hex).count, 1u);
  EXPECT_EQ(r.family(ElemFamily::Hex).quadratic, 1u);
  EXPECT_EQ(r.family(ElemFamily::Hex).min_scaled_jacobian, 1.0);
  EXPECT_NEAR(r.total_volume, 1.0, 1e-14);
}

TEST(Quality, BadNodeReferenceIsBadInput) {
  Mesh m;
  m.nodes = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  m.block(ElemType::Tet4).add({0, 1, 2, 3});
  try {
    measure_quality(m);
    FAIL() << "expected an error";
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), ErrorKind::BadInput);
    EXPECT_EQ(e.where().element, 0);
  }
}

TEST(Quality, DeterministicAndTableAndJson) {
  // 40^3 perturbed hexes: many chunks, so the parallel merge is exercised.
  Mesh m;
  const int n = 40;
  auto id = [&](int i, int j, int k) { return i + (n + 1) * (j + (n + 1) * k); };
  for (int k = 0; k <= n; ++k)
    for (int j = 0; j <= n; ++j)
      for (int i = 0; i <= n; ++i) {
        const double w = 0.2 * std::sin(12.9898 * i + 78.233 * j + 37.719 * k);
        m.nodes.push_back({i + w, j - w, k + 0.5 * w});
      }
  auto& b = m.block(ElemType::Hex8);
  for (int k = 0; k < n; ++k)
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i)
        b.add({id(i, j, k), id(i + 1, j, k), id(i + 1, j + 1, k), id(i, j + 1, k), id(i, j, k + 1),
               id(i + 1, j, k + 1), id(i + 1, j + 1, k + 1), id(i, j + 1, k + 1)});
  const QualityReport a = measure_quality(m), c = measure_quality(m);
  EXPECT_EQ(quality_to_json(a).dump(), quality_to_json(c).dump());
  EXPECT_EQ(a.family(ElemFamily::Hex).count, std::size_t(n * n * n));
  std::size_t hist = 0;
  for (auto v : a.family(ElemFamily::Hex).jacobian_histogram) hist += v;
  EXPECT_EQ(hist, std::size_t(n * n * n));
  EXPECT_LT(a.family(ElemFamily::Hex).min_scaled_jacobian, 1.0);
  EXPECT_GT(a.max_quad_warp_deg, 0.0);

  const nlohmann::json j = quality_to_json(a);
  EXPECT_EQ(j["families"]["hex"]["count"], n * n * n);
  EXPECT_EQ(j["families"]["tet"]["min_scaled_jacobian"], nullptr);
  EXPECT_EQ(j["tet_radius_ratio"]["max"], nullptr);
  const std::string table = format_quality_table(a, "grid");
  EXPECT_NE(table.find("# node"), std::string::npos);
  EXPECT_NE(table.find("grid"), std::string::npos);
  EXPECT_NE(table.find(std::to_string(n * n * n)), std::string::npos);
}

// det J of the trilinear hex map on [0,1]^3 and of the prism map (triangle x [0,1]) at a point,
// by the textbook formulas, and its minimum over a dense lattice.
namespace {
double hex_det(const std::array<Vec3, 8>& p, double u, double v, double w) {
  static constexpr int c[8][3] = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}, {0, 0, 1}, {1, 0, 1}, {1, 1, 1}, {0, 1, 1}};
  Vec3 du{}, dv{}, dw{};
  for (int i = 0; i < 8; ++i) {
    const double fu = c[i][0] ? u : 1 - u, fv = c[i][1] ? v : 1 - v, fw = c[i][2] ? w : 1 - w;
    const double su = c[i][0] ? 1 : -1, sv = c[i][1] ? 1 : -1, sw = c[i][2] ? 1 : -1;
    du += p[i] * (su * fv * fw), dv += p[i] * (fu * sv * fw), dw += p[i] * (fu * fv * sw);
  }
  return dot(du, cross(dv, dw));
}
double prism_det(const std::array<Vec3, 6>& p, double r, double s, double z) {
  const Vec3 dr = (p[1] - p[0]) * (1 - z) + (p[4] - p[3]) * z, ds = (p[2] - p[0]) * (1 - z) + (p[5] - p[3]) * z;
  const Vec3 dz = (p[3] - p[0]) * (1 - r - s) + (p[4] - p[1]) * r + (p[5] - p[2]) * s;
  return dot(dr, cross(ds, dz));
}
template <std::size_t N>
double interior(ElemType t, const std::array<Vec3, N>& p) {
  std::vector<std::int32_t> ids(N);
  for (std::size_t i = 0; i < N; ++i) ids[i] = static_cast<std::int32_t>(i);
  return min_interior_jacobian(t, ids, std::span<const Vec3>(p.data(), N));
}
double dense_hex_min(const std::array<Vec3, 8>& p) {
  double m = 1e300;
  for (int i = 0; i <= 40; ++i)
    for (int j = 0; j <= 40; ++j)
      for (int k = 0; k <= 40; ++k) m = std::min(m, hex_det(p, i / 40.0, j / 40.0, k / 40.0));
  return m;
}
// The hex and prism the mesher once wrote for pillow_block_prt2 (coarse): every corner positive,
// CalculiX stopped on the hex with "nonpositive jacobian" at a Gauss point.
const std::array<Vec3, 8> kFoldedHex = {Vec3{20.35238111, 7.7223729, 19.22416723}, {22.9893996, 6.25, 13.80775003},
                                        {22.8300838, 10.43668539, 15.4617511},    {22.29266314, 8.31015694, 16.93005269},
                                        {21.54905509, 8.73489241, 19.41254248},   {23.67957239, 8.48606597, 17.72262099},
                                        {23.17874412, 9.5613921, 16.96139756},    {20.14823023, 8.94130461, 18.16835916}};
const std::array<Vec3, 6> kFoldedPrism = {Vec3{11.49337504, 6.12179631, 13.91936077}, {10.14235695, 8.75288347, 12.66177211},
                                          {10.44039492, 10.74303371, 11.67395915},  {9.16687897, 3.05817091, 7.28703112},
                                          {14.12466171, 10.49275731, 7.95170663},   {15.19852195, 7.75669679, 7.64079457}};
}  // namespace

TEST(InteriorJacobian, BoxesAndParallelepipedsAreConstant) {
  EXPECT_DOUBLE_EQ(interior(ElemType::Hex8, box({0, 0, 0}, {1, 2, 3})), 6.0);
  std::array<Vec3, 8> p = box({0, 0, 0}, {1, 1, 1});
  for (auto& x : p) x = Vec3{x.x + 0.3 * x.y, x.y + 0.2 * x.z, x.z};  // linear shear: det 1
  EXPECT_NEAR(interior(ElemType::Hex8, p), 1.0, 1e-12);
  const std::array<Vec3, 6> w = {Vec3{0, 0, 0}, {2, 0, 0}, {0, 2, 0}, {0, 0, 1}, {2, 0, 1}, {0, 2, 1}};
  EXPECT_NEAR(interior(ElemType::Prism6, w), 4.0, 1e-12);  // |(2,0,0) x (0,2,0) . (0,0,1)|
}

TEST(InteriorJacobian, ElementsPositiveAtCornersButFoldedInsideAreCaught) {
  std::vector<std::int32_t> ids8{0, 1, 2, 3, 4, 5, 6, 7}, ids6{0, 1, 2, 3, 4, 5};
  EXPECT_GT(min_corner_jacobian(ElemType::Hex8, ids8, kFoldedHex), 0);
  EXPECT_LT(dense_hex_min(kFoldedHex), 0);
  EXPECT_LT(interior(ElemType::Hex8, kFoldedHex), 0);
  // At CalculiX's 2x2x2 Gauss points the folded hex is negative at one at least.
  const double g0 = 0.5 - 0.5 / std::sqrt(3.0), g1 = 0.5 + 0.5 / std::sqrt(3.0);
  double gmin = 1e300;
  for (double u : {g0, g1})
    for (double v : {g0, g1})
      for (double w : {g0, g1}) gmin = std::min(gmin, hex_det(kFoldedHex, u, v, w));
  EXPECT_LT(gmin, 0);
  EXPECT_GT(min_corner_jacobian(ElemType::Prism6, ids6, kFoldedPrism), 0);
  EXPECT_LT(interior(ElemType::Prism6, kFoldedPrism), 0);
}

TEST(InteriorJacobian, AgreesWithDenseSamplingOnRandomDistortedElements) {
  // Top face turned and shifted against the bottom, plus jitter: many stay positive at the
  // corners while folding between them.
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> jitter(-0.3, 0.3), turn(0, 2.8), shift(-1, 1);
  const auto twist = [&](Vec3 x, double a, Vec3 d) {
    if (x.z < 0.5) return x;
    const double c = std::cos(a), s = std::sin(a), cx = x.x - 0.5, cy = x.y - 0.5;
    return Vec3{0.5 + c * cx - s * cy, 0.5 + s * cx + c * cy, x.z} + d;
  };
  int folded_hexes = 0, valid_hexes = 0, folded_prisms = 0;
  for (int trial = 0; trial < 400; ++trial) {
    std::array<Vec3, 8> p = box({0, 0, 0}, {1, 1, 1});
    const double a = turn(rng);
    const Vec3 d{shift(rng), shift(rng), 0};
    for (auto& x : p) x = twist(x, a, d) + Vec3{jitter(rng), jitter(rng), jitter(rng)};
    std::vector<std::int32_t> ids{0, 1, 2, 3, 4, 5, 6, 7};
    if (!(min_corner_jacobian(ElemType::Hex8, ids, p) > 0)) continue;
    const double f = interior(ElemType::Hex8, p), dense = dense_hex_min(p);
    // Negative somewhere on the lattice: the function says folded. Folded per the function: the
    // true minimum is at most a hair above zero (the subdivision's resolution).
    if (dense < 0) {
      EXPECT_LE(f, 0) << trial;
    }
    if (f <= 0) {
      EXPECT_LT(dense, 1e-3) << trial;
    }
    if (f > 0) {  // a sampled value
      EXPECT_GE(f, dense - 1e-12) << trial;
    }
    (f > 0 ? valid_hexes : folded_hexes) += 1;
  }
  std::cout << "[ interior ] hexes positive at the corners: " << valid_hexes << " valid, " << folded_hexes << " folded\n";
  EXPECT_GT(folded_hexes, 5);
  EXPECT_GT(valid_hexes, 20);
  for (int trial = 0; trial < 400; ++trial) {
    std::array<Vec3, 6> p = {Vec3{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}, {1, 0, 1}, {0, 1, 1}};
    const double a = turn(rng);
    const Vec3 d{shift(rng), shift(rng), 0};
    for (auto& x : p) x = twist(x, a, d) + Vec3{jitter(rng), jitter(rng), jitter(rng)};
    std::vector<std::int32_t> ids{0, 1, 2, 3, 4, 5};
    if (!(min_corner_jacobian(ElemType::Prism6, ids, p) > 0)) continue;
    double dense = 1e300;  // exact minimum lies on a vertical edge: sample those finely
    for (int k = 0; k <= 2000; ++k)
      for (const auto& rs : {std::array<double, 2>{0, 0}, {1, 0}, {0, 1}}) dense = std::min(dense, prism_det(p, rs[0], rs[1], k / 2000.0));
    EXPECT_NEAR(interior(ElemType::Prism6, p), dense, 1e-6) << trial;
    folded_prisms += dense < 0;
  }
  std::cout << "[ interior ] prisms positive at the corners and folded: " << folded_prisms << "\n";
  EXPECT_GT(folded_prisms, 5);
}

// The minimum with a bound skips corners certified above it (no square root): it must give the
// full minimum bit for bit, and a certified corner must never be at or below the bound.
TEST(ScaledJacobian, BoundedMinimumIsBitIdenticalToTheFullOne) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> jitter(-0.45, 0.45), scale(-8, 8);
  const std::array<Vec3, 8> cube = box({0, 0, 0}, {1, 1, 1});
  const std::array<Vec3, 6> wedge = {Vec3{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}, {1, 0, 1}, {0, 1, 1}};
  const std::array<Vec3, 5> pyramid = {Vec3{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}, {0.5, 0.5, 0.7}};
  const std::array<Vec3, 4> tet = {Vec3{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
  const auto bits = [](double v) { return std::bit_cast<std::uint64_t>(v); };
  int certified_close = 0;
  for (int trial = 0; trial < 4000; ++trial) {
    const ElemType types[] = {ElemType::Tet4, ElemType::Pyramid5, ElemType::Prism6, ElemType::Hex8};
    const ElemType t = types[trial % 4];
    std::vector<Vec3> p;
    if (t == ElemType::Hex8) p.assign(cube.begin(), cube.end());
    else if (t == ElemType::Prism6) p.assign(wedge.begin(), wedge.end());
    else if (t == ElemType::Pyramid5) p.assign(pyramid.begin(), pyramid.end());
    else p.assign(tet.begin(), tet.end());
    const double s = std::pow(10.0, scale(rng));  // the test must hold at any size
    for (auto& x : p) x = (x + Vec3{jitter(rng), jitter(rng), jitter(rng)}) * s;
    if (trial % 97 == 0) p[1] = p[0];  // a zero edge: those corners are 0
    std::vector<std::int32_t> ids(p.size());
    for (std::size_t i = 0; i < ids.size(); ++i) ids[i] = static_cast<std::int32_t>(i);
    double full = std::numeric_limits<double>::infinity();
    const int nc = static_cast<int>(element_table(t).corner_triples.size());
    for (int c = 0; c < nc; ++c) full = std::min(full, corner_scaled_jacobian(t, ids, p, c));
    EXPECT_EQ(bits(min_scaled_jacobian(t, ids, p)), bits(full)) << trial;
    for (double b : {std::numeric_limits<double>::infinity(), 1.0, 0.5, 0.1, 1e-3, 0.0, -0.5, full,
                     std::nextafter(full, 2.0), std::nextafter(full, -2.0), full * (1 + 1e-10), full * (1 - 1e-10)})
      EXPECT_EQ(bits(min_scaled_jacobian_below(t, ids, p, b)), bits(std::min(b, full))) << trial << " " << b;
    // Corner by corner: certified above a bound hugging its value only when truly above.
    for (int c = 0; c < nc; ++c) {
      const CornerTriple& ct = element_table(t).corner_triples[static_cast<std::size_t>(c)];
      const Vec3 a = p[ct.nbr[0]] - p[ct.corner], b = p[ct.nbr[1]] - p[ct.corner], d = p[ct.nbr[2]] - p[ct.corner];
      const double v = corner_scaled_jacobian(t, ids, p, c);
      for (double f : {1.0, 1 - 1e-12, 1 - 1e-10, 1 - 1e-8, 1 - 1e-6}) {
        const ScaledJacobianBound bound(v * f);
        const bool cert = bound.certifies(triple(a, b, d), norm2(a), norm2(b), norm2(d));
        if (cert) {
          EXPECT_GT(v, v * f) << trial << " corner " << c;
        }
        certified_close += cert && f == 1 - 1e-8;
      }
    }
  }
  EXPECT_GT(certified_close, 1000);  // the test is not vacuous: 1e-8 below the value certifies
}
