// Decks written by io/abaqus_deck.h, checked against the Abaqus rules and run by CalculiX:
// face labels against ccx's own pressure loads, every element type through ccx without error or
// warning, a cantilever against Euler-Bernoulli, TetGen tets against our hexes, and the CLI.
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <regex>
#include <set>
#include <sstream>

#include <tetgen.h>

#include "fe/ccx_run.h"
#include "fe/fe_meshes.h"
#include "io/abaqus.h"
#include "io/abaqus_deck.h"
#include "io/mesh_io.h"
#include "mesh/boundary_patches.h"
#include "mesh/element_tables.h"
#include "util/error.h"
#include "mesh/geometry.h"
#include "mesh/make_quadratic.h"
#include "mesh/topology.h"

#include <nlohmann/json.hpp>

using namespace hc;
using namespace hc::fe_test;
namespace fs = std::filesystem;

namespace {

fs::path scratch(const std::string& name) {
  const fs::path d = fs::path(HC_TEST_TMP) / ("fe_" + name);
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

// A conformal mesh of every linear type: a hex, two prisms beside it (sharing its x = 1 quad),
// two tets on the prisms' top triangles.
Mesh mixed_mesh() {
  Mesh m = hex_block(2, 1, 1, 2, 1, 1);
  const auto hex = m.blocks[0].element(1);
  const std::vector<std::int32_t> n(hex.begin(), hex.end());
  m.blocks[0].conn.resize(8);  // keep the first hex only
  m.block(ElemType::Prism6).add({n[0], n[1], n[2], n[4], n[5], n[6]});
  m.block(ElemType::Prism6).add({n[0], n[2], n[3], n[4], n[6], n[7]});
  const auto apex = static_cast<std::int32_t>(m.nodes.size());
  m.nodes.push_back({1.5, 0.5, 1.6});
  for (std::array<std::int32_t, 4> t : {std::array<std::int32_t, 4>{n[4], n[5], n[6], apex}, {n[4], n[6], n[7], apex}}) {
    if (tet_volume(m.nodes[t[0]], m.nodes[t[1]], m.nodes[t[2]], m.nodes[t[3]]) < 0) std::swap(t[1], t[2]);
    m.block(ElemType::Tet4).add({t[0], t[1], t[2], t[3]});
  }
  return m;
}

// TetGen (library) tets of the box [0,lx]x[0,ly]x[0,lz] with a volume bound.
Mesh tetgen_box(double lx, double ly, double lz, double max_volume) {
  tetgenio in, out;
  in.firstnumber = 0;
  in.numberofpoints = 8;
  in.pointlist = new REAL[24];
  for (int i = 0; i < 8; ++i) {
    in.pointlist[3 * i] = (i & 1) ? lx : 0;
    in.pointlist[3 * i + 1] = (i & 2) ? ly : 0;
    in.pointlist[3 * i + 2] = (i & 4) ? lz : 0;
  }
  const int quads[6][4] = {{0, 1, 3, 2}, {4, 5, 7, 6}, {0, 1, 5, 4}, {2, 3, 7, 6}, {0, 2, 6, 4}, {1, 3, 7, 5}};
  in.numberoffacets = 6;
  in.facetlist = new tetgenio::facet[6];
  for (int f = 0; f < 6; ++f) {
    tetgenio::facet& fc = in.facetlist[f];
    tetgenio::init(&fc);
    fc.numberofpolygons = 1;
    fc.polygonlist = new tetgenio::polygon[1];
    tetgenio::init(&fc.polygonlist[0]);
    fc.polygonlist[0].numberofvertices = 4;
    fc.polygonlist[0].vertexlist = new int[4];
    for (int k = 0; k < 4; ++k) fc.polygonlist[0].vertexlist[k] = quads[f][k];
  }
  const std::string sw = "pq1.4a" + std::to_string(max_volume) + "Q";
  std::vector<char> s(sw.begin(), sw.end());
  s.push_back(0);
  tetrahedralize(s.data(), &in, &out);
  Mesh m;
  for (int i = 0; i < out.numberofpoints; ++i)
    m.nodes.push_back({out.pointlist[3 * i], out.pointlist[3 * i + 1], out.pointlist[3 * i + 2]});
  auto& b = m.block(ElemType::Tet4);
  for (int t = 0; t < out.numberoftetrahedra; ++t) {
    std::array<std::int32_t, 4> v{};
    for (int k = 0; k < 4; ++k) v[k] = out.tetrahedronlist[4 * t + k];
    if (tet_volume(m.nodes[v[0]], m.nodes[v[1]], m.nodes[v[2]], m.nodes[v[3]]) < 0) std::swap(v[1], v[2]);
    b.add({v[0], v[1], v[2], v[3]});
  }
  return m;
}

// The analysis of the cantilever [0,L]x[0,1]x[0,1]: x = 0 clamped, total force P down on x = L.
FeAnalysis cantilever_analysis(double L, double E, double nu, double P) {
  const nlohmann::json j = {
      {"title", "cantilever"},
      {"material", {{"name", "STEEL"}, {"E", E}, {"nu", nu}}},
      {"surfaces",
       {{"ROOT", {{"from", {"BOUNDARY"}}, {"half_space", {{"point", {1e-6 * L, 0, 0}}, {"normal", {-1, 0, 0}}}}}},
        {"TIP", {{"from", {"BOUNDARY"}}, {"half_space", {{"point", {L * (1 - 1e-6), 0, 0}}, {"normal", {1, 0, 0}}}}}}}},
      {"fixed", {{{"surface", "ROOT"}}}},
      {"force", {{{"surface", "TIP"}, {"total", {0, 0, -P}}}}},
      {"output", {{"frd", false}, {"print_u", {"TIP"}}}}};
  return parse_fe_analysis(j, "cantilever");
}

// Runs the cantilever deck of mesh m and returns the mean tip deflection (z) and the ccx run.
double cantilever_tip(const Mesh& m, int order, const std::string& name, CcxRun* run_out = nullptr) {
  const double L = 10, E = 210000, nu = 0.3, P = 1;
  const FeAnalysis a = cantilever_analysis(L, E, nu, P);
  FeDeckOptions opt;
  opt.order = order;
  opt.analysis = &a;
  const fs::path dir = scratch(name);
  const FeDeckReport rep = write_fe_deck(dir / "job.inp", m, opt);
  CcxRun run = run_ccx(dir, "job");
  EXPECT_TRUE(run.ok()) << name << ": exit " << run.exit_code << "\n"
                        << (run.problems.empty() ? run.log.substr(0, 3000) : run.problems.front());
  const auto rows = dat_block(slurp(run.dat), "displacements", "TIP");
  const auto rf = dat_block(slurp(run.dat), "total force", "ROOT");
  if (rf.size() == 1) {
    EXPECT_NEAR(rf[0][2], P, 1e-6 * P) << name << ": the reaction balances the load";
  } else {
    ADD_FAILURE() << name << ": no reaction totals";
  }
  if (run_out) *run_out = run;
  if (rows.empty()) return NAN;
  double sum = 0;
  for (const auto& r : rows) sum += r.at(3);
  std::cout << "[ cantilever ] " << name << ": " << rep.nodes << " nodes, " << rep.elements
            << " elements, tip deflection " << -sum / rows.size() << "\n";
  return -sum / static_cast<double>(rows.size());
}

double euler_bernoulli_tip() {
  const double L = 10, E = 210000, P = 1, I = 1.0 / 12;
  return P * L * L * L / (3 * E * I);
}

// The deck split into keyword blocks: keyword line -> data lines.
struct DeckBlock {
  std::string keyword;  // the whole keyword line
  std::vector<std::string> data;
};
std::vector<DeckBlock> parse_deck(const std::string& text) {
  std::vector<DeckBlock> out;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) {
    if (line.rfind("**", 0) == 0) continue;
    if (!line.empty() && line[0] == '*') out.push_back({line, {}});
    else if (!out.empty()) out.back().data.push_back(line);
  }
  return out;
}
std::string param(const std::string& kw, const std::string& name) {
  std::smatch mm;
  if (std::regex_search(kw, mm, std::regex(name + "=([A-Za-z0-9_]+)"))) return mm[1];
  return "";
}
std::vector<long long> ints(const std::vector<std::string>& lines) {
  std::vector<long long> v;
  for (const auto& l : lines) {
    std::string s = l;
    std::replace(s.begin(), s.end(), ',', ' ');
    std::istringstream ls(s);
    for (long long x; ls >> x;) v.push_back(x);
  }
  return v;
}

// Abaqus manual face node lists (1-based local numbers), independent of element_tables.h.
const std::map<std::string, std::vector<std::vector<int>>> kAbaqusFaces = {
    {"C3D4", {{1, 2, 3}, {1, 4, 2}, {2, 4, 3}, {3, 4, 1}}},
    {"C3D6", {{1, 2, 3}, {4, 6, 5}, {1, 4, 5, 2}, {2, 5, 6, 3}, {3, 6, 4, 1}}},
    {"C3D8", {{1, 2, 3, 4}, {5, 8, 7, 6}, {1, 5, 6, 2}, {2, 6, 7, 3}, {3, 7, 8, 4}, {4, 8, 5, 1}}}};
// Abaqus manual mid-edge node numbers: node -> its two corners.
const std::map<std::string, std::map<int, std::pair<int, int>>> kAbaqusMidEdges = {
    {"C3D10", {{5, {1, 2}}, {6, {2, 3}}, {7, {3, 1}}, {8, {1, 4}}, {9, {2, 4}}, {10, {3, 4}}}},
    {"C3D15", {{7, {1, 2}}, {8, {2, 3}}, {9, {3, 1}}, {10, {4, 5}}, {11, {5, 6}}, {12, {6, 4}}, {13, {1, 4}},
               {14, {2, 5}}, {15, {3, 6}}}},
    {"C3D20", {{9, {1, 2}}, {10, {2, 3}}, {11, {3, 4}}, {12, {4, 1}}, {13, {5, 6}}, {14, {6, 7}}, {15, {7, 8}},
               {16, {8, 5}}, {17, {1, 5}}, {18, {2, 6}}, {19, {3, 7}}, {20, {4, 8}}}}};
std::string linear_name(const std::string& t) {
  return t == "C3D10" ? "C3D4" : t == "C3D15" ? "C3D6" : t == "C3D20" ? "C3D8" : t;
}

// Checks every *SURFACE face of a written deck: the face's nodes by the Abaqus manual (corners
// and the mid-edge nodes between them) are in the node set of the same name, each face is on
// the boundary (no other element has that corner set), and BOUNDARY holds every boundary face
// exactly once. Also the line rules. Returns the number of surface faces checked.
std::size_t check_deck(const std::string& text) {
  std::istringstream in(text);
  bool heading = false;
  for (std::string line; std::getline(in, line);) {
    EXPECT_LE(line.size(), 132u) << line;
    EXPECT_NE(line, "*END") << "bare *END";
    if (!line.empty() && line[0] == '*' && line.rfind("**", 0) != 0) heading = line.rfind("*HEADING", 0) == 0;
    if (!line.empty() && line[0] != '*' && !heading) {
      const auto entries = std::count(line.begin(), line.end(), ',') + (line.back() == ',' ? 0 : 1);
      EXPECT_LE(entries, 16) << line;
      // CalculiX reads each number as Fortran F20.0: a longer field is cut (and refused).
      std::istringstream fields(line);
      for (std::string f; std::getline(fields, f, ',');) {
        f.erase(0, f.find_first_not_of(' '));
        f.erase(f.find_last_not_of(' ') + 1);
        if (!f.empty() && (std::isdigit(static_cast<unsigned char>(f[0])) || f[0] == '-' || f[0] == '.')) {
          EXPECT_LE(f.size(), 20u) << "number field longer than CalculiX reads: " << line;
        }
      }
    }
  }
  const auto blocks = parse_deck(text);
  std::map<long long, std::pair<std::string, std::vector<long long>>> elems;  // number -> (type, nodes)
  std::map<std::string, std::set<long long>> nsets, elsets;
  std::map<std::string, std::vector<std::pair<std::string, int>>> surfaces;  // name -> (elset, label)
  for (const auto& b : blocks) {
    const std::string kw = b.keyword;
    for (const char* p : {"NSET=", "ELSET=", "NAME="}) {
      const auto pos = kw.find(p);
      if (pos != std::string::npos) {
        const std::string n = param(kw, std::string(p).substr(0, std::string(p).size() - 1));
        EXPECT_TRUE(is_abaqus_name(n)) << kw;
        EXPECT_LE(n.size(), 80u) << kw;
      }
    }
    if (kw.rfind("*ELEMENT", 0) == 0) {
      const std::string type = param(kw, "TYPE");
      const int nn = type == "C3D4" ? 4 : type == "C3D6" ? 6 : type == "C3D8" ? 8 : type == "C3D10" ? 10
                   : type == "C3D15" ? 15 : 20;
      // Continuation: a line ending with a comma goes on; every element is one logical record.
      std::string rec;
      for (const auto& l : b.data) {
        rec += l;
        if (!l.empty() && l.back() == ',') continue;
        const auto v = ints({rec});
        EXPECT_EQ(v.size(), static_cast<std::size_t>(nn + 1)) << rec;
        elems[v[0]] = {type, std::vector<long long>(v.begin() + 1, v.end())};
        rec.clear();
      }
      EXPECT_TRUE(rec.empty()) << "dangling continuation in " << kw;
      if (nn > 15) {
        EXPECT_FALSE(b.data.empty());
        if (!b.data.empty()) {
          EXPECT_EQ(b.data[0].back(), ',') << "C3D20 needs a continuation line";
        }
      }
    } else if (kw.rfind("*NSET", 0) == 0 && kw.find("GENERATE") == std::string::npos && param(kw, "NSET") != "NALL") {
      for (long long n : ints(b.data)) nsets[param(kw, "NSET")].insert(n);
    } else if (kw.rfind("*ELSET", 0) == 0 && kw.find("GENERATE") == std::string::npos) {
      for (long long e : ints(b.data)) elsets[param(kw, "ELSET")].insert(e);
    } else if (kw.rfind("*SURFACE", 0) == 0) {
      EXPECT_NE(kw.find("TYPE=ELEMENT"), std::string::npos);
      for (const auto& l : b.data) {
        const auto c = l.find(", S");
        EXPECT_NE(c, std::string::npos) << l;
        surfaces[param(kw, "NAME")].push_back({l.substr(0, c), std::stoi(l.substr(c + 3))});
      }
    }
  }
  // Corner sets of every element face, to tell boundary faces.
  std::map<std::vector<long long>, int> face_count;
  auto face_nodes = [&](long long e, int label, bool corners_only) {
    const auto& [type, nodes] = elems.at(e);
    const auto& corner_lists = kAbaqusFaces.at(linear_name(type));
    EXPECT_LE(label, static_cast<int>(corner_lists.size())) << type << " S" << label;
    std::vector<long long> out;
    const auto& c = corner_lists.at(label - 1);
    for (int k : c) out.push_back(nodes.at(k - 1));
    if (!corners_only && kAbaqusMidEdges.count(type))
      for (const auto& [mid, ends] : kAbaqusMidEdges.at(type))
        if (std::count(c.begin(), c.end(), ends.first) && std::count(c.begin(), c.end(), ends.second))
          out.push_back(nodes.at(mid - 1));
    return out;
  };
  for (const auto& [e, tn] : elems) {
    const auto& lists = kAbaqusFaces.at(linear_name(tn.first));
    for (std::size_t f = 0; f < lists.size(); ++f) {
      auto k = face_nodes(e, static_cast<int>(f + 1), true);
      std::sort(k.begin(), k.end());
      ++face_count[k];
    }
  }
  std::size_t boundary = 0;
  for (const auto& [k, c] : face_count) boundary += c == 1;
  std::size_t checked = 0;
  for (const auto& [name, entries] : surfaces) {
    std::set<std::pair<long long, int>> faces;
    for (const auto& [set, label] : entries) {
      EXPECT_TRUE(elsets.count(set)) << "surface " << name << " uses unknown element set " << set;
      for (long long e : elsets[set]) {
        EXPECT_TRUE(faces.insert({e, label}).second) << name << ": face listed twice";
        auto k = face_nodes(e, label, true);
        std::sort(k.begin(), k.end());
        EXPECT_EQ(face_count[k], 1) << name << ": element " << e << " S" << label << " is not a boundary face";
        for (long long n : face_nodes(e, label, false))
          EXPECT_TRUE(nsets[name].count(n)) << name << ": node " << n << " of element " << e << " S" << label
                                            << " is not in the node set";
        ++checked;
      }
    }
    if (name == "BOUNDARY") {
      EXPECT_EQ(faces.size(), boundary) << "BOUNDARY must hold every boundary face";
    }
  }
  EXPECT_TRUE(surfaces.count("BOUNDARY"));
  return checked;
}

}  // namespace

// The deck's BOUNDARY surface, loaded by ccx's own *DLOAD Pk on its face labels, must be exactly
// the outer faces: a uniform pressure p on the closed boundary of an (affine-element) block, with
// statically determinate supports, gives the exact stress -p I at every integration point (the
// patch test). A label naming another face than ours loads an interior face and leaves an outer
// one free, and the stress is no longer uniform. Blocks of each type, linear and quadratic, so
// that every label is outer in some elements and interior in others.
TEST(FeCcx, FaceLabelsMatchCalculiX) {
  const double p = 2.0, E = 1000, nu = 0.3;
  const std::vector<std::pair<std::string, Mesh>> meshes = {{"hex", hex_block(2, 2, 2, 2, 1.5, 1)},
                                                            {"prism", prism_block(2, 2, 2, 2, 1.5, 1)},
                                                            {"tet", tet_block(2, 2, 2, 2, 1.5, 1)},
                                                            {"mixed", mixed_mesh()}};
  for (const auto& [name, lin] : meshes)
    for (int order : {1, 2}) {
      const std::string tag = name + std::to_string(order);
      const fs::path dir = scratch("labels_" + tag);
      FeDeckOptions opt;
      opt.order = order;
      write_fe_deck(dir / "job.inp", lin, opt);
      const std::string deck = slurp(dir / "job.inp");
      EXPECT_GT(check_deck(deck), 0u) << tag;
      {
        // Supports: node 0 at the origin (x, y, z), node 1 on the x axis (y, z), the first node
        // on the y axis (z).
        std::int32_t ny = -1;
        for (std::size_t n = 0; n < lin.nodes.size() && ny < 0; ++n)
          if (lin.nodes[n].x == 0 && lin.nodes[n].z == 0 && lin.nodes[n].y > 0) ny = static_cast<std::int32_t>(n);
        ASSERT_GE(ny, 0);
        std::ofstream os(dir / "job.inp", std::ios::app);
        os << "*MATERIAL, NAME=M\n*ELASTIC\n" << E << ", " << nu << "\n*SOLID SECTION, ELSET=EALL, MATERIAL=M\n";
        os << "*STEP\n*STATIC\n*BOUNDARY\n1, 1, 3\n2, 2, 3\n" << ny + 1 << ", 3, 3\n*DLOAD\n";
        for (int k = 1; k <= 6; ++k)
          if (deck.find("*ELSET, ELSET=BOUNDARY_S" + std::to_string(k) + "\n") != std::string::npos)
            os << "BOUNDARY_S" << k << ", P" << k << ", " << p << "\n";
        os << "*EL PRINT, ELSET=EALL\nS\n*END STEP\n";
      }
      const CcxRun run = run_ccx(dir, "job");
      ASSERT_TRUE(run.ok()) << tag << ": " << (run.problems.empty() ? run.log : run.problems.front());
      const auto rows = dat_block(slurp(run.dat), "stresses", "EALL");
      std::set<long long> elems;
      double worst = 0;
      for (const auto& r : rows) {
        ASSERT_EQ(r.size(), 8u);
        elems.insert(static_cast<long long>(r[0]));
        for (int c = 0; c < 6; ++c) worst = std::max(worst, std::abs(r[2 + c] - (c < 3 ? -p : 0.0)));
      }
      EXPECT_LT(worst, 1e-6 * p) << tag << ": stress differs from -p I by " << worst;
      EXPECT_EQ(elems.size(), lin.num_elements()) << tag;
    }
}

// The deck of a mixed hex/prism/tet mesh obeys the Abaqus rules and its surfaces are exact; ccx
// runs it (linear and quadratic) without error or warning.
TEST(FeCcx, MixedDeckIsExactAndRuns) {
  const Mesh m = mixed_mesh();
  const nlohmann::json j = {
      {"material", {{"E", 1000}, {"nu", 0.3}, {"density", 1e-9}}},
      {"surfaces", {{"LEFT", {{"from", {"BOUNDARY"}}, {"normal", {-1, 0, 0}}, {"normal_min_cos", 0.99}}},
                    {"RIGHT", {{"from", {"BOUNDARY"}}, {"normal", {1, 0, 0}}, {"normal_min_cos", 0.99}}},
                    {"TOP", {{"from", {"BOUNDARY"}}, {"half_space", {{"point", {0, 0, 0.99}}, {"normal", {0, 0, 1}}}}}}}},
      {"fixed", {{{"surface", "LEFT"}}}},
      {"pressure", {{{"surface", "TOP"}, {"value", 1.0}}}},
      {"force", {{{"surface", "RIGHT"}, {"total", {0.5, 0, 0}}}}},
      {"output", {{"print_u", true}, {"print_s", true}}}};
  const FeAnalysis a = parse_fe_analysis(j);
  for (int order : {1, 2}) {
    FeDeckOptions opt;
    opt.order = order;
    opt.analysis = &a;
    const fs::path dir = scratch("mixed" + std::to_string(order));
    const FeDeckReport rep = write_fe_deck(dir / "job.inp", m, opt);
    EXPECT_EQ(rep.element_counts.size(), 3u);
    const std::string text = slurp(dir / "job.inp");
    EXPECT_GT(check_deck(text), 0u);
    if (order == 2) {
      EXPECT_NE(text.find("TYPE=C3D20"), std::string::npos);
    }
    const CcxRun run = run_ccx(dir, "job");
    EXPECT_TRUE(run.ok()) << "order " << order << ": exit " << run.exit_code << " "
                          << (run.problems.empty() ? run.log.substr(0, 2000) : run.problems.front());
    // Equilibrium: the support carries the pressure on TOP (area-weighted) and the force.
    const auto rf = dat_block(slurp(run.dat), "total force", "LEFT");
    ASSERT_EQ(rf.size(), 1u);
    EXPECT_NEAR(rf[0][0], -0.5, 1e-6);
  }
}

// Names that are not valid Abaqus names or unknown surfaces are refused, with the list of known ones.
TEST(FeCcx, AnalysisErrorsAreBadInput) {
  const Mesh m = hex_block(2, 1, 1, 2, 1, 1);
  const char* bad[] = {
      R"({"material": {"E": 1, "nu": 0.3}, "fixed": [{"surface": "NOPE"}], "pressure": [{"surface": "P1", "value": 1}]})",
      R"({"material": {"E": 1, "nu": 0.3}, "surfaces": {"9X": {"from": "P1"}}, "fixed": [{"surface": "P1"}],
          "pressure": [{"surface": "P1", "value": 1}]})",
      R"({"material": {"E": 1, "nu": 0.3}, "surfaces": {"EMPTY": {"from": "P1", "box": {"min": [5,5,5], "max": [6,6,6]}}},
          "fixed": [{"surface": "P1"}], "pressure": [{"surface": "P2", "value": 1}]})"};
  for (const char* b : bad) {
    const FeAnalysis a = parse_fe_analysis(nlohmann::json::parse(b));
    FeDeckOptions opt;
    opt.analysis = &a;
    std::ostringstream os;
    try {
      write_fe_deck(os, m, opt);
      ADD_FAILURE() << "accepted " << b;
    } catch (const Error& e) {
      EXPECT_EQ(e.kind(), ErrorKind::BadInput) << e.what();
    }
  }
}

// A 10 x 1 x 1 cantilever, clamped at x = 0, unit tip load: quadratic hexes within 3% of
// Euler-Bernoulli, quadratic TetGen tets within 2% of the hexes.
TEST(FeCcx, CantileverMatchesEulerBernoulli) {
  const double eb = euler_bernoulli_tip();
  const double hex20 = cantilever_tip(hex_block(20, 2, 2, 10, 1, 1), 2, "cantilever_hex20");
  std::cout << "[ cantilever ] Euler-Bernoulli " << eb << ", hex20 error " << 100 * (hex20 - eb) / eb << " %\n";
  EXPECT_NEAR(hex20, eb, 0.03 * eb);
  const double tet10 = cantilever_tip(tetgen_box(10, 1, 1, 0.01), 2, "cantilever_tetgen_tet10");
  std::cout << "[ cantilever ] tet10 vs hex20 " << 100 * (tet10 - hex20) / hex20 << " %\n";
  EXPECT_NEAR(tet10, hex20, 0.02 * hex20);
  // Linear hexes lock in bending (full integration): recorded, not a pass criterion.
  const double hex8 = cantilever_tip(hex_block(40, 4, 4, 10, 1, 1), 1, "cantilever_hex8");
  std::cout << "[ cantilever ] hex8 error " << 100 * (hex8 - eb) / eb << " %\n";
  EXPECT_LT(hex8, eb);
}

// The same cantilever through the real pipeline: `hexconform mesh` on a box STL gives a conformal
// hex-dominant mesh; quadratic, it must match Euler-Bernoulli within 3%, and TetGen's quadratic
// tets of the same box within 2% of it.
TEST(FeCcx, CantileverHexDominantPipeline) {
  const std::string exe = HC_EXE;
  if (std::system(("'" + exe + "' --help | grep -q '^  mesh '").c_str()) != 0)
    GTEST_SKIP() << "hexconform mesh is not in this build (the mesher is not merged yet)";
  const fs::path dir = scratch("cantilever_pipeline");
  write_stl(dir / "box.stl", box_surface_h(10, 1, 1, 0.25));
  const std::string cmd = "'" + exe + "' mesh '" + (dir / "box.stl").string() + "' -o '" + (dir / "box.vtu").string() +
                          "' --size 0.25 > '" + (dir / "mesh.log").string() + "' 2>&1";
  const int rc = std::system(cmd.c_str());
  ASSERT_EQ(WIFEXITED(rc) ? WEXITSTATUS(rc) : -1, 0) << slurp(dir / "mesh.log");
  const Mesh m = read_mesh(dir / "box.vtu");
  std::cout << "[ cantilever ] hex-dominant mesh: " << m.num_elements(ElemType::Hex8) << " hexes, "
            << m.num_elements(ElemType::Prism6) << " prisms, " << m.num_elements(ElemType::Tet4) << " tets\n";
  EXPECT_EQ(m.num_elements(ElemType::Pyramid5), 0u);
  EXPECT_GT(m.num_elements(ElemType::Hex8), 0u);
  const double eb = euler_bernoulli_tip();
  const double ours = cantilever_tip(m, 2, "cantilever_hexdom_o2");
  std::cout << "[ cantilever ] hex-dominant quadratic error " << 100 * (ours - eb) / eb << " %\n";
  EXPECT_NEAR(ours, eb, 0.03 * eb);
  const double tet10 = cantilever_tip(tetgen_box(10, 1, 1, 0.01), 2, "cantilever_tetgen_vs_hexdom");
  std::cout << "[ cantilever ] TetGen tet10 vs hex-dominant " << 100 * (tet10 - ours) / ours << " %\n";
  EXPECT_NEAR(tet10, ours, 0.02 * ours);
}

// The CLI: hexconform deck on a mesh file, with and without an analysis; bad input is exit 2.
TEST(FeCcx, DeckCommand) {
  const fs::path dir = scratch("cli");
  write_mesh(dir / "block.inp", hex_block(10, 2, 2, 10, 1, 1));
  nlohmann::json a = {{"material", {{"E", 210000}, {"nu", 0.3}}},
                      {"surfaces", {{"ROOT", {{"from", "BOUNDARY"}, {"normal", {-1, 0, 0}}, {"normal_min_cos", 0.99},
                                              {"box", {{"max", {0.001, 2, 2}}, {"min", {-1, -1, -1}}}}}}}},
                      {"fixed", {{{"surface", "ROOT"}}}},
                      {"pressure", {{{"surface", "P2"}, {"value", 0.01}}}}};
  std::ofstream(dir / "a.json") << a.dump(1);
  const std::string exe = HC_EXE;
  auto run = [&](const std::string& args) {
    const int rc = std::system(("cd '" + dir.string() + "' && '" + exe + "' deck " + args + " > out.txt 2>&1").c_str());
    return WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
  };
  ASSERT_EQ(run("block.inp -o job.inp --order 2 --analysis a.json --surfaces-json s.json"), 0) << slurp(dir / "out.txt");
  const std::string out = slurp(dir / "out.txt");
  EXPECT_NE(out.find("BOUNDARY"), std::string::npos) << out;
  EXPECT_NE(out.find("C3D20"), std::string::npos) << out;
  const auto sj = nlohmann::json::parse(slurp(dir / "s.json"));
  EXPECT_EQ(sj["surfaces"].size(), 1u + 6u + 1u);  // BOUNDARY, six sides, ROOT
  EXPECT_GT(check_deck(slurp(dir / "job.inp")), 0u);
  const CcxRun r = run_ccx(dir, "job");
  EXPECT_TRUE(r.ok()) << (r.problems.empty() ? r.log.substr(0, 2000) : r.problems.front());
  EXPECT_EQ(run("block.inp -o job2.inp --analysis missing.json"), 2);
  EXPECT_EQ(run("block.inp -o job2.vtu"), 2);
  std::ofstream(dir / "bad.json") << R"({"material": {"E": 1, "nu": 0.3}, "fixed": [{"surface": "XX"}],
                                        "pressure": [{"surface": "P1", "value": 1}]})";
  EXPECT_EQ(run("block.inp -o job2.inp --analysis bad.json"), 2);
  EXPECT_FALSE(fs::exists(dir / "job2.inp"));
  // A mesh that fails the check (an inverted hex) is refused with exit 1, unless --no-check.
  Mesh inverted = hex_block(1, 1, 1, 1, 1, 1);
  std::rotate(inverted.blocks[0].conn.begin(), inverted.blocks[0].conn.begin() + 4, inverted.blocks[0].conn.end());
  write_mesh(dir / "inverted.inp", inverted);
  EXPECT_EQ(run("inverted.inp -o job3.inp"), 1) << slurp(dir / "out.txt");
  EXPECT_NE(slurp(dir / "out.txt").find("--no-check"), std::string::npos) << slurp(dir / "out.txt");
  EXPECT_FALSE(fs::exists(dir / "job3.inp"));
  EXPECT_EQ(run("inverted.inp -o job3.inp --no-check"), 0) << slurp(dir / "out.txt");
  EXPECT_TRUE(fs::exists(dir / "job3.inp"));
}

// The sweep below trusts run_ccx to see what ccx prints about bad elements (ccx still exits 0
// after many *ERRORs): an inverted hex must be reported, by its nonpositive Jacobian.
TEST(FeCcx, ProblemsCcxPrintsAreSeen) {
  Mesh m = hex_block(1, 1, 1, 1, 1, 1);
  auto& c = m.blocks[0].conn;
  std::rotate(c.begin(), c.begin() + 4, c.end());  // top face first: inside out
  const fs::path dir = scratch("inverted");
  {
    std::ofstream os(dir / "job.inp");
    write_abaqus(os, m);
    os << "*MATERIAL, NAME=M\n*ELASTIC\n1000, 0.3\n*SOLID SECTION, ELSET=EALL, MATERIAL=M\n"
          "*STEP\n*STATIC\n*BOUNDARY\n1, 1, 3\n2, 1, 3\n3, 1, 3\n4, 1, 3\n*CLOAD\n7, 3, 1.0\n*END STEP\n";
  }
  const CcxRun run = run_ccx(dir, "job");
  EXPECT_FALSE(run.ok());
  ASSERT_FALSE(run.problems.empty()) << run.log;
  EXPECT_NE(run.problems.front().find("jacobian"), std::string::npos) << run.problems.front();
}

// ---- Every sample through CalculiX: the decks `mesh` and `deck` write, linear and quadratic,
// plain and with an analysis, run without any error, warning, Jacobian or distortion message,
// and the solutions are finite and in equilibrium.

namespace {

const char* const kFeSamples[] = {"pillow_block_prt2.stl", "housing_t13.stl", "coupling.stl",
                                  "fandisk.stl",           "elephant.stl",    "aortic_arch.stl",
                                  "hip_bone.stl",          "femur.stl",       "conrod_linkrod2.stl"};

// Coarse sizes (model units) for the default suite: 3,600 to 34,000 elements each with main of
// 13 December 14:36 (measured). The element count is not monotonic in the size on these models
// (earlier that day elephant at 0.061 gave 91,000 elements where 0.049 gave 7,900), so a fixed
// table keeps the run short where a target count would not.
double coarse_size(const std::string& sample) {
  static const std::map<std::string, double> sizes = {
      {"pillow_block_prt2.stl", 7.81}, {"housing_t13.stl", 12.0},    {"coupling.stl", 0.0984},
      {"fandisk.stl", 0.0889},         {"elephant.stl", 0.0487},     {"aortic_arch.stl", 0.789},
      {"hip_bone.stl", 10.46},         {"femur.stl", 12.59},         {"conrod_linkrod2.stl", 0.246}};
  return sizes.at(sample);
}

std::string fe_sample_name(const ::testing::TestParamInfo<const char*>& info) {
  return fs::path(info.param).stem().string();
}

// Runs the CLI in dir; output to log. Returns the exit code.
int hexconform_cli(const fs::path& dir, const std::string& args, const std::string& log) {
  const int rc = std::system(("cd '" + dir.string() + "' && '" HC_EXE "' " + args + " > " + log + " 2>&1").c_str());
  return WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
}

// "sample job: N nodes, counts per type, ccx seconds" from the deck text.
std::string fmt_line(const std::string& sample, const std::string& job, const std::string& deck, double secs) {
  std::size_t nodes = 0;
  std::string types;
  for (const auto& b : parse_deck(deck)) {
    if (b.keyword.rfind("*NODE,", 0) == 0 || b.keyword == "*NODE") nodes += b.data.size();
    if (b.keyword.rfind("*ELEMENT", 0) == 0) {
      std::size_t n = 0;
      for (const auto& l : b.data) n += l.empty() || l.back() != ',';
      types += " " + std::to_string(n) + " " + param(b.keyword, "TYPE");
    }
  }
  char t[32];
  std::snprintf(t, sizeof t, "%.1f", secs);
  return sample + " " + job + ": " + std::to_string(nodes) + " nodes," + types + ", ccx " + t + " s";
}

Vec3 json_vec(const nlohmann::json& j) { return {j[0].get<double>(), j[1].get<double>(), j[2].get<double>()}; }

// The resultant of a uniform pressure p on a deck's surface, from the deck alone (nodes, element
// records, element sets, *SURFACE lines, the Abaqus manual's face tables): -p times the vector
// area of every face. A face's vector area depends only on its boundary curve, (1/2) closed
// integral of x cross dx, and a quadratic face's edges are parabolas through corner, mid-edge
// node, corner, for which Simpson's rule is exact.
Vec3 pressure_resultant(const std::string& text, const std::string& surface, double p) {
  std::map<long long, Vec3> xyz;
  std::map<long long, std::pair<std::string, std::vector<long long>>> elems;
  std::map<std::string, std::vector<long long>> elsets;
  std::vector<std::pair<std::string, int>> faces;  // (element set, label)
  for (const auto& b : parse_deck(text)) {
    if (b.keyword.rfind("*NODE,", 0) == 0) {
      for (const auto& l : b.data) {
        std::string t = l;
        std::replace(t.begin(), t.end(), ',', ' ');
        std::istringstream ls(t);
        long long n;
        Vec3 x;
        ls >> n >> x.x >> x.y >> x.z;
        xyz[n] = x;
      }
    } else if (b.keyword.rfind("*ELEMENT", 0) == 0) {
      std::string rec;
      for (const auto& l : b.data) {
        rec += l;
        if (!l.empty() && l.back() == ',') continue;
        const auto v = ints({rec});
        elems[v[0]] = {param(b.keyword, "TYPE"), std::vector<long long>(v.begin() + 1, v.end())};
        rec.clear();
      }
    } else if (b.keyword.rfind("*ELSET", 0) == 0) {
      for (long long e : ints(b.data)) elsets[param(b.keyword, "ELSET")].push_back(e);
    } else if (b.keyword.rfind("*SURFACE", 0) == 0 && param(b.keyword, "NAME") == surface) {
      for (const auto& l : b.data) {
        const auto c = l.find(", S");
        faces.push_back({l.substr(0, c), std::stoi(l.substr(c + 3))});
      }
    }
  }
  Vec3 area{};
  for (const auto& [set, label] : faces)
    for (long long e : elsets.at(set)) {
      const auto& [type, nodes] = elems.at(e);
      const auto& c = kAbaqusFaces.at(linear_name(type)).at(label - 1);
      for (std::size_t i = 0; i < c.size(); ++i) {
        const int a = c[i], b = c[(i + 1) % c.size()];
        const Vec3 x0 = xyz.at(nodes[a - 1]), x1 = xyz.at(nodes[b - 1]);
        Vec3 xm = (x0 + x1) * 0.5;  // straight edge
        if (kAbaqusMidEdges.count(type))
          for (const auto& [mid, ends] : kAbaqusMidEdges.at(type))
            if ((ends.first == a && ends.second == b) || (ends.first == b && ends.second == a)) xm = xyz.at(nodes[mid - 1]);
        // x(t) = x0 (1-t)(1-2t) + 4 xm t(1-t) + x1 t(2t-1); x cross x' at t = 0, 1/2, 1.
        const Vec3 d0 = xm * 4 - x0 * 3 - x1, dm = x1 - x0, d1 = x0 + x1 * 3 - xm * 4;
        area += (cross(x0, d0) + cross(xm, dm) * 4 + cross(x1, d1)) * (0.5 / 6);
      }
    }
  return area * -p;
}

// The node sets of a deck by name.
std::map<std::string, std::set<long long>> deck_nsets(const std::string& deck) {
  std::map<std::string, std::set<long long>> out;
  for (const auto& b : parse_deck(deck))
    if (b.keyword.rfind("*NSET", 0) == 0 && b.keyword.find("GENERATE") == std::string::npos)
      for (long long n : ints(b.data)) out[param(b.keyword, "NSET")].insert(n);
  return out;
}

// The analysis of a sample: the largest patch held and, under a pressure p, the patch farthest
// from it among those of at least 0.5% of the boundary area that share no node with it (a load on
// held nodes would bypass the reactions). Where no such patch exists (smooth organic models are
// one patch), the boundary faces in the lowest and highest 10% along the longest box axis.
nlohmann::json sample_analysis(const nlohmann::json& surfaces, const std::map<std::string, std::set<long long>>& nsets,
                               const BoundingBox& box, double p) {
  double boundary = 0;
  const nlohmann::json* held = nullptr;
  for (const auto& s : surfaces) {
    if (s["kind"] == "boundary") boundary = s["area"].get<double>();
    if (s["kind"] == "patch" && (!held || s["area"].get<double>() > (*held)["area"].get<double>())) held = &s;
  }
  const nlohmann::json* loaded = nullptr;
  double far = -1;
  if (held) {
    const auto& hn = nsets.at((*held)["name"].get<std::string>());
    for (const auto& s : surfaces) {
      if (s["kind"] != "patch" || &s == held || s["area"].get<double>() < 0.005 * boundary) continue;
      const auto& sn = nsets.at(s["name"].get<std::string>());
      if (std::any_of(sn.begin(), sn.end(), [&](long long n) { return hn.count(n) > 0; })) continue;
      const double d = norm(json_vec(s["centroid"]) - json_vec((*held)["centroid"]));
      if (d > far) far = d, loaded = &s;
    }
  }
  nlohmann::json a = {{"title", "sweep"},
                      {"material", {{"name", "STEEL"}, {"E", 210000.0}, {"nu", 0.3}}},
                      {"output", {{"frd", false}, {"print_u", true}, {"print_reactions", true}}}};
  std::string fixed = "HELD", load = "LOAD";
  if (loaded) {
    fixed = (*held)["name"].get<std::string>();
    load = (*loaded)["name"].get<std::string>();
  } else {
    const Vec3 ext = box.max - box.min;
    const int ax = ext.x >= ext.y && ext.x >= ext.z ? 0 : ext.y >= ext.z ? 1 : 2;
    Vec3 lo = box.min, hi = box.max, n{};
    lo[ax] += 0.1 * ext[ax];
    hi[ax] -= 0.1 * ext[ax];
    n[ax] = 1;
    auto half = [](const Vec3& pt, const Vec3& nr) {
      return nlohmann::json{{"from", "BOUNDARY"},
                            {"half_space", {{"point", {pt.x, pt.y, pt.z}}, {"normal", {nr.x, nr.y, nr.z}}}}};
    };
    a["surfaces"]["HELD"] = half(lo, n * -1.0);
    a["surfaces"]["LOAD"] = half(hi, n);
  }
  a["fixed"] = {{{"surface", fixed}}};
  a["pressure"] = {{{"surface", load}, {"value", p}}};
  return a;
}

// One sample: meshed by `mesh` at size h; decks: mesh-written order 1
// (plain), deck-written order 2 (plain), deck-written order 1 with the analysis, mesh-written order
// 2 with the analysis. Every deck goes through ccx.
// size 0: the mesher's default.
void sweep_sample(const std::string& sample, double h, const std::string& tag) {
  const fs::path stl = fs::path(HC_SAMPLES) / sample;
  const fs::path dir = scratch(tag + "_" + fs::path(sample).stem().string());
  const std::string size = (h > 0 ? " --size " + std::to_string(h) : std::string()) + " -q";
  const std::string s = "'" + stl.string() + "'";
  ASSERT_EQ(hexconform_cli(dir, "mesh " + s + " -o m.vtu -o mesh_o1.inp" + size, "mesh1.log"), 0) << slurp(dir / "mesh1.log");
  ASSERT_EQ(hexconform_cli(dir, "deck m.vtu --surface " + s + " --order 2 -o deck_o2.inp --surfaces-json s.json", "deck2.log"), 0)
      << slurp(dir / "deck2.log");
  const BoundingBox box = bounding_box(read_mesh(dir / "m.vtu").nodes);
  const double diag = norm(box.max - box.min);
  const double p = 1.0;
  const nlohmann::json a = sample_analysis(nlohmann::json::parse(slurp(dir / "s.json"))["surfaces"],
                                           deck_nsets(slurp(dir / "deck_o2.inp")), box, p);
  const std::string held = a["fixed"][0]["surface"], loaded = a["pressure"][0]["surface"];
  std::cout << "[ sweep ] " << sample << ": size " << (h > 0 ? std::to_string(h) : "default") << ", " << held << " held, " << loaded << " under pressure\n";
  std::ofstream(dir / "a.json") << a.dump(1);
  ASSERT_EQ(hexconform_cli(dir, "deck m.vtu --surface " + s + " --analysis a.json -o deck_a_o1.inp --surfaces-json sa.json",
                           "deck3.log"),
            0)
      << slurp(dir / "deck3.log");
  double load_area = 0;
  const auto sa = nlohmann::json::parse(slurp(dir / "sa.json"));
  for (const auto& f : sa["surfaces"])
    if (f["name"] == loaded) load_area = f["area"].get<double>();
  ASSERT_GT(load_area, 0);
  ASSERT_EQ(hexconform_cli(dir, "mesh " + s + " -o m2.vtu -o mesh_a_o2.inp --order 2 --analysis a.json" + size, "mesh4.log"), 0)
      << slurp(dir / "mesh4.log");
  for (const std::string job : {"mesh_o1", "deck_o2", "deck_a_o1", "mesh_a_o2"}) {
    const std::string text = slurp(dir / (job + ".inp"));
    check_deck(text);
    const auto t0 = std::chrono::steady_clock::now();
    const CcxRun run = run_ccx(dir, job);
    const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    EXPECT_EQ(run.exit_code, 0) << sample << " " << job;
    for (const auto& line : run.problems) ADD_FAILURE() << sample << " " << job << ": ccx: " << line;
    std::string summary = fmt_line(sample, job, text, secs);
    if (job.find("_a_") != std::string::npos) {
      const std::string dat = slurp(run.dat);
      const auto u = dat_block(dat, "displacements", "NALL");
      const auto rf = dat_block(dat, "total force", held);
      double umax = 0;
      bool finite = !u.empty();
      for (const auto& r : u) {
        if (r.size() != 4) finite = false;
        for (double x : r) finite = finite && std::isfinite(x);
        if (r.size() == 4) umax = std::max(umax, std::sqrt(r[1] * r[1] + r[2] * r[2] + r[3] * r[3]));
      }
      EXPECT_TRUE(finite) << sample << " " << job << ": displacements missing or not finite";
      EXPECT_GT(umax, 0) << sample << " " << job;
      EXPECT_LT(umax, 0.1 * diag) << sample << " " << job << ": implausibly large displacement";
      // Equilibrium: ccx's reaction total of the held set (the force the body puts on its support,
      // summed from the internal forces there) equals the pressure's resultant on the body.
      ASSERT_EQ(rf.size(), 1u) << sample << " " << job << ": no reaction totals";
      const Vec3 r{rf[0][0], rf[0][1], rf[0][2]};
      const Vec3 load = pressure_resultant(text, loaded, p);
      // ccx prints 7 digits.
      const double tol = 1e-5 * (norm(load) + p * load_area);
      EXPECT_LT(norm(r - load), tol) << sample << " " << job << ": reaction (" << r.x << ", " << r.y << ", " << r.z
                                     << ") vs load (" << load.x << ", " << load.y << ", " << load.z << ")";
      summary += ", max |u| " + std::to_string(umax);
    }
    std::cout << "[ sweep ] " << summary << (run.ok() ? "" : "  CCX PROBLEMS") << "\n";
  }
}

}  // namespace

class CcxSamples : public ::testing::TestWithParam<const char*> {};

// Coarse meshes so that the default suite stays short (about 2 minutes for the nine).
TEST_P(CcxSamples, Coarse) { sweep_sample(GetParam(), coarse_size(GetParam()), "sweep"); }

// The mesher's default size (about 100,000 elements; quadratic solves take minutes and up to 5 GB
// each): run by tests/scripts/fe.cmake with HC_FULL=1 (LABELS full); skipped otherwise.
TEST_P(CcxSamples, DefaultSize) {
  if (!std::getenv("HC_FULL")) GTEST_SKIP() << "HC_FULL not set";
  sweep_sample(GetParam(), 0, "sweep_full");
}

INSTANTIATE_TEST_SUITE_P(Samples, CcxSamples, ::testing::ValuesIn(kFeSamples), fe_sample_name);
