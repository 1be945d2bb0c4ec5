// The catalogue of bad inputs, each through the CLI: exit 2, a message naming the file and what
// to do, no output written and a pre-existing output left byte-identical. Then valid but unusual
// inputs (inner cavity, tiny and huge scale, disjoint bodies) that must mesh and pass check, and
// determinism (same bytes across runs and thread counts).
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "io/mesh_io.h"
#include "mesh/geometry.h"
#include "mesh/mesh.h"

namespace fs = std::filesystem;

#include "cli_test_util.h"

namespace {

using Tri = std::array<std::array<double, 3>, 3>;

const fs::path& tmp_dir() {
  static const fs::path d = hc::test::scratch_dir("bad_inputs");
  return d;
}

using hc::test::slurp;

void spit(const fs::path& p, const std::string& s) { std::ofstream(p, std::ios::binary) << s; }

struct CliRun {
  int rc = -1;
  std::string err;
};

CliRun run_cli(const std::string& args, const std::string& tag) {
  const fs::path log = tmp_dir() / (tag + ".log");
  const std::string cmd = std::string("'") + HC_EXE + "' " + args + " > '" + log.string() + "' 2>&1";
  const int st = std::system(cmd.c_str());
  return {WIFEXITED(st) ? WEXITSTATUS(st) : -1, slurp(log)};
}

// An axis-aligned box [lo, hi]^3 as 12 outward triangles; inward = true flips them.
std::vector<Tri> box(std::array<double, 3> lo, std::array<double, 3> hi, bool inward = false) {
  std::array<std::array<double, 3>, 8> c;
  for (int i = 0; i < 8; ++i) c[i] = {(i & 1) ? hi[0] : lo[0], (i & 2) ? hi[1] : lo[1], (i & 4) ? hi[2] : lo[2]};
  // Quads with outward normals (corner bit order x=1, y=2, z=4).
  const int q[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4}, {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
  std::vector<Tri> t;
  for (const auto& f : q) {
    t.push_back({c[f[0]], c[f[1]], c[f[2]]});
    t.push_back({c[f[0]], c[f[2]], c[f[3]]});
  }
  if (inward)
    for (auto& x : t) std::swap(x[1], x[2]);
  return t;
}

std::vector<Tri> unit_cube(double s = 1) { return box({0, 0, 0}, {s, s, s}); }

std::string ascii_stl(const std::vector<Tri>& tris) {
  std::ostringstream o;
  o.precision(17);
  o << "solid test\n";
  for (const auto& t : tris) {
    o << " facet normal 0 0 0\n  outer loop\n";
    for (const auto& v : t) o << "   vertex " << v[0] << " " << v[1] << " " << v[2] << "\n";
    o << "  endloop\n endfacet\n";
  }
  o << "endsolid test\n";
  return o.str();
}

std::string binary_stl(const std::vector<Tri>& tris, std::uint32_t count_field) {
  std::string s(80, ' ');
  s.replace(0, 11, "binary test");
  s.append(reinterpret_cast<const char*>(&count_field), 4);
  for (const auto& t : tris) {
    float f[12] = {};
    for (int v = 0; v < 3; ++v)
      for (int k = 0; k < 3; ++k) f[3 + 3 * v + k] = static_cast<float>(t[v][k]);
    s.append(reinterpret_cast<const char*>(f), sizeof f);
    s.append(2, '\0');
  }
  return s;
}

std::vector<Tri> cat(std::vector<Tri> a, const std::vector<Tri>& b) {
  a.insert(a.end(), b.begin(), b.end());
  return a;
}

struct BadCase {
  std::string name, ext, content;
  std::string command;  // "mesh", "convert", "info", "check"; the input path and output are appended
  std::string extra;    // more options
  std::string what;     // the message must name the defect with these words
  std::string where;    // and point at it (a line, triangle, edge or element); empty: the file itself
};

// A hexahedron (Gmsh order) plus one tet, as a .msh 2.2 file; body lets a case break it.
std::string msh22(const std::string& nodes, const std::string& elements) {
  return "$MeshFormat\n2.2 0 8\n$EndMeshFormat\n$Nodes\n" + nodes + "$EndNodes\n$Elements\n" + elements +
         "$EndElements\n";
}
const std::string kHexNodes = "8\n1 0 0 0\n2 1 0 0\n3 1 1 0\n4 0 1 0\n5 0 0 1\n6 1 0 1\n7 1 1 1\n8 0 1 1\n";

std::vector<BadCase> bad_cases() {
  const double nan = std::numeric_limits<double>::quiet_NaN(), inf = std::numeric_limits<double>::infinity();
  std::vector<Tri> with_nan = unit_cube(), with_inf = unit_cube();
  with_nan[3][1] = {nan, 0.5, 0.5};
  with_inf[5][2] = {0.5, inf, 0.5};
  std::vector<Tri> open = unit_cube();
  open.pop_back();
  std::vector<Tri> nonmanifold = cat(unit_cube(), box({1, 0, 0}, {2, 1, 1}));  // shares a whole face
  std::vector<Tri> fin = unit_cube();
  fin.push_back({{{0, 0, 1}, {1, 0, 1}, {0.5, 0.5, 2}}});  // a fin on an edge: three triangles there
  std::vector<Tri> duplicate = unit_cube();
  duplicate.push_back(duplicate[0]);
  // A zero-area sliver as CAD exports leave them: the bottom triangle (0,0,0) (1,1,0) (1,0,0) is
  // split at (0.5,0,0) on its edge, and the sliver (0,0,0) (0.5,0,0) (1,0,0) closes the surface.
  std::vector<Tri> degenerate;
  const std::array<double, 3> o{0, 0, 0}, x{1, 0, 0}, xy{1, 1, 0}, m{0.5, 0, 0};
  for (const auto& t : unit_cube())
    if (t != Tri{o, xy, x}) degenerate.push_back(t);
  degenerate.push_back({o, xy, m});
  degenerate.push_back({m, xy, x});
  degenerate.push_back({o, m, x});
  // One corner of the cube pushed down through the bottom face: the surface crosses itself.
  std::vector<Tri> selfx = unit_cube();
  for (auto& t : selfx)
    for (auto& v : t)
      if (v[0] == 1 && v[1] == 1 && v[2] == 1) v = {0.5, 0.5, -0.3};
  const auto cube = unit_cube();
  std::string garbage = ascii_stl(cube);
  garbage.insert(garbage.find("  outer loop", 200), "  this is not an STL line 1 2 3\n");
  const std::string bin = binary_stl(cube, 12);
  const auto overlapping = cat(unit_cube(), box({0.5, 0.5, 0.5}, {1.5, 1.5, 1.5}));

  std::vector<BadCase> v = {
      {"empty", ".stl", "", "mesh", "", "empty file", ""},
      {"truncated_binary", ".stl", bin.substr(0, bin.size() - 30), "mesh", "", "truncated", "announces 12 triangles"},
      {"count_disagrees", ".stl", binary_stl(cube, 40), "mesh", "", "truncated", "announces 40 triangles"},
      {"ascii_garbage", ".stl", garbage, "mesh", "", "expected 'outer', found 'this'", "input.stl:17:"},
      {"nan", ".stl", ascii_stl(with_nan), "mesh", "", "not finite", "input.stl:26:"},
      {"infinite", ".stl", ascii_stl(with_inf), "mesh", "", "not finite", "input.stl:41:"},
      {"degenerate", ".stl", ascii_stl(degenerate), "mesh", "", "degenerate (zero-area) triangles", "triangle 13"},
      {"degenerate_repair", ".stl", ascii_stl(degenerate), "mesh", "--repair", "degenerate (zero-area) triangles",
       "triangle 13"},
      {"duplicate_triangle", ".stl", ascii_stl(duplicate), "mesh", "", "duplicate triangles", "triangle 12"},
      {"open_surface", ".stl", ascii_stl(open), "mesh", "", "not closed", "edge 3-5"},
      {"nonmanifold_face", ".stl", ascii_stl(nonmanifold), "mesh", "", "duplicate triangles", "triangle 21"},
      {"nonmanifold_edge", ".stl", ascii_stl(fin), "mesh", "", "not manifold", "edge 4-5"},
      {"self_intersection", ".stl", ascii_stl(selfx), "mesh", "", "intersects itself", "intersects triangle"},
      {"inverted", ".stl", ascii_stl(box({0, 0, 0}, {1, 1, 1}, true)), "mesh", "", "normals pointing inward",
       "triangle 0"},
      // Two solids that interpenetrate. Without --repair the second is taken for a void (a
      // defect, reported as an orientation problem); with --repair the crossing faces are named.
      {"overlapping_bodies", ".stl", ascii_stl(overlapping), "mesh", "", "", "triangle 12"},
      {"overlapping_bodies_repair", ".stl", ascii_stl(overlapping), "mesh", "--repair", "intersects itself",
       "intersects triangle"},
      // The same parse errors through info, which otherwise reports surface defects with exit 0.
      {"info_empty", ".stl", "", "info", "", "empty file", ""},
      {"info_truncated", ".stl", bin.substr(0, 100), "info", "", "truncated", "announces 12 triangles"},
      {"info_nan", ".stl", ascii_stl(with_nan), "info", "", "not finite", "input.stl:26:"},
      // Volume inputs.
      {"unknown_element_type", ".msh", msh22(kHexNodes, "1\n1 99 2 1 1 1 2 3 4 5 6 7 8\n"), "convert", "",
       "element type 99 is not supported", "input.msh:17:"},
      {"missing_node", ".msh", msh22(kHexNodes, "1\n1 5 2 1 1 1 2 3 4 5 6 7 42\n"), "convert", "",
       "names node 42, which is not in $Nodes", "input.msh:17:"},
      {"duplicate_node_id", ".msh",
       msh22("9\n1 0 0 0\n2 1 0 0\n3 1 1 0\n4 0 1 0\n5 0 0 1\n6 1 0 1\n7 1 1 1\n8 0 1 1\n8 5 5 5\n",
             "1\n1 5 2 1 1 1 2 3 4 5 6 7 8\n"),
       "convert", "", "node tag 8 appears twice", "input.msh:14:"},
      {"duplicate_element_id", ".msh", msh22(kHexNodes, "2\n1 4 2 1 1 1 2 3 5\n1 4 2 1 1 2 3 4 8\n"), "convert", "",
       "element tag 1 appears twice", "input.msh:20:"},
      // An inside-out element is legalised (re-oriented) by default; refused when legalisation is off.
      {"inverted_hex", ".msh", msh22(kHexNodes, "1\n1 5 2 1 1 5 6 7 8 1 2 3 4\n"), "convert", "--no-legalise",
       "inverted element", "element 0"},
      {"inverted_hex_check", ".msh", msh22(kHexNodes, "1\n1 5 2 1 1 5 6 7 8 1 2 3 4\n"), "check", "", "inverted",
       "element 0"},
      // A prism's quad face glued to two tet triangles (rule of section 4), refused as asked.
      {"quad_touching_triangles", ".msh",
       msh22("7\n1 0 0 0\n2 1 0 0\n3 0 1 0\n4 0 0 1\n5 1 0 1\n6 0 1 1\n7 0.5 -1 0.5\n",
             "3\n1 6 2 1 1 1 2 3 4 5 6\n2 4 2 1 1 1 7 2 5\n3 4 2 1 1 1 7 5 4\n"),
       "convert", "--no-legalise", "prism quad not conformal", "element 0"},
      // The same contact with the quad folded along the diagonal the tets impose, so deeply that
      // splitting the prism into tets around its centroid would invert one: not legalisable.
      {"quad_touching_triangles_unlegalisable", ".msh",
       msh22("7\n1 0 0.6 0\n2 1 0 0\n3 0 1 0\n4 0 0 1\n5 1 0.6 1\n6 0 1 1\n7 0.5 -1 0.5\n",
             "3\n1 6 2 1 1 1 2 3 4 5 6\n2 4 2 1 1 1 7 2 5\n3 4 2 1 1 1 7 5 4\n"),
       "convert", "", "prism quad not conformal", "element 0"},
      {"volume_empty", ".inp", "", "convert", "", "empty file", ""},
      {"volume_garbage", ".vtu", "<VTKFile type=\"UnstructuredGrid\"><Piece NumberOfPoints=\"-3\"", "convert", "",
       "truncated", "input.vtu:1:"},
  };
  return v;
}

class BadInput : public ::testing::TestWithParam<BadCase> {};

TEST_P(BadInput, RefusedWithExit2AndOutputUntouched) {
  const BadCase& c = GetParam();
  const fs::path dir = tmp_dir() / c.name;
  fs::remove_all(dir);
  fs::create_directories(dir);
  const fs::path in = dir / ("input" + c.ext);
  spit(in, c.content);
  const fs::path out = dir / "out.inp";
  const std::string old = "** an earlier result that must survive\n";
  spit(out, old);
  std::string args = c.command + " '" + in.string() + "'";
  if (c.command == "mesh") args += " --size 0.25 -q -o '" + out.string() + "'";
  if (c.command == "convert") args += " -q -o '" + out.string() + "'";
  if (!c.extra.empty()) args += " " + c.extra;
  const CliRun r = run_cli(args, c.name);
  EXPECT_EQ(r.rc, c.command == "check" ? 1 : 2) << r.err;
  // The message names the file and says what to do (the hint is the parenthesised tail).
  EXPECT_NE(r.err.find("input" + c.ext), std::string::npos) << r.err;
  // check reports a failing mesh (exit 1) as a verdict, the others as an error message.
  EXPECT_NE(r.err.find(c.command == "check" ? "FAILED" : "error"), std::string::npos) << r.err;
  EXPECT_LT(r.err.size(), 4000u) << "a message, not a dump:\n" << r.err;
  EXPECT_NE(r.err.find(c.what), std::string::npos) << "the message should say \"" << c.what << "\":\n" << r.err;
  EXPECT_NE(r.err.find(c.where), std::string::npos) << "the message should point at \"" << c.where << "\":\n" << r.err;
  // What to do: an error line ends with its parenthesised hint.
  if (c.command != "check") {
    std::string line = r.err.substr(r.err.find("error"));
    line = line.substr(0, line.find('\n'));
    EXPECT_EQ(line.back(), ')') << "no hint on what to do:\n" << r.err;
  }
  EXPECT_EQ(slurp(out), old);
  for (const auto& e : fs::directory_iterator(dir))
    EXPECT_EQ(e.path().filename().string().find(".tmp"), std::string::npos) << "left behind: " << e.path();
}

INSTANTIATE_TEST_SUITE_P(Catalogue, BadInput, ::testing::ValuesIn(bad_cases()),
                         [](const auto& info) { return info.param.name; });

// Valid but unusual: each meshes (exit 0) and the output passes check.
struct GoodCase {
  std::string name;
  std::vector<Tri> tris;
  double size;
  double volume;  // of the solid the surface bounds
};

// Volume, bounding box and node count of a mesh file, read back as the user's solver would.
struct MeshFacts {
  double volume = 0;
  hc::BoundingBox box;
  std::size_t elements = 0;
};
MeshFacts mesh_facts(const fs::path& p) {
  const hc::Mesh m = hc::read_mesh(p);
  MeshFacts f;
  hc::for_each_element(m, [&](hc::ElemRef, std::span<const std::int32_t> n, hc::ElemType t) {
    f.volume += hc::element_volume(t, n, m.nodes);
  });
  f.box = hc::bounding_box(m.nodes);
  f.elements = m.num_elements();
  return f;
}

hc::BoundingBox tri_box(const std::vector<Tri>& tris) {
  std::vector<hc::Vec3> pts;
  for (const auto& t : tris)
    for (const auto& v : t) pts.push_back({v[0], v[1], v[2]});
  return hc::bounding_box(pts);
}

class UnusualInput : public ::testing::TestWithParam<GoodCase> {};

std::vector<Tri> scaled(std::vector<Tri> t, double s) {
  for (auto& x : t)
    for (auto& v : x)
      for (auto& c : v) c *= s;
  return t;
}

TEST_P(UnusualInput, MeshesAndPassesCheck) {
  const GoodCase& c = GetParam();
  const fs::path dir = tmp_dir() / c.name;
  fs::remove_all(dir);
  fs::create_directories(dir);
  const fs::path in = dir / "input.stl", out = dir / "out.inp";
  spit(in, binary_stl(c.tris, static_cast<std::uint32_t>(c.tris.size())));
  std::ostringstream sz;
  sz.precision(17);
  sz << c.size;
  CliRun r = run_cli("mesh '" + in.string() + "' -q --size " + sz.str() + " -o '" + out.string() + "'", c.name);
  ASSERT_EQ(r.rc, 0) << r.err;
  r = run_cli("check '" + out.string() + "'", c.name + "_check");
  EXPECT_EQ(r.rc, 0) << r.err;
  // Correct, not just valid: the solid's volume (a cavity stays empty, bodies are all there) in
  // the input's own units and place (no silent rescaling), with the elements the size asks for.
  const MeshFacts f = mesh_facts(out);
  EXPECT_NEAR(f.volume, c.volume, 1e-6 * c.volume) << c.name;
  const hc::BoundingBox in_box = tri_box(c.tris);
  EXPECT_NEAR(hc::norm(f.box.min - in_box.min), 0, 1e-6 * in_box.diagonal()) << c.name;
  EXPECT_NEAR(hc::norm(f.box.max - in_box.max), 0, 1e-6 * in_box.diagonal()) << c.name;
  const double cells = c.volume / (c.size * c.size * c.size);
  EXPECT_GT(f.elements, cells) << "far too coarse for --size " << c.size;
  EXPECT_LT(f.elements, 100 * cells) << "far too fine for --size " << c.size;
}

INSTANTIATE_TEST_SUITE_P(
    Catalogue, UnusualInput,
    ::testing::Values(
        GoodCase{"cavity", cat(box({0, 0, 0}, {3, 3, 3}), box({1, 1, 1}, {2, 2, 2}, true)), 0.4, 26},
        GoodCase{"micro_scale", scaled(box({0, 0, 0}, {2, 1, 1}), 1e-6), 0.25e-6, 2e-18},
        GoodCase{"mega_scale", scaled(box({0, 0, 0}, {2, 1, 1}), 1e6), 0.25e6, 2e18},
        GoodCase{"disjoint_bodies", cat(box({0, 0, 0}, {1, 1, 1}), box({3, 0, 0}, {4, 1.5, 1})), 0.25, 2.5}),
    [](const auto& info) { return info.param.name; });

}  // namespace

namespace {

// A unit box with every face cut into an n x n grid of quads, 2 triangles each (12 n^2 triangles).
std::vector<Tri> fine_box(int n) {
  std::vector<Tri> t;
  t.reserve(12u * n * n);
  for (int axis = 0; axis < 3; ++axis)
    for (int side = 0; side < 2; ++side)
      for (int i = 0; i < n; ++i)
        for (int j = 0; j < n; ++j) {
          auto p = [&](int a, int b) {
            std::array<double, 3> v{};
            v[axis] = side;
            v[(axis + 1) % 3] = double(a) / n;
            v[(axis + 2) % 3] = double(b) / n;
            return v;
          };
          // (axis+1, axis+2) is right-handed with axis: counter-clockwise seen from +axis.
          Tri a{p(i, j), p(i + 1, j), p(i + 1, j + 1)}, b{p(i, j), p(i + 1, j + 1), p(i, j + 1)};
          if (side == 0) {
            std::swap(a[1], a[2]);
            std::swap(b[1], b[2]);
          }
          t.push_back(a);
          t.push_back(b);
        }
  return t;
}

// Signed volume enclosed by a triangle soup (positive for outward normals).
double enclosed_volume(const std::vector<Tri>& tris) {
  double v = 0;
  for (const auto& t : tris) {
    const hc::Vec3 a{t[0][0], t[0][1], t[0][2]}, b{t[1][0], t[1][1], t[1][2]}, c{t[2][0], t[2][1], t[2][2]};
    v += hc::dot(a, hc::cross(b, c)) / 6;
  }
  return v;
}

double children_cpu_seconds() {
  rusage u{};
  getrusage(RUSAGE_CHILDREN, &u);
  return double(u.ru_utime.tv_sec + u.ru_stime.tv_sec) + 1e-6 * double(u.ru_utime.tv_usec + u.ru_stime.tv_usec);
}

// A scanned part of 2 million triangles (here a unit sphere, the 409 x 409 grid of each face of a
// cube projected onto it, as float coordinates in a 100 MB binary STL) meshed at the default size:
// accepted, valid, the sphere's volume, and in about a minute of CPU on this machine (about
// 55 s measured for the Release build: read 4 s, surface preparation 40 s, the rest 10 s).
TEST(BigInput, TwoMillionTriangleSphereAtDefaultSize) {
  const fs::path dir = tmp_dir() / "two_million";
  fs::remove_all(dir);
  fs::create_directories(dir);
  const fs::path in = dir / "sphere.stl", out = dir / "out.inp";
  double volume = 0;
  {
    auto tris = fine_box(409);
    for (auto& t : tris)
      for (auto& v : t) {
        const double l = std::sqrt((v[0] - 0.5) * (v[0] - 0.5) + (v[1] - 0.5) * (v[1] - 0.5) + (v[2] - 0.5) * (v[2] - 0.5));
        for (auto& c : v) c = (c - 0.5) / l;
      }
    ASSERT_GE(tris.size(), 2000000u);
    volume = enclosed_volume(tris);
    spit(in, binary_stl(tris, static_cast<std::uint32_t>(tris.size())));
  }
  EXPECT_NEAR(volume, 4 * M_PI / 3, 1e-4);
  const double cpu0 = children_cpu_seconds();
  CliRun r = run_cli("mesh '" + in.string() + "' -q -o '" + out.string() + "'", "two_million");
  const double cpu = children_cpu_seconds() - cpu0;
  fs::remove(in);
  ASSERT_EQ(r.rc, 0) << r.err;
  std::printf("2M-triangle sphere meshed in %.1f s of CPU\n", cpu);
#if !defined(__SANITIZE_ADDRESS__)  // instrumented builds run several times slower
  EXPECT_LT(cpu, 120) << "a 2M-triangle input should mesh at the default size in about a minute";
#endif
  r = run_cli("check '" + out.string() + "'", "two_million_check");
  EXPECT_EQ(r.rc, 0) << r.err;
  const MeshFacts f = mesh_facts(out);
  EXPECT_NEAR(f.volume, volume, 0.01 * volume);
  EXPECT_GT(f.elements, 10000u);
}

}  // namespace
