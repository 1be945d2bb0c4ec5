// Conversion throughput: output elements per second on one core and on all cores, for a pure hex
// block (H0 only) and a hex-dominant block with prisms, tets, pyramids and non-conformal faces;
// and the ratio of conversion time to TetGen's time to tetrahedralise the same model (its boundary
// surface, with a volume bound giving about as many tets as the conversion gives elements).
//   build/bench_convert [--benchmark_filter=...]
// Counters: out_elements_per_s (wall clock), out_elements_per_cpu_s (process CPU time: on a
// shared machine the one-core figure to read, since waiting for a core does not count), s_<stage>
// (wall seconds per stage; `verify` is the final check_mesh), min_sj_<type> of the output; the
// TetGen rows give convert_over_tetgen_cpu (one-core conversion with check_mesh over TetGen's CPU
// time) and convert_nocheck_over_tetgen_cpu (without the final check).
#include <benchmark/benchmark.h>

#include <ctime>
#include <thread>

#include <tetgen.h>

#include "../tests/random_hexdom.h"
#include "convert/convert_mesh.h"
#include "convert/convert_report.h"
#include "mesh/geometry.h"
#include "mesh/topology.h"

namespace {

const hc::Mesh& model(int which) {
  static const hc::Mesh hexes = [] {
    hc::gen::HexDomOptions o;
    o.nx = o.ny = o.nz = 40;
    o.jitter = 0.1;
    o.p_replace = 0;
    o.p_column = 0;
    return hc::gen::random_hexdom(o);
  }();
  static const hc::Mesh mixed = [] {
    hc::gen::HexDomOptions o;
    o.nx = o.ny = o.nz = 24;
    o.jitter = 0.1;
    o.p_replace = 0.15;
    o.p_column = 0.02;
    o.pyramids = true;
    o.seed = 5;
    return hc::gen::random_hexdom(o);
  }();
  return which == 0 ? hexes : mixed;
}

double g_convert_seconds[2][2] = {{0, 0}, {0, 0}};  // [model][with check_mesh]
std::size_t g_output_elements[2] = {0, 0};

void BM_Convert(benchmark::State& st) {
  const int which = static_cast<int>(st.range(0));
  const int threads = st.range(1) == 0 ? static_cast<int>(std::thread::hardware_concurrency()) : 1;
  const bool smooth = st.range(2) != 0;
  const bool verify = st.range(3) != 0;
  const hc::Mesh& m = model(which);
  hc::ConvertOptions opt;
  opt.threads = threads;
  opt.smooth = smooth;
  opt.verify = verify;
  std::size_t out = 0;
  double secs = 0;
  hc::ConvertReport rep;
  for (auto _ : st) {
    const std::clock_t t0 = std::clock();  // process CPU time: the ratio stays fair on a busy machine
    const hc::Mesh r = hc::convert_mesh(m, opt, &rep);
    secs = static_cast<double>(std::clock() - t0) / CLOCKS_PER_SEC;
    out = r.num_elements();
    benchmark::DoNotOptimize(r.nodes.data());
  }
  if (threads == 1 && !smooth) {
    g_convert_seconds[which][verify ? 1 : 0] = secs;
    g_output_elements[which] = out;
  }
  st.counters["in_elements"] = static_cast<double>(m.num_elements());
  st.counters["out_elements"] = static_cast<double>(out);
  st.counters["out_elements_per_s"] = benchmark::Counter(static_cast<double>(out), benchmark::Counter::kIsIterationInvariantRate);
  // The same per CPU second (process time over all threads): on a loaded machine the one-core
  // figure to read, since waiting for a core does not count.
  st.counters["out_elements_per_cpu_s"] = secs > 0 ? static_cast<double>(out) / secs : 0.0;
  st.counters["cpu_s"] = secs;
  st.counters["threads"] = threads;
  for (const auto& [name, s] : rep.seconds) st.counters["s_" + name] = s;
  if (smooth) {
    st.counters["smooth_candidates"] = static_cast<double>(rep.smooth_candidates);
    st.counters["smooth_moves"] = static_cast<double>(rep.smooth_moves);
  }
  st.counters["min_sj_tet"] = rep.output.min_sj[0];
  st.counters["min_sj_prism"] = rep.output.min_sj[2];
  st.counters["min_sj_hex"] = rep.output.min_sj[3];
  st.SetLabel(std::string(which == 0 ? "hex block" : "hex-dominant block") + (smooth ? ", smoothing" : ", no smoothing") +
              (verify ? ", check_mesh" : ", no check"));
}

// TetGen on the boundary of the same model, the box: the input's faces that lie on its bounding
// box (its other faces used once are non-conformal interior contacts), aiming at as many tets as
// the conversion's output.
void BM_TetGen(benchmark::State& st) {
  const int which = static_cast<int>(st.range(0));
  const hc::Mesh& m = model(which);
  const auto box = hc::bounding_box(m.nodes);
  std::vector<hc::ElementFace> faces;
  for (const auto& f : hc::boundary_faces(m)) {
    bool on_box = false;
    for (int a = 0; a < 3 && !on_box; ++a)
      for (double plane : {box.min[a], box.max[a]}) {
        bool all = true;
        for (int k = 0; k < f.size; ++k) all = all && m.nodes[static_cast<std::size_t>(f.nodes[k])][a] == plane;
        on_box = on_box || all;
      }
    if (on_box) faces.push_back(f);
  }
  double volume = hc::mesh_stats(m).total_volume();
  const std::size_t target = g_output_elements[which] ? g_output_elements[which] : m.num_elements() * 8;
  std::size_t tets = 0;
  double secs = 0;
  for (auto _ : st) {
    tetgenio in, out;
    in.firstnumber = 0;
    in.numberofpoints = static_cast<int>(m.nodes.size());
    in.pointlist = new REAL[m.nodes.size() * 3];
    for (std::size_t i = 0; i < m.nodes.size(); ++i) {
      in.pointlist[3 * i] = m.nodes[i].x;
      in.pointlist[3 * i + 1] = m.nodes[i].y;
      in.pointlist[3 * i + 2] = m.nodes[i].z;
    }
    std::vector<std::array<int, 3>> tris;
    for (const auto& f : faces) {
      tris.push_back({f.nodes[0], f.nodes[1], f.nodes[2]});
      if (f.size == 4) tris.push_back({f.nodes[0], f.nodes[2], f.nodes[3]});
    }
    in.numberoffacets = static_cast<int>(tris.size());
    in.facetlist = new tetgenio::facet[tris.size()];
    for (std::size_t i = 0; i < tris.size(); ++i) {
      tetgenio::facet& f = in.facetlist[i];
      f.numberofpolygons = 1;
      f.polygonlist = new tetgenio::polygon[1];
      f.numberofholes = 0;
      f.holelist = nullptr;
      f.polygonlist[0].numberofvertices = 3;
      f.polygonlist[0].vertexlist = new int[3]{tris[i][0], tris[i][1], tris[i][2]};
    }
    char sw[64];
    std::snprintf(sw, sizeof sw, "pq1.414a%.9gQ", volume / static_cast<double>(target) * 1.2);
    const std::clock_t t0 = std::clock();
    try {
      tetrahedralize(sw, &in, &out);
    } catch (int code) {
      st.SkipWithError(("TetGen failed with code " + std::to_string(code)).c_str());
      return;
    }
    secs = static_cast<double>(std::clock() - t0) / CLOCKS_PER_SEC;
    tets = static_cast<std::size_t>(out.numberoftetrahedra);
  }
  st.counters["tets"] = static_cast<double>(tets);
  st.counters["tets_per_s"] = benchmark::Counter(static_cast<double>(tets), benchmark::Counter::kIsIterationInvariantRate);
  // CPU seconds of the one-core conversion (with and without the final check_mesh) over TetGen's.
  if (g_convert_seconds[which][1] > 0) st.counters["convert_over_tetgen_cpu"] = g_convert_seconds[which][1] / secs;
  if (g_convert_seconds[which][0] > 0) st.counters["convert_nocheck_over_tetgen_cpu"] = g_convert_seconds[which][0] / secs;
  st.counters["tetgen_cpu_s"] = secs;
  st.SetLabel(which == 0 ? "hex block surface" : "hex-dominant block surface");
}

}  // namespace

// Args: model (0 hex block, 1 hex-dominant), threads (1 one core, 0 all), smoothing, check_mesh.
BENCHMARK(BM_Convert)->Args({0, 1, 0, 1})->Args({0, 1, 0, 0})->Args({0, 0, 0, 1})->Args({0, 0, 0, 0})
    ->Args({1, 1, 0, 1})->Args({1, 1, 0, 0})->Args({1, 0, 0, 1})->Args({1, 0, 0, 0})->Args({1, 1, 1, 1})
    ->Args({1, 0, 1, 1})
    ->Unit(benchmark::kMillisecond)->Iterations(1)->UseRealTime();
BENCHMARK(BM_TetGen)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond)->Iterations(1)->UseRealTime();
BENCHMARK_MAIN();
