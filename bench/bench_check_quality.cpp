// check_mesh and measure_quality on perturbed structured hex grids of n^3 elements
// (n = 60, 100: 216k and 1M hexes). Run: build/bench_check_quality --benchmark_filter=.
#include <benchmark/benchmark.h>

#include <cmath>

#include "check/check_mesh.h"
#include "mesh/topology.h"
#include "quality/mesh_quality.h"

namespace {

hc::Mesh grid(int n) {
  hc::Mesh m;
  auto id = [&](int i, int j, int k) { return i + (n + 1) * (j + (n + 1) * k); };
  m.nodes.reserve(std::size_t(n + 1) * (n + 1) * (n + 1));
  for (int k = 0; k <= n; ++k)
    for (int j = 0; j <= n; ++j)
      for (int i = 0; i <= n; ++i) {
        const bool inner = i > 0 && j > 0 && k > 0 && i < n && j < n && k < n;
        const double w = inner ? 0.15 * std::sin(12.9898 * i + 78.233 * j + 37.719 * k) : 0.0;
        m.nodes.push_back({i + w, j - w, k + 0.5 * w});
      }
  auto& b = m.block(hc::ElemType::Hex8);
  b.conn.reserve(std::size_t(n) * n * n * 8);
  for (int k = 0; k < n; ++k)
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i)
        b.add({id(i, j, k), id(i + 1, j, k), id(i + 1, j + 1, k), id(i, j + 1, k), id(i, j, k + 1),
               id(i + 1, j, k + 1), id(i + 1, j + 1, k + 1), id(i, j + 1, k + 1)});
  return m;
}

const hc::Mesh& cached(int n) {
  static hc::Mesh m60 = grid(60), m100 = grid(100);
  return n == 60 ? m60 : m100;
}

void BM_Check(benchmark::State& st) {
  const hc::Mesh& m = cached(static_cast<int>(st.range(0)));
  for (auto _ : st) benchmark::DoNotOptimize(hc::check_mesh(m));
  st.counters["elements"] = static_cast<double>(m.num_elements());
}
void BM_GroupFaces(benchmark::State& st) {
  const hc::Mesh& m = cached(static_cast<int>(st.range(0)));
  for (auto _ : st) benchmark::DoNotOptimize(hc::group_faces(m));
}
void BM_Quality(benchmark::State& st) {
  const hc::Mesh& m = cached(static_cast<int>(st.range(0)));
  for (auto _ : st) benchmark::DoNotOptimize(hc::measure_quality(m));
}

}  // namespace

BENCHMARK(BM_Check)->Arg(60)->Arg(100)->Unit(benchmark::kMillisecond)->Iterations(1);
BENCHMARK(BM_GroupFaces)->Arg(60)->Arg(100)->Unit(benchmark::kMillisecond)->Iterations(1);
BENCHMARK(BM_Quality)->Arg(60)->Arg(100)->Unit(benchmark::kMillisecond)->Iterations(1);
BENCHMARK_MAIN();
