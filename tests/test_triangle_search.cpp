// TriangleSearch against brute force: the closest point of a set of triangles (a CAD sample
// with long thin triangles, and tiny inline ones) and the box query.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <random>

#include "io/mesh_io.h"
#include "mesh/geometry.h"
#include "mesh/surface_projector.h"
#include "mesher/triangle_search.h"
#include "util/error.h"

namespace fs = std::filesystem;
using namespace hc;

namespace {

double brute_distance(const Surface& s, const Vec3& p) {
  double best = std::numeric_limits<double>::infinity();
  for (const auto& t : s.triangles) {
    const Vec3 c = closest_point_on_triangle(p, s.vertices[static_cast<std::size_t>(t[0])], s.vertices[static_cast<std::size_t>(t[1])],
                                       s.vertices[static_cast<std::size_t>(t[2])]);
    best = std::min(best, norm(c - p));
  }
  return best;
}

double triangle_distance(const Surface& s, std::uint32_t t, const Vec3& p) {
  const auto& tr = s.triangles[t];
  return norm(closest_point_on_triangle(p, s.vertices[static_cast<std::size_t>(tr[0])], s.vertices[static_cast<std::size_t>(tr[1])],
                                  s.vertices[static_cast<std::size_t>(tr[2])]) -
              p);
}

}  // namespace

TEST(TriangleSearch, ClosestMatchesBruteForceOnThinCadTriangles) {
  const Surface s = read_stl(fs::path(HC_SAMPLES) / "pillow_block_prt2.stl");
  const BoundingBox bb = bounding_box(s.vertices);
  const double diag = bb.diagonal();
  for (const double piece : {diag, 0.05 * diag, 0.01 * diag}) {
    const TriangleSearch search(s, piece);
    EXPECT_GE(search.pieces(), s.triangles.size());
    std::mt19937 rng(7);
    std::uniform_real_distribution<double> u(0, 1);
    std::int64_t hint = -1;
    for (int i = 0; i < 3000; ++i) {
      Vec3 p;
      if (i % 2) {  // near the surface: a point of a random triangle, pushed off a little
        const auto& t = s.triangles[rng() % s.triangles.size()];
        double w0 = u(rng), w1 = u(rng);
        if (w0 + w1 > 1) w0 = 1 - w0, w1 = 1 - w1;
        p = s.vertices[static_cast<std::size_t>(t[0])] * (1 - w0 - w1) + s.vertices[static_cast<std::size_t>(t[1])] * w0 +
            s.vertices[static_cast<std::size_t>(t[2])] * w1 + Vec3{u(rng) - 0.5, u(rng) - 0.5, u(rng) - 0.5} * (0.02 * diag);
      } else {
        p = {bb.min.x + u(rng) * (bb.max.x - bb.min.x), bb.min.y + u(rng) * (bb.max.y - bb.min.y), bb.min.z + u(rng) * (bb.max.z - bb.min.z)};
      }
      const double want = brute_distance(s, p);
      // Hints far away or near must not change the answer.
      const TriangleSearch::Hit h = search.closest(p, i % 3 ? hint : -1);
      hint = h.triangle;
      ASSERT_NEAR(norm(h.point - p), want, 1e-9 * diag) << "query " << i << " piece " << piece;
      ASSERT_NEAR(triangle_distance(s, h.triangle, p), want, 1e-9 * diag);
    }
  }
}

TEST(TriangleSearch, NearHoldsEveryTriangleMeetingTheBox) {
  const Surface s = read_stl(fs::path(HC_SAMPLES) / "pillow_block_prt2.stl");
  const BoundingBox bb = bounding_box(s.vertices);
  const double diag = bb.diagonal();
  const TriangleSearch search(s, 0.02 * diag);
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(0, 1);
  std::vector<std::uint32_t> got;
  for (int i = 0; i < 300; ++i) {
    const Vec3 c{bb.min.x + u(rng) * (bb.max.x - bb.min.x), bb.min.y + u(rng) * (bb.max.y - bb.min.y), bb.min.z + u(rng) * (bb.max.z - bb.min.z)};
    const double r = 0.05 * diag * u(rng);
    search.near(c - Vec3{r, r, r}, c + Vec3{r, r, r}, got);
    ASSERT_TRUE(std::is_sorted(got.begin(), got.end()));
    ASSERT_EQ(std::adjacent_find(got.begin(), got.end()), got.end());
    // A triangle whose closest point to c is inside the box meets it: it must be listed.
    for (std::uint32_t t = 0; t < s.triangles.size(); ++t) {
      const auto& tr = s.triangles[t];
      const Vec3 q = closest_point_on_triangle(c, s.vertices[static_cast<std::size_t>(tr[0])], s.vertices[static_cast<std::size_t>(tr[1])],
                                         s.vertices[static_cast<std::size_t>(tr[2])]);
      if (std::abs(q.x - c.x) < r && std::abs(q.y - c.y) < r && std::abs(q.z - c.z) < r) {
        ASSERT_TRUE(std::binary_search(got.begin(), got.end(), t)) << "triangle " << t << " query " << i;
      }
    }
  }
}

TEST(TriangleSearch, OneTriangle) {
  Surface s;
  s.vertices = {{0, 0, 0}, {100, 0, 0}, {0, 1, 0}};
  s.triangles = {{0, 1, 2}};
  const TriangleSearch search(s, 1);
  EXPECT_GT(search.pieces(), 50u);  // a sliver 100 long cut to pieces of length 1
  const TriangleSearch::Hit h = search.closest({50, 0.25, 3});
  EXPECT_EQ(h.triangle, 0u);
  EXPECT_NEAR(h.point.x, 50, 1e-12);
  EXPECT_NEAR(h.point.y, 0.25, 1e-12);
  EXPECT_NEAR(h.point.z, 0, 1e-12);
  EXPECT_THROW(TriangleSearch(Surface{}, 1), Error);
  // A length far below the triangle's size is raised: a few hundred thousand pieces, not 10^18.
  const TriangleSearch fine(s, 1e-9);
  EXPECT_LT(fine.pieces(), 1'500'000u);
  EXPECT_NEAR(fine.closest({50, 0.25, 3}).point.y, 0.25, 1e-12);
}
