// `hexconform quality` and `hexconform check` seen from the command line: exit codes, the
// offending element ids in the text, the JSON, on meshes written by our writers.
#include <gtest/gtest.h>

#include <sys/wait.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "io/mesh_io.h"
#include "mesh/mesh.h"

namespace fs = std::filesystem;
using namespace hc;

namespace {

struct CliRun {
  int rc = -1;
  std::string out;  // stdout
  std::string err;  // stderr
};

// One folder per test: CTest runs the tests of this file in parallel.
fs::path tmp_dir() {
  const fs::path d = fs::path(HC_TEST_TMP) / "cli_quality_check" /
                     ::testing::UnitTest::GetInstance()->current_test_info()->name();
  fs::create_directories(d);
  return d;
}

std::string slurp(const fs::path& p) {
  std::ifstream f(p);
  std::stringstream s;
  s << f.rdbuf();
  return s.str();
}

CliRun run(const std::string& args) {
  const fs::path o = tmp_dir() / "stdout.txt", e = tmp_dir() / "stderr.txt";
  const std::string cmd = std::string("'") + HC_EXE + "' " + args + " > '" + o.string() + "' 2> '" + e.string() + "'";
  const int st = std::system(cmd.c_str());
  CliRun r;
  r.rc = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
  r.out = slurp(o);
  r.err = slurp(e);
  return r;
}

void add_box(Mesh& m, Vec3 lo, Vec3 hi) {
  const Vec3 p[8] = {{lo.x, lo.y, lo.z}, {hi.x, lo.y, lo.z}, {hi.x, hi.y, lo.z}, {lo.x, hi.y, lo.z},
                     {lo.x, lo.y, hi.z}, {hi.x, lo.y, hi.z}, {hi.x, hi.y, hi.z}, {lo.x, hi.y, hi.z}};
  std::vector<std::int32_t> ids;
  for (const Vec3& x : p) {
    std::int32_t id = -1;
    for (std::size_t i = 0; i < m.nodes.size(); ++i)
      if (m.nodes[i] == x) id = static_cast<std::int32_t>(i);
    if (id < 0) {
      m.nodes.push_back(x);
      id = static_cast<std::int32_t>(m.nodes.size() - 1);
    }
    ids.push_back(id);
  }
  m.block(ElemType::Hex8).add(ids);
}

std::string write(const std::string& name, const Mesh& m) {
  const fs::path p = tmp_dir() / name;
  write_mesh(p, m);
  return "'" + p.string() + "'";
}

Mesh two_hexes() {
  Mesh m;
  add_box(m, {0, 0, 0}, {1, 1, 1});
  add_box(m, {1, 0, 0}, {2, 1, 1});
  return m;
}

// A hex whose top face is half covered by one tet (the rest exposed): non-conformal.
Mesh hex_and_tet() {
  Mesh m;
  add_box(m, {0, 0, 0}, {1, 1, 1});
  m.nodes.push_back({0.5, 0.5, 2});
  m.block(ElemType::Tet4).add({4, 5, 6, 8});
  return m;
}

}  // namespace

TEST(CliQuality, TableAndJsonOnTwoHexes) {
  const std::string f = write("two_hexes.inp", two_hexes());
  const CliRun t = run("quality " + f);
  EXPECT_EQ(t.rc, 0) << t.err;
  EXPECT_NE(t.out.find("# node"), std::string::npos) << t.out;
  EXPECT_NE(t.out.find("two_hexes.inp"), std::string::npos) << t.out;
  const CliRun j = run("quality --json " + f);
  ASSERT_EQ(j.rc, 0) << j.err;
  const auto js = nlohmann::json::parse(j.out);
  EXPECT_EQ(js["nodes"], 12);
  EXPECT_EQ(js["families"]["hex"]["count"], 2);
  EXPECT_EQ(js["families"]["hex"]["min_scaled_jacobian"], 1.0);
  EXPECT_EQ(js["families"]["hex"]["volume_ratio"], 1.0);
  EXPECT_EQ(js["quad_warp_deg"]["max"], 0.0);
}

TEST(CliQuality, UnreadableInputIsExit2) {
  EXPECT_EQ(run("quality '" + (tmp_dir() / "does_not_exist.msh").string() + "'").rc, 2);
  const fs::path bad = tmp_dir() / "garbage.msh";
  std::ofstream(bad) << "this is not a mesh\n";
  const CliRun r = run("quality '" + bad.string() + "'");
  EXPECT_EQ(r.rc, 2);
  EXPECT_NE(r.err.find("garbage.msh"), std::string::npos) << r.err;
  const fs::path stl = fs::path(HC_SAMPLES) / "housing_t13.stl";
  EXPECT_EQ(run("quality '" + stl.string() + "'").rc, 2);
  EXPECT_EQ(run("quality").rc, 2);  // usage
}

TEST(CliCheck, ConformalMeshPasses) {
  const CliRun r = run("check " + write("two_hexes.msh", two_hexes()));
  EXPECT_EQ(r.rc, 0) << r.out << r.err;
  EXPECT_NE(r.out.find("PASSED"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("10 quads"), std::string::npos) << r.out;
}

TEST(CliCheck, NonConformalMeshFailsWithTheOffendingElement) {
  const std::string f = write("hex_and_tet.vtu", hex_and_tet());
  const CliRun r = run("check " + f);
  EXPECT_EQ(r.rc, 1) << r.out << r.err;
  EXPECT_NE(r.out.find("FAILED"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("[quad_touches_triangles] element 0"), std::string::npos) << r.out;
  const CliRun j = run("check --json " + f);
  EXPECT_EQ(j.rc, 1);
  const auto js = nlohmann::json::parse(j.out);
  EXPECT_EQ(js["passed"], false);
  EXPECT_EQ(js["counts"]["quad_touches_triangles"], 1);
  EXPECT_EQ(js["issues"][0]["element"], 0);
  EXPECT_EQ(js["issues"][0]["other_element"], 1);
}

TEST(CliCheck, PyramidFails) {
  Mesh m;
  m.nodes = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}, {0.5, 0.5, 1}};
  m.block(ElemType::Pyramid5).add({0, 1, 2, 3, 4});
  const CliRun r = run("check " + write("pyramid.vtu", m));
  EXPECT_EQ(r.rc, 1) << r.out << r.err;
  EXPECT_NE(r.out.find("[pyramid] element 0"), std::string::npos) << r.out;
}

TEST(CliCheck, InvertedTetFails) {
  Mesh m;
  m.nodes = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
  m.block(ElemType::Tet4).add({0, 2, 1, 3});
  const CliRun r = run("check " + write("inverted.mesh", m));
  EXPECT_EQ(r.rc, 1) << r.out << r.err;
  EXPECT_NE(r.out.find("[inverted] element 0"), std::string::npos) << r.out;
}

TEST(CliCheck, UnreadableInputAndBadOptionsAreExit2) {
  EXPECT_EQ(run("check '" + (tmp_dir() / "does_not_exist.inp").string() + "'").rc, 2);
  const fs::path bad = tmp_dir() / "garbage.vtu";
  std::ofstream(bad) << "<VTKFile";
  EXPECT_EQ(run("check '" + bad.string() + "'").rc, 2);
  const std::string f = write("two_hexes_opt.msh", two_hexes());
  EXPECT_EQ(run("check --tolerance -1 " + f).rc, 2);
  EXPECT_EQ(run("check --no-such-option " + f).rc, 2);
  EXPECT_EQ(run("check --tolerance 1e-3 --examples 3 " + f).rc, 0);
}
