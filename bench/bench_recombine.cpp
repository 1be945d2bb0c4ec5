// Recombination speed on TetGen's tets of jittered lattices (jitter 0.12 of a cell), from about
// 7 thousand to 1 million tets. Counters: input tets and hex volume ratio.
#include <benchmark/benchmark.h>

#include "recombine.h"
#include "sample_tet_meshes.h"

static void BM_RecombineLattice(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  const hc::Mesh in = hc::jittered_lattice_tets(n, n, n, 0.12, 3);
  hc::RecombineReport rep;
  for (auto _ : state) {
    hc::Mesh out = hc::recombine(in, {}, &rep);
    benchmark::DoNotOptimize(out.blocks.data());
  }
  state.counters["tets"] = static_cast<double>(rep.input_tets);
  state.counters["hex_volume_ratio"] = rep.hex_volume_ratio;
}
BENCHMARK(BM_RecombineLattice)->Arg(10)->Arg(24)->Arg(52)->Unit(benchmark::kMillisecond)->Iterations(1);

BENCHMARK_MAIN();
