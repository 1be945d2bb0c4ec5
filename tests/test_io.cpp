// Readers and writers: round trips through every format on a mesh with every type and regions,
// orientation after each writer, the STL reader on the samples and on broken inputs.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>

#include <fmt/format.h>

#include "io/abaqus.h"
#include "io/mesh_io.h"
#include "io_test_mesh.h"
#include "mesh/geometry.h"
#include "util/error.h"

using namespace hc;
namespace fs = std::filesystem;

namespace {

fs::path tmp(const std::string& name) {
  fs::create_directories(HC_TEST_TMP);
  return fs::path(HC_TEST_TMP) / name;
}

void write_text(const fs::path& p, const std::string& s) {
  std::ofstream o(p, std::ios::binary);
  o << s;
}

std::string read_text(const fs::path& p) {
  std::ifstream i(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(i), std::istreambuf_iterator<char>()};
}

std::vector<ElemType> types_for(MeshFormat f) {
  std::vector<ElemType> v;
  for (auto t : iotest::all_types())
    if (format_supports(f, t)) v.push_back(t);
  return v;
}

void expect_same_mesh(const Mesh& a, const Mesh& b, const std::string& what) {
  ASSERT_EQ(a.nodes.size(), b.nodes.size()) << what;
  const double diag = bounding_box(a.nodes).diagonal();
  for (std::size_t i = 0; i < a.nodes.size(); ++i)
    ASSERT_LE(norm(a.nodes[i] - b.nodes[i]), 1e-12 * diag) << what << " node " << i;
  ASSERT_EQ(a.blocks.size(), b.blocks.size()) << what;
  for (std::size_t k = 0; k < a.blocks.size(); ++k) {
    EXPECT_EQ(a.blocks[k].type, b.blocks[k].type) << what;
    EXPECT_EQ(a.blocks[k].conn, b.blocks[k].conn) << what << " " << to_string(a.blocks[k].type);
    EXPECT_EQ(a.blocks[k].region, b.blocks[k].region) << what << " " << to_string(a.blocks[k].type);
  }
}

// Every element positive, every mid-edge node on its edge's midpoint.
void expect_well_formed(const Mesh& m, const std::string& what) {
  for_each_element(m, [&](ElemRef, std::span<const std::int32_t> e, ElemType t) {
    EXPECT_GT(element_volume(t, e, m.nodes), 0) << what << " " << to_string(t);
    EXPECT_GT(min_scaled_jacobian(t, e, m.nodes), 0.3) << what << " " << to_string(t);
    if (is_quadratic(t)) {
      const auto& edges = element_table(t).edges;
      const int c = corners_per_element(t);
      for (std::size_t k = 0; k < edges.size(); ++k) {
        const Vec3 mid = (m.nodes[e[edges[k][0]]] + m.nodes[e[edges[k][1]]]) * 0.5;
        EXPECT_LT(norm(m.nodes[e[c + k]] - mid), 1e-12) << what << " " << to_string(t) << " mid-edge node " << c + k;
      }
    }
  });
}

struct FormatCase {
  const char* ext;
  MeshFormat f;
};
const FormatCase kFormats[] = {{".msh", MeshFormat::Msh41},   {".vtu", MeshFormat::Vtu}, {".vtk", MeshFormat::VtkLegacy},
                               {".inp", MeshFormat::Abaqus}, {".mesh", MeshFormat::Medit}};

}  // namespace

TEST(MeshIo, TestMeshIsWellFormed) { expect_well_formed(iotest::every_type_mesh(iotest::all_types()), "reference"); }

TEST(MeshIo, EveryFormatRoundTripsWithRegions) {
  for (const auto& fc : kFormats) {
    const Mesh m = iotest::every_type_mesh(types_for(fc.f));
    const auto p = tmp(std::string("roundtrip") + fc.ext);
    write_mesh(p, m);
    const Mesh back = read_mesh(p);
    expect_same_mesh(m, back, fc.ext);
    expect_well_formed(back, fc.ext);
  }
}

TEST(MeshIo, EveryFormatRoundTripsWithoutRegions) {
  for (const auto& fc : kFormats) {
    const Mesh m = iotest::every_type_mesh(types_for(fc.f), false);
    ASSERT_FALSE(m.has_regions());
    const auto p = tmp(std::string("roundtrip_noreg") + fc.ext);
    write_mesh(p, m);
    expect_same_mesh(m, read_mesh(p), fc.ext);
  }
}

TEST(MeshIo, UnsupportedTypesAreRefusedWithoutOutput) {
  const Mesh m = iotest::every_type_mesh(iotest::all_types());
  for (const char* name : {"refused.inp", "refused.mesh"}) {
    const auto p = tmp(name);
    fs::remove(p);
    try {
      write_mesh(p, m);
      FAIL() << name;
    } catch (const Error& e) {
      EXPECT_EQ(e.kind(), ErrorKind::BadInput);
    }
    EXPECT_FALSE(fs::exists(p));
  }
}

TEST(MeshIo, GmshFileOrderOfQuadraticNodes) {
  // Gmsh lists tet10 mid-edge nodes as (0,1),(1,2),(2,0),(0,3),(2,3),(1,3): the last two swapped.
  Mesh m;
  iotest::add_reference_element(m, ElemType::Tet10, {}, -1);
  const auto p = tmp("tet10.msh");
  write_mesh(p, m);
  const std::string s = read_text(p);
  EXPECT_NE(s.find("\n1 1 2 3 4 5 6 7 8 10 9\n"), std::string::npos) << s;
}

TEST(MeshIo, AbaqusLinesAreShortAndContinued) {
  const Mesh m = iotest::every_type_mesh(types_for(MeshFormat::Abaqus));
  const auto p = tmp("lines.inp");
  write_mesh(p, m);
  std::ifstream in(p);
  std::string line, prev;
  bool in_hex20 = false;
  int continued = 0;
  while (std::getline(in, line)) {
    EXPECT_LE(line.size(), 132u);
    if (line[0] == '*') {
      in_hex20 = line.find("C3D20") != std::string::npos;
      continue;
    }
    int entries = 1;
    for (char c : line) entries += c == ',';
    if (!line.empty() && line.back() == ',') --entries;
    EXPECT_LE(entries, 16) << line;
    if (in_hex20 && !line.empty() && line.back() == ',') ++continued;
  }
  EXPECT_EQ(continued, 2);  // two hex20 elements, each over two lines
}

TEST(MeshIo, AbaqusReaderTakesForeignDecks) {
  const auto p = tmp("foreign.inp");
  write_text(p,
             "** a comment\n*Heading\nfrom elsewhere\n*Node\n  10, 0., 0., 0.\n  20, 1., 0., 0.\n  30, 0., 1., 0.\n"
             "  40, 0., 0., 1.\n  50, 1., 1., 1.\n*Element, type=C3D4, elset=PART\n 7, 10, 20, 30, 40\n"
             " 3, 20, 50, 30, 40\n*Material, name=STEEL\n*Elastic\n210000., 0.3\n");
  const Mesh m = read_mesh(p);
  ASSERT_EQ(m.nodes.size(), 5u);
  ASSERT_EQ(m.num_elements(), 2u);
  // Sorted by element id: element 3 comes first.
  EXPECT_EQ(m.blocks[0].conn, (std::vector<std::int32_t>{1, 4, 2, 3, 0, 1, 2, 3}));
}

TEST(MeshIo, AbaqusRegionSetsOnElementLines) {
  const auto p = tmp("elset_on_element.inp");
  write_text(p,
             "*NODE\n1, 0, 0, 0\n2, 1, 0, 0\n3, 0, 1, 0\n4, 0, 0, 1\n5, 1, 1, 1\n"
             "*ELEMENT, TYPE=C3D4, ELSET=REGION_7\n1, 1, 2, 3, 4\n*element, type=c3d4\n2, 2, 5, 3, 4\n"
             "*ELSET, ELSET=REGION_2, GENERATE\n2, 2, 1\n");
  const Mesh m = read_mesh(p);
  ASSERT_EQ(m.num_elements(), 2u);
  EXPECT_EQ(m.blocks[0].region, (std::vector<std::int32_t>{7, 2}));
}

namespace {
std::string base64(const std::string& b) {
  static const char* a = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string o;
  for (std::size_t i = 0; i < b.size(); i += 3) {
    unsigned v = static_cast<unsigned char>(b[i]) << 16;
    if (i + 1 < b.size()) v |= static_cast<unsigned char>(b[i + 1]) << 8;
    if (i + 2 < b.size()) v |= static_cast<unsigned char>(b[i + 2]);
    o += a[(v >> 18) & 63];
    o += a[(v >> 12) & 63];
    o += i + 1 < b.size() ? a[(v >> 6) & 63] : '=';
    o += i + 2 < b.size() ? a[v & 63] : '=';
  }
  return o;
}
template <class T>
std::string bytes_of(const std::vector<T>& v) {
  return std::string(reinterpret_cast<const char*>(v.data()), v.size() * sizeof(T));
}
// One tet and one pyramid as a binary .vtu: base64 inline (size and data as separate chunks, as
// VTK writes) or raw appended (as ParaView writes).
std::string binary_vtu(bool appended) {
  const std::vector<double> pts = {0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1, 1, 1, 0, 0.5, 0.5, -1};
  const std::vector<std::int64_t> conn = {0, 1, 2, 3, 0, 2, 4, 1, 5};  // pyramid base wound for apex below
  const std::vector<std::int64_t> off = {4, 9};
  const std::vector<std::uint8_t> types = {10, 14};
  const std::vector<std::int32_t> region = {3, 8};
  const std::vector<std::string> arrays = {bytes_of(pts), bytes_of(conn), bytes_of(off), bytes_of(types), bytes_of(region)};
  std::string appended_data;
  std::vector<std::string> body;
  for (const auto& a : arrays) {
    const std::uint32_t n = static_cast<std::uint32_t>(a.size());
    const std::string head(reinterpret_cast<const char*>(&n), 4);
    if (appended) {
      body.push_back(fmt::format("format=\"appended\" offset=\"{}\"/>", appended_data.size()));
      appended_data += head + a;
    } else {
      body.push_back("format=\"binary\">\n" + base64(head) + base64(a) + "\n</DataArray>");
    }
  }
  std::string s = "<?xml version=\"1.0\"?>\n<VTKFile type=\"UnstructuredGrid\" version=\"1.0\" byte_order=\"LittleEndian\">\n"
                  "<UnstructuredGrid>\n<Piece NumberOfPoints=\"6\" NumberOfCells=\"2\">\n<Points>\n"
                  "<DataArray type=\"Float64\" NumberOfComponents=\"3\" " + body[0] + "\n</Points>\n<Cells>\n"
                  "<DataArray type=\"Int64\" Name=\"connectivity\" " + body[1] + "\n"
                  "<DataArray type=\"Int64\" Name=\"offsets\" " + body[2] + "\n"
                  "<DataArray type=\"UInt8\" Name=\"types\" " + body[3] + "\n</Cells>\n<CellData>\n"
                  "<DataArray type=\"Int32\" Name=\"region\" " + body[4] + "\n</CellData>\n</Piece>\n</UnstructuredGrid>\n";
  if (appended) s += "<AppendedData encoding=\"raw\">\n_" + appended_data + "\n</AppendedData>\n";
  return s + "</VTKFile>\n";
}
}  // namespace

TEST(MeshIo, BinaryAndAppendedVtuAreRead) {
  for (bool appended : {false, true}) {
    const Mesh m = read_mesh_from_memory(binary_vtu(appended), MeshFormat::Vtu, "binary.vtu");
    ASSERT_EQ(m.nodes.size(), 6u);
    ASSERT_EQ(m.blocks.size(), 2u);
    EXPECT_EQ(m.blocks[0].type, ElemType::Tet4);
    EXPECT_EQ(m.blocks[1].type, ElemType::Pyramid5);
    EXPECT_EQ(m.blocks[1].conn, (std::vector<std::int32_t>{0, 2, 4, 1, 5}));
    EXPECT_EQ(m.blocks[1].region, (std::vector<std::int32_t>{8}));
    EXPECT_DOUBLE_EQ(m.nodes[5].z, -1);
    expect_well_formed(m, appended ? "appended vtu" : "binary vtu");
  }
}

TEST(MeshIo, Msh22IsRead) {
  const auto p = tmp("old.msh");
  write_text(p,
             "$MeshFormat\n2.2 0 8\n$EndMeshFormat\n$PhysicalNames\n1\n3 5 \"solid\"\n$EndPhysicalNames\n$Nodes\n5\n"
             "1 0 0 0\n2 1 0 0\n3 0 1 0\n4 0 0 1\n5 1 1 1\n$EndNodes\n$Elements\n3\n1 2 2 9 1 1 2 3\n"
             "2 4 2 5 1 1 2 3 4\n3 4 2 5 1 2 5 3 4\n$EndElements\n");
  const Mesh m = read_mesh(p);
  ASSERT_EQ(m.num_elements(), 2u);
  EXPECT_EQ(m.blocks[0].region, (std::vector<std::int32_t>{5, 5}));
  expect_well_formed(m, "msh22");
}

TEST(MeshIo, BadVolumeInputsThrowBadInputWithFileAndLine) {
  struct Case {
    const char* name;
    const char* text;
    const char* needle;
  };
  const Case cases[] = {
      {"missing_node.msh",
       "$MeshFormat\n4.1 0 8\n$EndMeshFormat\n$Nodes\n1 4 1 4\n3 1 0 4\n1\n2\n3\n4\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n$EndNodes\n"
       "$Elements\n1 1 1 1\n3 1 4 1\n1 1 2 3 9\n$EndElements\n",
       "node 9"},
      {"nan.msh",
       "$MeshFormat\n4.1 0 8\n$EndMeshFormat\n$Nodes\n1 1 1 1\n3 1 0 1\n1\nnan 0 0\n$EndNodes\n", "not finite"},
      {"unknown_type.msh",
       "$MeshFormat\n4.1 0 8\n$EndMeshFormat\n$Nodes\n1 1 1 1\n3 1 0 1\n1\n0 0 0\n$EndNodes\n$Elements\n1 1 1 1\n3 1 12 1\n"
       "1 1 1 1 1 1 1 1 1 1 1 1 1 1 1 1 1 1 1 1 1 1 1 1 1 1 1\n$EndElements\n",
       "type 12"},
      {"truncated.msh", "$MeshFormat\n4.1 0 8\n$EndMeshFormat\n$Nodes\n1 4 1 4\n3 1 0 4\n1\n2\n", "truncated"},
      {"dup.inp", "*NODE\n1, 0, 0, 0\n1, 1, 0, 0\n", "twice"},
      {"missing.inp", "*NODE\n1, 0, 0, 0\n*ELEMENT, TYPE=C3D4\n1, 1, 2, 3, 4\n", "node 2"},
      {"dup_elem.inp", "*NODE\n1, 0, 0, 0\n2, 1, 0, 0\n3, 0, 1, 0\n4, 0, 0, 1\n*ELEMENT, TYPE=C3D4\n1, 1, 2, 3, 4\n1, 1, 2, 4, 3\n",
       "twice"},
      {"shell.inp", "*NODE\n1, 0, 0, 0\n*ELEMENT, TYPE=S4R\n1, 1, 1, 1, 1\n", "S4R"},
      {"nan.inp", "*NODE\n1, 0, inf, 0\n", "non-finite"},
      {"garbage.vtu", "<VTKFile type=\"UnstructuredGrid\"><UnstructuredGrid><Piece NumberOfPoints=\"1\" NumberOfCells=\"0\">"
                      "<Points><DataArray NumberOfComponents=\"3\" format=\"ascii\">0 0 x</DataArray></Points></Piece>"
                      "</UnstructuredGrid></VTKFile>",
       "found 'x'"},
      {"garbage.vtk", "# vtk DataFile Version 4.2\nt\nASCII\nDATASET UNSTRUCTURED_GRID\nPOINTS 2 double\n0 0 0 1 1\n", "end of file"},
      {"bad.mesh", "MeshVersionFormatted 2\nDimension 3\nVertices\n1\n0 0 0 0\nTetrahedra\n1\n1 2 3 4 0\nEnd\n", "vertex 2"},
      {"empty.msh", "", "empty file"},
  };
  for (const auto& c : cases) {
    const auto p = tmp(c.name);
    write_text(p, c.text);
    try {
      read_mesh(p);
      ADD_FAILURE() << c.name << " was accepted";
    } catch (const Error& e) {
      EXPECT_EQ(e.kind(), ErrorKind::BadInput) << c.name;
      EXPECT_NE(std::string(e.what()).find(c.name), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find(c.needle), std::string::npos) << c.name << ": " << e.what();
    }
  }
  EXPECT_THROW(read_mesh(tmp("no_such_file.msh")), Error);
  EXPECT_THROW(read_mesh(tmp("x.unknown")), Error);
}

// ---- STL ----

TEST(StlIo, EverySampleIsClosedManifoldOrientedAndPositive) {
  std::size_t n = 0;
  for (const auto& e : fs::directory_iterator(HC_SAMPLES)) {
    if (e.path().extension() != ".stl") continue;
    ++n;
    SurfaceReport rep;
    const Surface s = read_stl(e.path(), &rep);
    const std::string name = e.path().filename().string();
    EXPECT_TRUE(rep.closed()) << name;
    EXPECT_TRUE(rep.manifold()) << name;
    EXPECT_TRUE(rep.oriented()) << name;
    EXPECT_GT(rep.enclosed_volume, 0) << name;
    EXPECT_EQ(rep.components, 1u) << name;
    EXPECT_EQ(rep.degenerate_triangles, 0u) << name;
    EXPECT_EQ(rep.binary, name != "housing_t13.stl") << name;
    // Closed 2-manifold: every edge in two triangles, so 3F = 2E; V - E + F even.
    EXPECT_EQ(s.triangles.size() % 2, 0u) << name;
  }
  EXPECT_EQ(n, 9u);
}

TEST(StlIo, HousingCountsMatchTheSamplesTable) {
  SurfaceReport rep;
  const Surface s = read_stl(fs::path(HC_SAMPLES) / "housing_t13.stl", &rep);
  EXPECT_EQ(s.triangles.size(), 1580u);
  EXPECT_EQ(s.vertices.size(), 788u);
  EXPECT_FALSE(rep.binary);
}

namespace {
Surface unit_cube_surface() {
  Surface s;
  for (int i = 0; i < 8; ++i) s.vertices.push_back({double(i & 1), double((i >> 1) & 1), double((i >> 2) & 1)});
  // Outward triangles of the cube (two per face).
  const int q[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4}, {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
  for (auto& f : q) {
    s.triangles.push_back({f[0], f[1], f[2]});
    s.triangles.push_back({f[0], f[2], f[3]});
  }
  return s;
}
// The cube with its faces split into two named solids (interleaved).
Surface unit_cube_surface_for_solids() {
  Surface s = unit_cube_surface();
  for (std::size_t t = 0; t < s.triangles.size(); ++t) s.solid.push_back((t / 2) % 2 == 0 ? 0 : 1);
  s.solid_names = {"even faces", "odd faces"};
  return s;
}
}  // namespace

TEST(StlIo, BinaryAndAsciiRoundTripAndVolume) {
  const Surface s = unit_cube_surface();
  for (bool ascii : {false, true}) {
    const auto p = tmp(ascii ? "cube_a.stl" : "cube_b.stl");
    write_stl(p, s, ascii);
    SurfaceReport rep;
    const Surface back = read_stl(p, &rep);
    EXPECT_EQ(rep.binary, !ascii);
    EXPECT_EQ(back.vertices.size(), 8u);
    EXPECT_EQ(back.triangles.size(), 12u);
    EXPECT_NEAR(rep.enclosed_volume, 1.0, 1e-12);
    EXPECT_TRUE(rep.closed() && rep.manifold() && rep.oriented());
    EXPECT_EQ(rep.components, 1u);
  }
  // A binary STL whose header starts with "solid" is still read as binary (size rule).
  const auto p = tmp("cube_b.stl");
  std::string bytes = read_text(p);
  bytes.replace(0, 5, "solid");
  const auto q = tmp("cube_solid_header.stl");
  write_text(q, bytes);
  SurfaceReport rep;
  EXPECT_EQ(read_stl(q, &rep).triangles.size(), 12u);
  EXPECT_TRUE(rep.binary);
}

TEST(StlIo, DefectsAreCountedWithExamples) {
  Surface s = unit_cube_surface();
  // Flip one triangle: each of its 3 edges now runs the same way as the neighbour's.
  std::swap(s.triangles[0][1], s.triangles[0][2]);
  // Duplicate another, drop a third (open edges), and add a second cube touching at one vertex.
  s.triangles.push_back(s.triangles[5]);
  s.triangles.erase(s.triangles.begin() + 3);
  const Surface c2 = unit_cube_surface();
  const auto off = static_cast<std::int32_t>(s.vertices.size());
  for (auto v : c2.vertices) s.vertices.push_back(v + Vec3{1, 1, 1});
  for (auto t : c2.triangles) {
    for (auto& v : t) v = (v == 0) ? 7 : v + off;  // the second cube's corner 0 is the first cube's corner 7
    s.triangles.push_back(t);
  }
  const auto rep = analyse_surface(s);
  EXPECT_EQ(rep.inconsistent_edges, 3u);
  EXPECT_EQ(rep.duplicate_triangles, 1u);
  EXPECT_EQ(rep.open_edges, 3u);
  EXPECT_GE(rep.nonmanifold_vertices, 1u);
  EXPECT_EQ(rep.components, 2u);
  EXPECT_FALSE(rep.examples.empty());
}

TEST(StlIo, MultiSolidAsciiKeepsSolids) {
  const auto p = tmp("two_solids.stl");
  std::string txt;
  for (const char* nm : {"first", "second part"}) {
    txt += std::string("solid ") + nm + "\n";
    for (int k = 0; k < 2; ++k)
      txt += "facet normal 0 0 1\nouter loop\nvertex 0 0 " + std::to_string(k) + "\nvertex 1 0 " + std::to_string(k) +
             "\nvertex 0 1 " + std::to_string(k) + "\nendloop\nendfacet\n";
    txt += std::string("endsolid ") + nm + "\n";
  }
  write_text(p, txt);
  const Surface s = read_stl(p);
  ASSERT_EQ(s.triangles.size(), 4u);
  EXPECT_EQ(s.solid, (std::vector<std::int32_t>{0, 0, 1, 1}));
  EXPECT_EQ(s.solid_names, (std::vector<std::string>{"first", "second part"}));
}

TEST(StlIo, MergeToleranceIsRelative) {
  Surface s = unit_cube_surface();
  // Binary STL via write, then perturb nothing; instead check ASCII with tiny jitter merges.
  std::string txt = "solid j\n";
  for (const auto& t : s.triangles) {
    txt += "facet normal 0 0 0\nouter loop\n";
    for (auto v : t) {
      const auto& q = s.vertices[static_cast<std::size_t>(v)];
      txt += fmt::format("vertex {} {} {}\n", q.x * 1000 + 1e-10 * (t[0] % 3), q.y * 1000, q.z * 1000);
    }
    txt += "endloop\nendfacet\n";
  }
  txt += "endsolid j\n";
  const auto p = tmp("jitter.stl");
  write_text(p, txt);
  SurfaceReport rep;
  const Surface back = read_stl(p, &rep);
  EXPECT_EQ(back.vertices.size(), 8u);
  EXPECT_TRUE(rep.closed());
  EXPECT_NEAR(rep.merge_tolerance, 1e-9 * std::sqrt(3.0) * 1000, 1e-12);
}

TEST(StlIo, BadInputsThrowBadInputNamingTheFile) {
  const Surface s = unit_cube_surface();
  const auto good = tmp("good.stl");
  write_stl(good, s);
  const std::string bytes = read_text(good);
  struct Case {
    const char* name;
    std::string data;
    const char* needle;
  };
  std::string nan_bin = bytes;
  const float nanf = std::nanf("");
  std::memcpy(nan_bin.data() + 84 + 12, &nanf, 4);
  const Case cases[] = {
      {"empty.stl", "", "empty"},
      {"truncated.stl", bytes.substr(0, bytes.size() - 7), "truncated"},
      {"short.stl", bytes.substr(0, 50), "header"},
      {"garbage.stl", "solid x\nfacet normal 0 0 1\nouter loop\nvertex 0 0 zz\n", "found 'zz'"},
      {"nan_ascii.stl", "solid x\nfacet normal 0 0 1\nouter loop\nvertex 0 0 nan\n", "not finite"},
      {"nan_binary.stl", nan_bin, "non-finite"},
      {"cut_ascii.stl", "solid x\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\n", "end of file"},
  };
  for (const auto& c : cases) {
    const auto p = tmp(c.name);
    write_text(p, c.data);
    try {
      read_stl(p);
      ADD_FAILURE() << c.name << " was accepted";
    } catch (const Error& e) {
      EXPECT_EQ(e.kind(), ErrorKind::BadInput) << c.name;
      EXPECT_NE(std::string(e.what()).find(c.name), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find(c.needle), std::string::npos) << c.name << ": " << e.what();
    }
  }
}

// Writes the files tests/io_outside_readers.py (meshio) and gmsh read; run as a CTest fixture.
TEST(OutsideReaders, WriteFiles) {
  const fs::path dir = tmp("outside");
  fs::create_directories(dir);
  for (const auto& fc : kFormats) {
    const Mesh m = iotest::every_type_mesh(types_for(fc.f));
    write_mesh(dir / (std::string("every_type") + fc.ext), m);
  }
}

// Broken inputs for the CLI tests in tests/scripts/io.cmake, each alone in its folder.
TEST(OutsideReaders, WriteBadInputs) {
  const fs::path dir = tmp("bad");
  const auto put = [&](const std::string& name, const std::string& data) {
    fs::remove_all(dir / name);
    fs::create_directories(dir / name);
    write_text(dir / name / name, data);
  };
  const std::string elephant = read_text(fs::path(HC_SAMPLES) / "elephant.stl");
  ASSERT_GT(elephant.size(), 1000u);
  put("empty.stl", "");
  put("truncated.stl", elephant.substr(0, elephant.size() / 2));
  put("garbage.stl", "solid x\nfacet normal 0 0 1\n  outer loop\n    vertex 0 0 1..5\n");
  put("nan.stl", "solid x\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex NaN 1 0\nendloop\nendfacet\nendsolid x\n");
  put("missing_node.msh",
      "$MeshFormat\n4.1 0 8\n$EndMeshFormat\n$Nodes\n1 4 1 4\n3 1 0 4\n1\n2\n3\n4\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n$EndNodes\n"
      "$Elements\n1 1 1 1\n3 1 4 1\n1 1 2 3 7\n$EndElements\n");
  put("mesh.xyz", "1 2 3\n");
}

// Readers meet damaged files: truncated anywhere, bytes flipped, digits replaced. Each read must
// either succeed or throw hc::Error (BadInput) - never crash, hang or throw anything else.
TEST(MeshIo, DamagedFilesOnlyThrowBadInput) {
  std::uint64_t seed = 12345;
  auto rnd = [&]() {
    seed = seed * 6364136223846793005ull + 1442695040888963407ull;
    return static_cast<std::size_t>(seed >> 33);
  };
  const char noise[] = "0123456789-+.eE \n$*,<>\"=/abcXYZ\x01\xff";
  std::size_t accepted = 0, refused = 0;
  auto attempt = [&](const std::string& data, const std::function<void(const std::string&)>& read) {
    try {
      read(data);
      ++accepted;
    } catch (const Error& e) {
      EXPECT_EQ(e.kind(), ErrorKind::BadInput) << e.what();
      ++refused;
    } catch (const std::exception& e) {
      ADD_FAILURE() << "not an hc::Error: " << e.what();
    }
  };
  for (const auto& fc : kFormats) {
    const auto p = tmp(std::string("fuzz_src") + fc.ext);
    write_mesh(p, iotest::every_type_mesh(types_for(fc.f)));
    const std::string good = read_text(p);
    const auto read = [&](const std::string& d) { read_mesh_from_memory(d, fc.f, "damaged"); };
    for (std::size_t cut = 0; cut < good.size(); cut += 1 + good.size() / 300) attempt(good.substr(0, cut), read);
    for (int k = 0; k < 600; ++k) {
      std::string d = good;
      for (int j = 0, n = 1 + static_cast<int>(rnd() % 4); j < n; ++j) d[rnd() % d.size()] = noise[rnd() % (sizeof noise - 1)];
      attempt(d, read);
    }
  }
  for (bool appended : {false, true}) {
    const std::string good = binary_vtu(appended);
    const auto read = [&](const std::string& d) { read_mesh_from_memory(d, MeshFormat::Vtu, "damaged"); };
    for (std::size_t cut = 0; cut < good.size(); cut += 1 + good.size() / 300) attempt(good.substr(0, cut), read);
    for (int k = 0; k < 600; ++k) {
      std::string d = good;
      for (int j = 0, n = 1 + static_cast<int>(rnd() % 4); j < n; ++j) d[rnd() % d.size()] = noise[rnd() % (sizeof noise - 1)];
      attempt(d, read);
    }
  }
  // STL, binary and ASCII.
  for (bool ascii : {false, true}) {
    Surface s;
    s.vertices = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
    s.triangles = {{0, 2, 1}, {0, 1, 3}, {1, 2, 3}, {2, 0, 3}};
    const auto p = tmp(ascii ? "fuzz_a.stl" : "fuzz_b.stl");
    write_stl(p, s, ascii);
    const std::string good = read_text(p);
    const auto read = [&](const std::string& d) { read_stl_from_memory(d, "damaged", nullptr); };
    for (std::size_t cut = 0; cut < good.size(); cut += 1 + good.size() / 200) attempt(good.substr(0, cut), read);
    for (int k = 0; k < 600; ++k) {
      std::string d = good;
      for (int j = 0, n = 1 + static_cast<int>(rnd() % 4); j < n; ++j) d[rnd() % d.size()] = noise[rnd() % (sizeof noise - 1)];
      attempt(d, read);
    }
  }
  EXPECT_GT(refused, 1000u);
  EXPECT_GT(accepted, 10u);  // flipped digits often leave a valid file
}

TEST(StlIo, MultiSolidAsciiRoundTrip) {
  Surface s = unit_cube_surface_for_solids();
  const auto p = tmp("solids_rt.stl");
  write_stl(p, s, true);
  const Surface back = read_stl(p);
  EXPECT_EQ(back.solid_names, s.solid_names);
  ASSERT_EQ(back.solid.size(), s.triangles.size());
  // Triangles come back grouped by solid, each solid's triangles in order.
  EXPECT_EQ(std::count(back.solid.begin(), back.solid.end(), 1), 6);
  EXPECT_TRUE(std::is_sorted(back.solid.begin(), back.solid.end()));
}
