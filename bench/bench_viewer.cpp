// What the viewer does on the CPU for a large mesh: the face table built once at opening, and the
// scene rebuilt each time the clip moves. A block of N^3 hexes (N = 100: one million elements).
#include <benchmark/benchmark.h>

#include <cstdlib>

#include "viewer/view_mesh.h"
#include "viewer/view_scene.h"

using namespace hc;

namespace {
Mesh hex_block(int n) {
  Mesh m;
  auto id = [&](int i, int j, int k) { return i + (n + 1) * (j + (n + 1) * k); };
  for (int k = 0; k <= n; ++k)
    for (int j = 0; j <= n; ++j)
      for (int i = 0; i <= n; ++i) m.nodes.push_back({double(i), double(j), double(k)});
  auto& b = m.block(ElemType::Hex8);
  b.conn.reserve(std::size_t(n) * n * n * 8);
  for (int k = 0; k < n; ++k)
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i)
        b.add({id(i, j, k), id(i + 1, j, k), id(i + 1, j + 1, k), id(i, j + 1, k), id(i, j, k + 1), id(i + 1, j, k + 1),
               id(i + 1, j + 1, k + 1), id(i, j + 1, k + 1)});
  return m;
}

// Opening: face table, per-element quality, bounding box.
void BM_OpenViewData(benchmark::State& st) {
  const Mesh m = hex_block(int(st.range(0)));
  for (auto _ : st) benchmark::DoNotOptimize(make_view_data(m));
  st.counters["elements"] = double(m.num_elements());
}
BENCHMARK(BM_OpenViewData)->Arg(50)->Arg(100)->Unit(benchmark::kMillisecond);

// One clip move: kept elements, visible faces, vertex arrays.
void BM_RebuildClippedScene(benchmark::State& st) {
  const Mesh m = hex_block(int(st.range(0)));
  const ViewData d = make_view_data(m);
  ElementFilter f;
  f.clip = ClipPlane{normalized(Vec3{1, 1, 0.5}), 0.5 * st.range(0)};
  std::size_t faces = 0;
  for (auto _ : st) faces = build_scene(d, f, ColourBy::Quality).faces;
  st.counters["elements"] = double(m.num_elements());
  st.counters["faces"] = double(faces);
}
BENCHMARK(BM_RebuildClippedScene)->Arg(50)->Arg(100)->Unit(benchmark::kMillisecond);

// A whole screenshot (open, scene, offscreen render at 2x, PNG-ready pixels) under an X server:
// DISPLAY=:N or xvfb-run -a build/bench_viewer --benchmark_filter=Screenshot.
void BM_Screenshot(benchmark::State& st) {
  if (!std::getenv("DISPLAY")) {
    st.SkipWithError("no DISPLAY: run under xvfb-run -a");
    return;
  }
  const Mesh m = hex_block(int(st.range(0)));
  ViewOptions o;
  o.clip = ClipAxis::X;
  o.colour = ColourBy::Quality;
  for (auto _ : st) benchmark::DoNotOptimize(render_image(m, o));
  st.counters["elements"] = double(m.num_elements());
}
BENCHMARK(BM_Screenshot)->Arg(100)->Unit(benchmark::kMillisecond)->Iterations(2);
}  // namespace

BENCHMARK_MAIN();
