// Our pipeline against its peers, in one run, on the same models at a similar final node count:
//   hexconform mesh             (this project: tets -> recombination -> conformal conversion)
//   gmsh -3, SubdivisionAlgorithm 2 (Gmsh's conformal pyramid-free route: every tet into 4 hexes)
//   tetgen -pq1.4a<V>           (plain quality tets)
// Each tool runs as a child process; wall time, CPU time (user + system, all threads) and peak
// memory (ru_maxrss) come from wait4(). Prints per-stage times, peak memory, element counts,
// minimum scaled Jacobian and time ratios.
//   build/bench_pipeline [--exe build/hexconform] [--size H] [STL ...]   (default: two samples)
// Not a Google Benchmark: each figure is one run of a whole mesher.
#include <fcntl.h>
#include <spawn.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <fmt/format.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

#include "io/mesh_io.h"
#include "quality/mesh_quality.h"

namespace fs = std::filesystem;

extern char** environ;

namespace {

struct ChildRun {
  int rc = -1;
  double seconds = 0, cpu_seconds = 0;
  double peak_mb = 0;
  std::string log;
};

// Runs argv with stdout+stderr into a log file; returns its exit code, wall time, peak RSS.
ChildRun run(const std::vector<std::string>& argv, const fs::path& log) {
  std::vector<char*> args;
  for (const auto& a : argv) args.push_back(const_cast<char*>(a.c_str()));
  args.push_back(nullptr);
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_addopen(&fa, 1, log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_adddup2(&fa, 1, 2);
  ChildRun r;
  const auto t0 = std::chrono::steady_clock::now();
  pid_t pid = 0;
  if (posix_spawnp(&pid, args[0], &fa, nullptr, args.data(), environ) != 0) {
    posix_spawn_file_actions_destroy(&fa);
    r.log = "cannot start " + argv[0];
    return r;
  }
  int status = 0;
  rusage ru{};
  wait4(pid, &status, 0, &ru);
  posix_spawn_file_actions_destroy(&fa);
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  r.rc = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.peak_mb = static_cast<double>(ru.ru_maxrss) / 1024.0;
  const auto secs = [](const timeval& t) { return static_cast<double>(t.tv_sec) + 1e-6 * static_cast<double>(t.tv_usec); };
  r.cpu_seconds = secs(ru.ru_utime) + secs(ru.ru_stime);
  std::ifstream f(log);
  std::stringstream ss;
  ss << f.rdbuf();
  r.log = ss.str();
  return r;
}

struct Result {
  std::string tool;
  bool ok = false;
  std::string note;
  double seconds = 0, cpu_seconds = 0, peak_mb = 0;
  std::vector<std::pair<std::string, double>> stages;
  std::size_t nodes = 0, hexes = 0, prisms = 0, tets = 0, pyramids = 0;
  double min_sj = 0;
};

void measure(const fs::path& mesh, Result& r) {
  const hc::Mesh m = hc::read_mesh(mesh);
  const hc::QualityReport q = hc::measure_quality(m);
  r.nodes = m.nodes.size();
  r.hexes = m.num_elements(hc::ElemType::Hex8);
  r.prisms = m.num_elements(hc::ElemType::Prism6);
  r.tets = m.num_elements(hc::ElemType::Tet4);
  r.pyramids = m.num_elements(hc::ElemType::Pyramid5);
  r.min_sj = 1;
  for (const auto& f : q.families)
    if (f.count) r.min_sj = std::min(r.min_sj, f.min_scaled_jacobian);
  r.ok = true;
}

Result ours(const std::string& exe, const fs::path& stl, double size, const fs::path& dir) {
  Result r;
  r.tool = "hexconform";
  const fs::path out = dir / "hexconform.msh", rep = dir / "hexconform.json";
  std::vector<std::string> argv{exe, "mesh", stl.string(), "-o", out.string(), "--report", rep.string(), "--quiet"};
  if (size > 0) argv.insert(argv.end(), {"--size", fmt::format("{:g}", size)});
  const ChildRun c = run(argv, dir / "hexconform.log");
  r.seconds = c.seconds, r.cpu_seconds = c.cpu_seconds, r.peak_mb = c.peak_mb;
  if (c.rc != 0) {
    r.note = fmt::format("exit {}: {}", c.rc, c.log.substr(0, 300));
    return r;
  }
  std::ifstream f(rep);
  const auto j = nlohmann::json::parse(f);
  for (const auto& s : j["stages"]) r.stages.push_back({s["name"].get<std::string>(), s["seconds"].get<double>()});
  measure(out, r);
  return r;
}

// Gmsh's per-step wall times from its log.
void gmsh_stages(const std::string& log, Result& r) {
  const std::regex re(R"(Done (meshing 1D|meshing 2D|meshing 3D|optimizing mesh|refining mesh)[^\(]*\(Wall ([0-9.eE+-]+)s)");
  for (std::sregex_iterator it(log.begin(), log.end(), re), end; it != end; ++it)
    r.stages.push_back({(*it)[1].str(), std::stod((*it)[2].str())});
}

Result gmsh(const fs::path& stl, double clmax, const fs::path& dir) {
  Result r;
  r.tool = "gmsh subdivision";
  const fs::path geo = dir / "gmsh.geo", out = dir / "gmsh.msh";
  {
    std::ofstream g(geo);
    // CreateTopology alone keeps the STL triangles as the surface mesh: Gmsh 4.8.4 then fails
    // boundary recovery on the CAD-like samples (pillow_block_prt2), and the size could not
    // follow ours. Classifying the STL into patches lets Gmsh remesh the surface at -clmax.
    g << "Merge \"" << fs::absolute(stl).string()
      << "\";\nClassifySurfaces{40*Pi/180, 1, 1, Pi};\nCreateGeometry;\nSurface Loop(1) = Surface{:};\nVolume(1) = {1};\n";
  }
  const ChildRun c = run({"gmsh", "-3", geo.string(), "-setnumber", "Mesh.SubdivisionAlgorithm", "2", "-clmax",
                          fmt::format("{:g}", clmax), "-format", "msh41", "-o", out.string()},
                         dir / "gmsh.log");
  r.seconds = c.seconds, r.cpu_seconds = c.cpu_seconds, r.peak_mb = c.peak_mb;
  if (c.rc != 0 || c.log.find("Error") != std::string::npos || !fs::exists(out)) {
    r.note = "gmsh failed: " + c.log.substr(c.log.find("Error") == std::string::npos ? 0 : c.log.find("Error"), 300);
    return r;
  }
  gmsh_stages(c.log, r);
  r.note = fmt::format("-clmax {:g}", clmax);
  measure(out, r);
  return r;
}

Result tetgen(const fs::path& stl, double max_volume, const fs::path& dir) {
  Result r;
  r.tool = "tetgen";
  const fs::path copy = dir / "tetgen.stl";
  hc::write_stl(copy, hc::read_stl(stl), true);  // TetGen 1.5 reads ASCII STL only
  const ChildRun c = run({"tetgen", fmt::format("-pq1.4a{:g}", max_volume), "-gQ", copy.string()}, dir / "tetgen.log");
  r.seconds = c.seconds, r.cpu_seconds = c.cpu_seconds, r.peak_mb = c.peak_mb;
  const fs::path out = dir / "tetgen.1.mesh";
  if (c.rc != 0 || !fs::exists(out)) {
    r.note = fmt::format("tetgen failed (exit {})", c.rc);
    return r;
  }
  r.note = fmt::format("-a{:g}", max_volume);
  r.stages.push_back({"tetrahedralize", c.seconds});
  measure(out, r);
  return r;
}

void print(const std::vector<Result>& rs) {
  fmt::print("  {:<18} {:>9} {:>9} {:>9} {:>9} {:>8} {:>8} {:>8} {:>5} {:>8}  {}\n", "tool", "time s", "CPU s",
             "peak MB", "nodes", "hexes", "prisms", "tets", "pyr", "min SJ", "notes");
  for (const auto& r : rs) {
    if (!r.ok) {
      fmt::print("  {:<18} {:>9.2f} {:>9.2f} {:>9.0f}  FAILED: {}\n", r.tool, r.seconds, r.cpu_seconds, r.peak_mb, r.note);
      continue;
    }
    fmt::print("  {:<18} {:>9.2f} {:>9.2f} {:>9.0f} {:>9} {:>8} {:>8} {:>8} {:>5} {:>8.3f}  {}\n", r.tool, r.seconds,
               r.cpu_seconds, r.peak_mb, r.nodes, r.hexes, r.prisms, r.tets, r.pyramids, r.min_sj, r.note);
    std::string st;
    for (const auto& [n, s] : r.stages) st += fmt::format("{} {:.2f}s; ", n, s);
    if (!st.empty()) fmt::print("  {:<18} stages: {}\n", "", st);
  }
  if (rs.size() >= 3 && rs[0].ok) {
    for (std::size_t i = 1; i < rs.size(); ++i)
      if (rs[i].ok && rs[i].seconds > 0)
        fmt::print("  time ratio hexconform / {}: {:.2f}, CPU time ratio {:.2f} (node ratio {:.2f})\n", rs[i].tool,
                   rs[0].seconds / rs[i].seconds, rs[0].cpu_seconds / std::max(rs[i].cpu_seconds, 1e-9),
                   static_cast<double>(rs[0].nodes) / static_cast<double>(std::max<std::size_t>(rs[i].nodes, 1)));
  }
}

}  // namespace

int main(int argc, char** argv) {
  std::string exe = (fs::path(argv[0]).parent_path() / "hexconform").string();
  double size = 0;
  int runs = 3;
  std::vector<fs::path> stls;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--exe" && i + 1 < argc) exe = argv[++i];
    else if (a == "--size" && i + 1 < argc) size = std::stod(argv[++i]);
    else if (a == "--runs" && i + 1 < argc) runs = std::max(1, std::stoi(argv[++i]));
    else if (a == "-h" || a == "--help") {
      std::cout << "usage: bench_pipeline [--exe hexconform] [--size H] [--runs N (default 3)] [STL ...]\n"
                   "hexconform and Gmsh run N times each, alternating; the fastest run of each is shown\n";
      return 0;
    } else stls.emplace_back(a);
  }
  if (stls.empty()) {
    const fs::path samples = fs::path(argv[0]).parent_path() / ".." / "samples";
    stls = {samples / "pillow_block_prt2.stl", samples / "coupling.stl"};
  }
  for (const auto& stl : stls) {
    // Per process: benches run side by side must not share their files.
    const fs::path dir = fs::temp_directory_path() / fmt::format("bench_pipeline_{}_{}", stl.stem().string(), getpid());
    fs::create_directories(dir);
    fmt::print("== {} (hexconform and Gmsh: fastest of {} runs)\n", stl.string(), runs);
    std::vector<Result> rs;
    rs.push_back(ours(exe, stl, size, dir));
    if (!rs[0].ok) {
      print(rs);
      fs::remove_all(dir);
      continue;
    }
    const auto target = static_cast<double>(rs[0].nodes);
    double vol = 0, H = size;
    {
      std::ifstream f(dir / "hexconform.json");
      const auto j = nlohmann::json::parse(f);
      vol = j["volume"]["surface"].get<double>();
      if (H == 0) H = j["size"].get<double>();
    }
    // Gmsh: a tet mesh of V nodes becomes about 26 V nodes once every tet is split into 4 hexes,
    // so start at 3H and correct the size from the node count (its surface nodes do not follow
    // the cube root law, so one correction can leave it 30% off) until within 5%.
    double cl = 3 * H;
    Result g = gmsh(stl, cl, dir);
    for (int k = 0; k < 4 && g.ok && g.nodes > 0 && std::abs(static_cast<double>(g.nodes) / target - 1) > 0.05; ++k) {
      cl *= std::cbrt(static_cast<double>(g.nodes) / target);
      g = gmsh(stl, cl, dir);
    }
    // The fastest of `runs`, ours and Gmsh alternating, so that a burst of load on the machine
    // hits both alike rather than deciding the ratio.
    for (int k = 1; k < runs && g.ok; ++k) {
      if (Result o = ours(exe, stl, size, dir); o.ok && o.seconds < rs[0].seconds) rs[0] = o;
      if (Result g2 = gmsh(stl, cl, dir); g2.ok && g2.seconds < g.seconds) g = g2;
    }
    rs.push_back(g);
    // TetGen: about 5.5 tets per node; the bound is on the largest tet, about twice the mean.
    double a = 2 * vol / (5.5 * target);
    Result t = tetgen(stl, a, dir);
    if (t.ok && t.nodes > 0) {
      a *= static_cast<double>(t.nodes) / target;
      t = tetgen(stl, a, dir);
    }
    rs.push_back(t);
    print(rs);
    fs::remove_all(dir);
  }
  return 0;
}
