// Write and read speed of every volume format on a 100^3 hex grid (1M hex8, 1.03M nodes), and of
// the STL reader on the largest sample. Run: build/bench_io [--benchmark_filter=...]
#include <benchmark/benchmark.h>

#include <filesystem>

#include "io/mesh_io.h"

namespace {

const hc::Mesh& grid() {
  static const hc::Mesh m = [] {
    hc::Mesh g;
    const int n = 100;
    for (int k = 0; k <= n; ++k)
      for (int j = 0; j <= n; ++j)
        for (int i = 0; i <= n; ++i) g.nodes.push_back({i * 0.0137, j * 0.0211, k * 0.0173});
    auto id = [&](int i, int j, int k) { return i + (n + 1) * (j + (n + 1) * k); };
    auto& b = g.block(hc::ElemType::Hex8);
    b.conn.reserve(8ull * n * n * n);
    b.region.reserve(1ull * n * n * n);
    for (int k = 0; k < n; ++k)
      for (int j = 0; j < n; ++j)
        for (int i = 0; i < n; ++i) {
          b.conn.insert(b.conn.end(), {id(i, j, k), id(i + 1, j, k), id(i + 1, j + 1, k), id(i, j + 1, k),
                                       id(i, j, k + 1), id(i + 1, j, k + 1), id(i + 1, j + 1, k + 1), id(i, j + 1, k + 1)});
          b.region.push_back(k < n / 2 ? 1 : 2);
        }
    return g;
  }();
  return m;
}

std::filesystem::path out(const char* ext) {
  return std::filesystem::temp_directory_path() / (std::string("hexconform_bench_io") + ext);
}

void BM_Write(benchmark::State& st, const char* ext) {
  const auto& m = grid();
  for (auto _ : st) hc::write_mesh(out(ext), m);
  st.counters["elements"] = static_cast<double>(m.num_elements());
  st.counters["MB"] = static_cast<double>(std::filesystem::file_size(out(ext))) / 1e6;
}

void BM_Read(benchmark::State& st, const char* ext) {
  hc::write_mesh(out(ext), grid());
  for (auto _ : st) benchmark::DoNotOptimize(hc::read_mesh(out(ext)));
  std::filesystem::remove(out(ext));
}

void BM_ReadStl(benchmark::State& st) {
  for (auto _ : st) {
    hc::SurfaceReport rep;
    benchmark::DoNotOptimize(hc::read_stl(std::filesystem::path(HC_BENCH_SAMPLES) / "femur.stl", &rep));
  }
}

}  // namespace

BENCHMARK_CAPTURE(BM_Write, msh, ".msh")->Unit(benchmark::kMillisecond)->Iterations(1);
BENCHMARK_CAPTURE(BM_Read, msh, ".msh")->Unit(benchmark::kMillisecond)->Iterations(1);
BENCHMARK_CAPTURE(BM_Write, vtu, ".vtu")->Unit(benchmark::kMillisecond)->Iterations(1);
BENCHMARK_CAPTURE(BM_Read, vtu, ".vtu")->Unit(benchmark::kMillisecond)->Iterations(1);
BENCHMARK_CAPTURE(BM_Write, vtk, ".vtk")->Unit(benchmark::kMillisecond)->Iterations(1);
BENCHMARK_CAPTURE(BM_Read, vtk, ".vtk")->Unit(benchmark::kMillisecond)->Iterations(1);
BENCHMARK_CAPTURE(BM_Write, inp, ".inp")->Unit(benchmark::kMillisecond)->Iterations(1);
BENCHMARK_CAPTURE(BM_Read, inp, ".inp")->Unit(benchmark::kMillisecond)->Iterations(1);
BENCHMARK_CAPTURE(BM_Write, mesh, ".mesh")->Unit(benchmark::kMillisecond)->Iterations(1);
BENCHMARK_CAPTURE(BM_Read, mesh, ".mesh")->Unit(benchmark::kMillisecond)->Iterations(1);
BENCHMARK(BM_ReadStl)->Unit(benchmark::kMillisecond);
BENCHMARK_MAIN();
