// improve_nodes runs its sweeps on every core with the moves of one thread in node order, so the
// result must not depend on the thread count: here a jittered hex grid is optimised on one
// thread and on all, and the node coordinates must agree bit for bit. Then optimise_patches, the
// joint moves that take over where the single-node moves stop.
#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <cstring>
#include <limits>
#include <random>

#include "mesh/mesh.h"
#include "mesher/improve_nodes.h"
#include "mesher/optimise_patches.h"
#include "convert/hex_template.h"
#include "mesh/element_tables.h"
#include "mesh/geometry.h"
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

// optimise_patches: the H5 template (three T faces at a corner) in a sheared hex, its nodes
// inside the hex first optimised one at a time until nothing is left to gain that way (every
// node at the best place for the worst element around it alone). Moving the nodes of a poor
// element together still raises the minimum; the hex's own faces stay, nothing folds, and the
// reported minimum is the mesh's.
TEST(OptimisePatches, JointMovesRaiseWhatSingleNodeMovesCannot) {
  const HexTemplate& t = hex_template(assignment_patterns(25));  // T on z=0, x=1, y=1
  ASSERT_EQ(t.class_id, 5);
  std::array<Vec3, 8> c = {Vec3{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}, {0, 0, 1}, {1, 0, 1}, {1, 1, 1}, {0, 1, 1}};
  for (int k = 4; k < 8; ++k) c[static_cast<std::size_t>(k)].x += 0.5;
  c[6].y += 0.3;
  c[2].z -= 0.2;
  Mesh m;
  m.nodes = place_template(t, std::span<const Vec3, 8>(c));
  m.blocks = t.blocks;
  std::vector<char> movable(m.nodes.size());
  const auto inside = [](double x) { return x > 1e-9 && x < 1 - 1e-9; };
  for (std::size_t v = 0; v < m.nodes.size(); ++v)
    movable[v] = inside(t.ref_nodes[v].x) && inside(t.ref_nodes[v].y) && inside(t.ref_nodes[v].z);
  ImproveOptions io;
  io.target = 1.0;
  io.sweeps = 60;
  io.ascent_steps = 10;
  const NodeConstraint free = [](std::size_t, const Vec3& p) { return p; };
  improve_nodes(m, movable, free, io);
  const ImproveStats again = improve_nodes(m, movable, free, io);  // converged: nothing left to gain alone
  ASSERT_LT(again.min_after - again.min_before, 1e-4);
  const Mesh before = m;
  OptimisePatchOptions po;
  po.target = again.min_after + 0.1;
  po.rings = 0;
  const PatchStats ps = optimise_patches(m, movable, po);
  std::printf("H5 in a sheared hex: single-node optimum %.4f, joint moves %.4f (%zu patches, %zu improved)\n",
              ps.min_before, ps.min_after, ps.patches, ps.improved);
  EXPECT_DOUBLE_EQ(ps.min_before, again.min_after);
  EXPECT_DOUBLE_EQ(ps.min_after, std::min(worst_of(m, ElemType::Hex8), worst_of(m, ElemType::Prism6)));
  EXPECT_GT(ps.min_after, ps.min_before + 0.005);
  for (std::size_t v = 0; v < m.nodes.size(); ++v) {
    if (!movable[v]) {
      EXPECT_EQ(m.nodes[v], before.nodes[v]) << "node " << v << " on the hex's faces moved";
    }
  }
  for (const auto& b : m.blocks)
    for (std::size_t i = 0; i < b.size(); ++i) EXPECT_FALSE(folds_inside(b.type, b.element(i), m.nodes)) << i;
}

// The shortest of each element's edges after the moves, over what it was before (the lowest over
// the mesh): the scaled Jacobian does not see edge lengths, so only the bound keeps them.
double min_edge_shrink(const Mesh& before, const Mesh& after) {
  double r = std::numeric_limits<double>::infinity();
  for (const auto& b : after.blocks)
    for (std::size_t i = 0; i < b.size(); ++i) {
      const auto e = b.element(i);
      for (const auto& ed : element_table(b.type).edges) {
        const auto n0 = static_cast<std::size_t>(e[ed[0]]), n1 = static_cast<std::size_t>(e[ed[1]]);
        r = std::min(r, norm(after.nodes[n0] - after.nodes[n1]) / norm(before.nodes[n0] - before.nodes[n1]));
      }
    }
  return r;
}

TEST(ImproveNodes, NoEdgeShrinksBelowTheBound) {
  std::vector<char> movable;
  const Mesh start = half_tets(6, 0.45, movable);
  const NodeConstraint free = [](std::size_t, const Vec3& p) { return p; };
  ImproveOptions opt;
  opt.target = 0.9;
  opt.sweeps = 20;
  Mesh unbounded = start;
  improve_nodes(unbounded, movable, free, opt);
  opt.min_edge_ratio = 0.8;
  Mesh bounded = start;
  const ImproveStats s = improve_nodes(bounded, movable, free, opt);
  std::printf("shortest edge over its start: %.3f unbounded, %.3f with the bound 0.8\n",
              min_edge_shrink(start, unbounded), min_edge_shrink(start, bounded));
  EXPECT_LT(min_edge_shrink(start, unbounded), 0.8);
  EXPECT_GE(min_edge_shrink(start, bounded), 0.8 * (1 - 1e-12));
  EXPECT_GT(s.min_after, s.min_before);
}

// No element may end below the worst of its type: beside perfect cubes (1.0) the nodes they
// share with tets stay where the cubes need them, and the tets still rise. No edge gets shorter
// than half its length.
TEST(OptimisePatches, NoTypesWorstGetsWorseAndNoEdgeShrinksBelowHalf) {
  std::vector<char> movable;
  Mesh m = half_tets(6, 0.45, movable);
  const Mesh start = m;
  OptimisePatchOptions po;
  po.target = 0.6;
  const PatchStats ps = optimise_patches(m, movable, po);
  EXPECT_GT(ps.improved, 0u);
  EXPECT_DOUBLE_EQ(worst_of(m, ElemType::Hex8), 1.0);
  EXPECT_GT(worst_of(m, ElemType::Tet4), worst_of(start, ElemType::Tet4) + 0.01);
  EXPECT_GE(min_edge_shrink(start, m), 0.5 * (1 - 1e-12));
}

// A mesh without a movable node, or without a poor element, stays as it is.
TEST(OptimisePatches, NothingToDoChangesNothing) {
  std::vector<char> movable;
  Mesh m = jittered_grid(4, 0.3, movable);
  const Mesh start = m;
  std::vector<char> fixed(movable.size(), 0);
  EXPECT_EQ(optimise_patches(m, fixed).patches, 0u);
  OptimisePatchOptions po;
  po.target = 0.0;
  EXPECT_EQ(optimise_patches(m, movable, po).patches, 0u);
  EXPECT_TRUE(same_bits(m.nodes, start.nodes));
}

}  // namespace
