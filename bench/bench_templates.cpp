// Template instantiation speed: hexes per second, with and without the per-hex interior node
// optimisation, on randomly distorted hexes (corners moved up to 20% of the edge) of every class.
//   build/bench_templates [--benchmark_filter=...]
#include <benchmark/benchmark.h>

#include <cmath>
#include <random>
#include <vector>

#include "convert/hex_template.h"
#include "mesh/element_tables.h"

namespace {

struct Case {
  std::array<hc::Vec3, 8> corners;
  std::vector<hc::Vec3> overrides;  // diagonal midpoints on T faces, NaN elsewhere
};

std::vector<Case> cases_for(const hc::FacePatterns& p, int n) {
  constexpr int cr[8][3] = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}, {0, 0, 1}, {1, 0, 1}, {1, 1, 1}, {0, 1, 1}};
  std::mt19937 rng(42);
  std::uniform_real_distribution<double> u(-1, 1);
  std::vector<Case> out;
  for (int k = 0; k < n; ++k) {
    Case c;
    for (int i = 0; i < 8; ++i) {
      hc::Vec3 d;
      do d = {u(rng), u(rng), u(rng)};
      while (hc::norm(d) > 1);
      c.corners[static_cast<std::size_t>(i)] = hc::Vec3{double(cr[i][0]), double(cr[i][1]), double(cr[i][2])} + d * 0.2;
    }
    c.overrides.assign(6, hc::Vec3{NAN, NAN, NAN});
    for (int f = 0; f < 6; ++f)
      if (p[static_cast<std::size_t>(f)] == hc::FacePattern::Tri) {
        const auto& v = hc::tables::kHexFaces[static_cast<std::size_t>(f)].v;
        c.overrides[static_cast<std::size_t>(f)] = (c.corners[v[0]] + c.corners[v[2]]) * 0.5;
      }
    out.push_back(std::move(c));
  }
  return out;
}

void BM_PlaceTemplate(benchmark::State& state) {
  const int cls = static_cast<int>(state.range(0));
  const bool optimise = state.range(1) != 0;
  int rep = 0;
  while (hc::template_class(hc::assignment_patterns(rep)) != cls) ++rep;
  const hc::FacePatterns p = hc::assignment_patterns(rep);
  const hc::HexTemplate& t = hc::hex_template(p);
  const auto cases = cases_for(p, 256);
  hc::PlaceOptions opt;
  opt.optimise = optimise;
  std::size_t i = 0;
  double worst = 1;
  for (auto _ : state) {
    const Case& c = cases[i++ % cases.size()];
    hc::PlaceReport rep_out;
    auto x = hc::place_template(t, c.corners, c.overrides, opt, &rep_out);
    worst = std::min(worst, rep_out.min_sj);
    benchmark::DoNotOptimize(x.data());
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations()));
  state.SetLabel(hc::class_name(cls) + (optimise ? " optimised" : " mapped only"));
  state.counters["worst_min_sj"] = worst;
}

}  // namespace

BENCHMARK(BM_PlaceTemplate)->ArgsProduct({benchmark::CreateDenseRange(0, 9, 1), {0, 1}});

BENCHMARK_MAIN();
