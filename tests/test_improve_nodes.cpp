// improve_nodes runs its sweeps on every core with the moves of one thread in node order, so the
// result must not depend on the thread count: here a jittered hex grid is optimised on one
// thread and on all, and the node coordinates must agree bit for bit.
#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <cstring>
#include <random>

#include "mesh/mesh.h"
#include "mesher/improve_nodes.h"
#include "quality/mesh_quality.h"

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

// The grid with its cells from x = n/2 on cut into 6 tets each (around the main diagonal, so the
// tets match) and only their nodes jittered: the hexes are unit cubes (scaled Jacobian 1), the
// tets worse, and the nodes at x = n/2 shared by both. improve_nodes does not need a conformal
// mesh.
Mesh half_tets(int n, double jitter, std::vector<char>& movable) {
  Mesh g = jittered_grid(n, jitter, movable);
  Mesh m;
  m.nodes = g.nodes;
  for (std::size_t v = 0; v < m.nodes.size(); ++v) {
    const int i = static_cast<int>(v) % (n + 1), j = static_cast<int>(v) / (n + 1) % (n + 1),
              k = static_cast<int>(v) / ((n + 1) * (n + 1));
    if (i <= n / 2) m.nodes[v] = Vec3{double(i), double(j), double(k)};
  }
  const auto& hexes = g.blocks[0];
  static constexpr int kSix[6][4] = {{0, 1, 2, 6}, {0, 2, 3, 6}, {0, 3, 7, 6}, {0, 7, 4, 6}, {0, 4, 5, 6}, {0, 5, 1, 6}};
  for (std::size_t i = 0; i < hexes.size(); ++i) {
    const auto h = hexes.element(i);
    if (static_cast<int>(i) % n < n / 2) {
      m.block(ElemType::Hex8).add(h);
      continue;
    }
    for (const auto& t : kSix) m.block(ElemType::Tet4).add({h[t[0]], h[t[1]], h[t[2]], h[t[3]]});
  }
  return m;
}

double worst_of(const Mesh& m, ElemType t) { return measure_quality(m).family(family_of(t)).min_scaled_jacobian; }

TEST(ImproveNodes, KeepTypeMinimaLetsNoTypesWorstGetWorse) {
  std::vector<char> movable;
  const Mesh start = half_tets(8, 0.3, movable);
  ASSERT_GT(start.num_elements(ElemType::Hex8), 0u);
  ASSERT_GT(start.num_elements(ElemType::Tet4), 0u);
  const NodeConstraint free = [](std::size_t, const Vec3& p) { return p; };
  ImproveOptions opt;
  opt.target = 0.9;
  opt.keep_type_minima = true;
  Mesh kept = start;
  const ImproveStats s = improve_nodes(kept, movable, free, opt);
  EXPECT_GT(s.moves, 50u);
  EXPECT_GT(s.min_after, s.min_before);
  for (const ElemType t : {ElemType::Hex8, ElemType::Tet4}) EXPECT_GE(worst_of(kept, t), worst_of(start, t)) << to_string(t);
  // Without it the shared nodes move for the tets, and the cubes give way.
  opt.keep_type_minima = false;
  Mesh free_moves = start;
  improve_nodes(free_moves, movable, free, opt);
  EXPECT_LT(worst_of(free_moves, ElemType::Hex8), 1.0 - 1e-3);
  EXPECT_GT(worst_of(free_moves, ElemType::Tet4), worst_of(start, ElemType::Tet4));
}

}  // namespace
