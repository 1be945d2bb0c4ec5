// improve_nodes runs its sweeps on every core with the moves of one thread in node order, so the
// result must not depend on the thread count: here a jittered hex grid is optimised on one
// thread and on all, and the node coordinates must agree bit for bit.
#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <cstring>
#include <random>

#include "mesh/mesh.h"
#include "mesher/improve_nodes.h"

namespace {

using namespace hc;

// n^3 unit hexes; interior nodes moved by up to `jitter` per axis (fixed seed), boundary fixed.
Mesh jittered_grid(int n, double jitter, std::vector<char>& movable) {
  Mesh m;
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> d(-jitter, jitter);
  const auto id = [n](int i, int j, int k) { return static_cast<std::int32_t>((k * (n + 1) + j) * (n + 1) + i); };
  for (int k = 0; k <= n; ++k)
    for (int j = 0; j <= n; ++j)
      for (int i = 0; i <= n; ++i) {
        const bool inner = i > 0 && j > 0 && k > 0 && i < n && j < n && k < n;
        Vec3 p{double(i), double(j), double(k)};
        if (inner) p += Vec3{d(rng), d(rng), d(rng)};
        m.nodes.push_back(p);
        movable.push_back(inner ? 1 : 0);
      }
  auto& b = m.block(ElemType::Hex8);
  for (int k = 0; k < n; ++k)
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i)
        b.add({id(i, j, k), id(i + 1, j, k), id(i + 1, j + 1, k), id(i, j + 1, k), id(i, j, k + 1), id(i + 1, j, k + 1),
               id(i + 1, j + 1, k + 1), id(i, j + 1, k + 1)});
  return m;
}

bool same_bits(const std::vector<Vec3>& a, const std::vector<Vec3>& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(Vec3)) == 0;
}

TEST(ImproveNodes, SameMovesOnOneThreadAndOnAll) {
  std::vector<char> movable;
  const Mesh start = jittered_grid(10, 0.3, movable);
  ImproveOptions opt;
  opt.target = 0.8;  // nearly every interior node is a candidate: neighbours wait for each other
  const NodeConstraint free = [](std::size_t, const Vec3& p) { return p; };

  Mesh one = start;
  ImproveStats s1;
  {
    tbb::global_control limit(tbb::global_control::max_allowed_parallelism, 1);
    s1 = improve_nodes(one, movable, free, opt);
  }
  EXPECT_GT(s1.moves, 100u);
  EXPECT_GT(s1.min_after, s1.min_before);
  EXPECT_FALSE(same_bits(one.nodes, start.nodes));
  for (int run = 0; run < 3; ++run) {
    Mesh all = start;
    std::vector<double> q;
    const ImproveStats s = improve_nodes(all, movable, free, opt, &q);
    EXPECT_TRUE(same_bits(all.nodes, one.nodes)) << "run " << run << " on all cores differs from one thread";
    EXPECT_EQ(s.moves, s1.moves);
    EXPECT_EQ(s.candidates, s1.candidates);
    // The scaled Jacobians handed back are those of the moved mesh.
    EXPECT_TRUE(q == element_min_scaled_jacobians(all));
  }
}

}  // namespace
