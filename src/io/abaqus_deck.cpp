#include "io/abaqus_deck.h"

#include <algorithm>
#include <cctype>
#include <map>
#include <set>

#include <Eigen/Dense>
#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "io/abaqus.h"
#include "mesh/boundary_patches.h"
#include "mesh/face_loads.h"
#include "mesh/surface_projector.h"
#include "util/atomic_file.h"
#include "util/error.h"

namespace hc {
namespace {

// Data lines within every reader's limits: at most 16 entries and 132 characters.
class ListWriter {
 public:
  explicit ListWriter(std::ostream& os) : os_(os) {}
  ~ListWriter() { flush(); }
  void add(const std::string& item) {
    if (n_ == 16 || (n_ > 0 && line_.size() + 2 + item.size() > 132)) flush();
    if (n_ > 0) line_ += ", ";
    line_ += item;
    ++n_;
  }
  void add(long long v) { add(std::to_string(v)); }
  void flush() {
    if (n_ == 0) return;
    os_ << line_ << '\n';
    line_.clear();
    n_ = 0;
  }

 private:
  std::ostream& os_;
  std::string line_;
  int n_ = 0;
};

std::string num(double v) { return fmt::format("{:.9g}", v); }
std::string vec(const Vec3& v) { return fmt::format("({:.6g}, {:.6g}, {:.6g})", v.x, v.y, v.z); }

struct NamedFaces {
  std::string name, kind, solid;
  std::vector<ElementFace> faces;
};

FeSurfaceSummary summarise(const Mesh& m, const NamedFaces& s, const std::vector<std::int32_t>& nodes) {
  FeSurfaceSummary r;
  r.name = s.name;
  r.kind = s.kind;
  r.solid = s.solid;
  r.faces = s.faces.size();
  r.nodes = nodes.size();
  for (const ElementFace& f : s.faces) {
    const double a = face_area(f, m.nodes);
    r.area += a;
    r.centroid += face_centroid(f, m.nodes) * a;
    r.mean_normal += normalized(face_normal(f, m.nodes)) * a;
    for (int i = 0; i < f.size; ++i) r.box.add(m.nodes[f.nodes[i]]);
  }
  if (r.area > 0) {
    r.centroid /= r.area;
    r.mean_normal /= r.area;
  }
  r.cylinder = fit_cylinder(m, s.faces);
  return r;
}

std::vector<std::int32_t> surface_nodes(const Mesh& m, const std::vector<ElementFace>& faces) {
  std::vector<std::int32_t> nodes;
  for (const ElementFace& f : faces)
    for (std::int32_t n : face_all_nodes(m, f)) nodes.push_back(n);
  std::sort(nodes.begin(), nodes.end());
  nodes.erase(std::unique(nodes.begin(), nodes.end()), nodes.end());
  return nodes;
}

// *NSET, per-label *ELSET and *SURFACE of one face set, preceded by a comment that lets the
// analyst recognise it.
void write_face_set(std::ostream& os, const Mesh& m, const NamedFaces& s, const FeSurfaceSummary& sum,
                    const std::vector<std::int32_t>& nodes) {
  os << "** " << s.kind << ' ' << s.name << (s.solid.empty() ? "" : " (solid " + s.solid + ")") << ": "
     << sum.faces << " faces, " << sum.nodes << " nodes, area " << num(sum.area) << '\n';
  os << "**   centroid " << vec(sum.centroid) << ", mean normal " << vec(sum.mean_normal) << '\n';
  os << "**   box " << vec(sum.box.min) << " .. " << vec(sum.box.max) << '\n';
  if (sum.cylinder.valid && sum.cylinder.rms < 0.05 * sum.cylinder.radius)
    os << "**   cylinder " << (sum.cylinder.hole ? "(hole)" : "(boss)") << " radius " << num(sum.cylinder.radius)
       << ", axis " << vec(sum.cylinder.axis) << " through " << vec(sum.cylinder.point) << '\n';
  os << "*NSET, NSET=" << s.name << '\n';
  {
    ListWriter w(os);
    for (std::int32_t n : nodes) w.add(static_cast<long long>(n) + 1);
  }
  std::map<int, std::vector<long long>> by_label;  // face label -> element numbers
  for (const ElementFace& f : s.faces) by_label[f.local + 1].push_back(static_cast<long long>(m.global_id(f.elem)) + 1);
  for (auto& [label, elems] : by_label) {
    std::sort(elems.begin(), elems.end());
    os << "*ELSET, ELSET=" << s.name << "_S" << label << '\n';
    ListWriter w(os);
    for (long long e : elems) w.add(e);
  }
  os << "*SURFACE, NAME=" << s.name << ", TYPE=ELEMENT\n";
  for (const auto& [label, elems] : by_label) os << s.name << "_S" << label << ", S" << label << '\n';
}

bool passes(const FeSurfaceDef& d, const Mesh& m, const ElementFace& f) {
  const Vec3 c = face_centroid(f, m.nodes);
  if (d.box) {
    const auto& [lo, hi] = *d.box;
    for (int a = 0; a < 3; ++a)
      if (c[a] < lo[a] || c[a] > hi[a]) return false;
  }
  if (d.half_space && dot(c - (*d.half_space)[0], (*d.half_space)[1]) < 0) return false;
  if (d.normal && dot(normalized(face_normal(f, m.nodes)), normalized(*d.normal)) < d.normal_min_cos) return false;
  return true;
}

std::string dof_range(int a, int b) { return std::to_string(a) + ", " + std::to_string(b); }

void write_step(std::ostream& os, const Mesh& m, const FeAnalysis& a, const std::map<std::string, std::size_t>& index,
                const std::vector<NamedFaces>& sets) {
  auto find = [&](const std::string& name) -> const NamedFaces& {
    const auto it = index.find(name);
    if (it == index.end()) throw Error(ErrorKind::Internal, "deck: surface " + name + " vanished");
    return sets[it->second];
  };
  const std::string mat = to_abaqus_name(a.material.name);
  os << "**\n** Material and section\n**\n";
  os << "*MATERIAL, NAME=" << mat << "\n*ELASTIC\n" << num(a.material.E) << ", " << num(a.material.nu) << '\n';
  if (a.material.density) os << "*DENSITY\n" << num(*a.material.density) << '\n';
  os << "*SOLID SECTION, ELSET=EALL, MATERIAL=" << mat << '\n';
  os << "**\n** Linear static step\n**\n*STEP\n*STATIC\n";
  if (!a.fixed.empty()) {
    os << "*BOUNDARY\n";
    for (const FeFixed& f : a.fixed) {
      std::vector<int> d = f.dofs;
      std::sort(d.begin(), d.end());
      d.erase(std::unique(d.begin(), d.end()), d.end());
      // Consecutive dofs as one range line.
      for (std::size_t i = 0; i < d.size();) {
        std::size_t j = i;
        while (j + 1 < d.size() && d[j + 1] == d[j] + 1) ++j;
        os << f.surface << ", " << dof_range(d[i], d[j]);
        if (f.value != 0) os << ", " << num(f.value);
        os << '\n';
        i = j + 1;
      }
    }
  }
  if (!a.pressure.empty()) {
    os << "*DLOAD\n";
    for (const FePressure& p : a.pressure) {
      std::set<int> labels;
      for (const ElementFace& f : find(p.surface).faces) labels.insert(f.local + 1);
      for (int l : labels) os << p.surface << "_S" << l << ", P" << l << ", " << num(p.value) << '\n';
    }
  }
  if (!a.force.empty()) {
    os << "*CLOAD\n";
    for (const FeForce& f : a.force) {
      os << "** force " << vec(f.total) << " on " << f.surface << " as a uniform traction (consistent nodal forces)\n";
      for (const auto& [node, F] : consistent_nodal_forces(m, find(f.surface).faces, f.total))
        for (int d = 0; d < 3; ++d)
          if (F[d] != 0) os << node + 1 << ", " << d + 1 << ", " << num(F[d]) << '\n';
    }
  }
  if (a.frd) os << "*NODE FILE\nU\n*EL FILE\nS\n";
  for (const std::string& set : a.print_u) os << "*NODE PRINT, NSET=" << set << "\nU\n";
  if (a.print_s) os << "*EL PRINT, ELSET=EALL\nS\n";
  if (a.print_reactions) {
    std::set<std::string> done;
    for (const FeFixed& f : a.fixed)
      if (done.insert(f.surface).second) os << "*NODE PRINT, NSET=" << f.surface << ", TOTALS=ONLY\nRF\n";
  }
  os << "*END STEP\n";
}

}  // namespace

FeSurfaceSummary::Cylinder fit_cylinder(const Mesh& m, const std::vector<ElementFace>& faces) {
  FeSurfaceSummary::Cylinder cyl;
  Eigen::Matrix3d M = Eigen::Matrix3d::Zero();
  double total = 0, height = 0;
  // Corner nodes (on the surface, unlike the centroids of chords) with their face's normal.
  std::vector<std::pair<Vec3, Vec3>> cn;  // point, unit normal
  std::vector<double> area;
  for (const ElementFace& f : faces) {
    const Vec3 n = normalized(face_normal(f, m.nodes));
    const double a = face_area(f, m.nodes);
    if (!(a > 0)) continue;
    const Eigen::Vector3d e(n.x, n.y, n.z);
    M += a * e * e.transpose();
    for (int i = 0; i < f.size; ++i) {
      cn.emplace_back(m.nodes[f.nodes[i]], n);
      area.push_back(a / f.size);
    }
    total += a;
  }
  if (cn.size() < 3 || !(total > 0)) return cyl;
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(M / total);
  // Eigenvalues ascending: a cylinder has one near zero (the axis) and two that share the rest.
  if (es.eigenvalues()[1] < 0.05) return cyl;  // planar or nearly: no axis
  const Eigen::Vector3d ax = es.eigenvectors().col(0);
  cyl.axis = normalized(Vec3{ax[0], ax[1], ax[2]});
  const Vec3 u = normalized(std::abs(cyl.axis.x) < 0.9 ? cross(cyl.axis, {1, 0, 0}) : cross(cyl.axis, {0, 1, 0}));
  const Vec3 v = cross(cyl.axis, u);
  // Unknowns (px, py, rho): centroid_2d = p + rho * normal_2d; rho < 0 for a hole.
  Eigen::Matrix3d A = Eigen::Matrix3d::Zero();
  Eigen::Vector3d b = Eigen::Vector3d::Zero();
  for (std::size_t i = 0; i < cn.size(); ++i) {
    const auto& [c, n] = cn[i];
    double nx = dot(n, u), ny = dot(n, v);
    const double len = std::hypot(nx, ny);
    if (len < 1e-6) continue;
    nx /= len;
    ny /= len;
    const double cx = dot(c, u), cy = dot(c, v);
    Eigen::Matrix<double, 2, 3> J;
    J << 1, 0, nx, 0, 1, ny;
    A += area[i] * J.transpose() * J;
    b += area[i] * J.transpose() * Eigen::Vector2d(cx, cy);
    height += area[i] * dot(c, cyl.axis);
  }
  if (std::abs(A.determinant()) < 1e-300) return cyl;
  const Eigen::Vector3d x = A.ldlt().solve(b);
  double res = 0;
  for (std::size_t i = 0; i < cn.size(); ++i) {
    const auto& [c, n] = cn[i];
    // Distance of the point from the axis, against the radius.
    const double dx = dot(c, u) - x[0], dy = dot(c, v) - x[1];
    res += area[i] * std::pow(std::hypot(dx, dy) - std::abs(x[2]), 2);
  }
  cyl.valid = true;
  cyl.radius = std::abs(x[2]);
  cyl.hole = x[2] < 0;
  cyl.rms = std::sqrt(res / total);
  cyl.point = u * x[0] + v * x[1] + cyl.axis * (height / total);
  return cyl;
}

bool is_abaqus_name(const std::string& s) {
  if (s.empty() || s.size() > 80 || !std::isalpha(static_cast<unsigned char>(s[0]))) return false;
  return std::all_of(s.begin(), s.end(), [](char c) { return std::isalnum(static_cast<unsigned char>(c)) || c == '_'; });
}

std::string to_abaqus_name(const std::string& s, std::size_t max_len) {
  std::string r;
  for (char c : s) r += (std::isalnum(static_cast<unsigned char>(c)) || c == '_') ? c : '_';
  if (r.empty() || !std::isalpha(static_cast<unsigned char>(r[0]))) r = "S" + r;
  if (r.size() > max_len) r.resize(max_len);
  return r;
}

FeDeckReport write_fe_deck(std::ostream& os, const Mesh& input, const FeDeckOptions& opt) {
  if (opt.order != 1 && opt.order != 2)
    throw Error(ErrorKind::BadInput, "element order must be 1 or 2, not " + std::to_string(opt.order));
  for (const auto& b : input.blocks)
    if (b.type == ElemType::Pyramid5 && b.size() > 0)
      throw Error(ErrorKind::BadInput,
                  "the mesh has " + std::to_string(b.size()) + " pyramids: CalculiX has no pyramid element", {},
                  "convert it to a conformal mesh of hexes, prisms and tets first");
  if (input.num_elements() == 0) throw Error(ErrorKind::BadInput, "the mesh has no elements");

  FeDeckReport rep;
  Mesh quad;
  const Mesh* mp = &input;
  bool any_linear = false;
  for (const auto& b : input.blocks) any_linear |= b.size() > 0 && !is_quadratic(b.type);
  if (opt.order == 2 && any_linear) {
    QuadraticOptions qo;
    std::unique_ptr<SurfaceProjector> proj;
    if (opt.surface) {
      proj = std::make_unique<SurfaceProjector>(*opt.surface);
      qo.boundary_midpoint = project_to_surface(input, *proj, opt.feature_angle_deg);
    }
    quad = make_quadratic(input, qo, &rep.quadratic);
    mp = &quad;
  }
  const Mesh& m = *mp;

  // Face sets: BOUNDARY, patches, solids, then the analysis' own surfaces.
  std::vector<NamedFaces> sets;
  std::map<std::string, std::size_t> index;  // upper-case name -> position (Abaqus names ignore case)
  auto upper = [](std::string s) {
    for (char& c : s) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
    return s;
  };
  auto add_set = [&](NamedFaces s) {
    const std::string key = upper(s.name);
    if (index.count(key))
      throw Error(ErrorKind::BadInput, "surface name " + s.name + " is used twice", {},
                  "names ignore case; BOUNDARY, P<k> and the STL solid names are taken");
    index[key] = sets.size();
    sets.push_back(std::move(s));
  };
  PatchOptions po;
  po.feature_angle_deg = opt.feature_angle_deg;
  po.surface = opt.surface;
  const std::vector<BoundaryPatch> patches = boundary_patches(m, po);
  {
    NamedFaces all{"BOUNDARY", "boundary", "", {}};
    for (const auto& p : patches) all.faces.insert(all.faces.end(), p.faces.begin(), p.faces.end());
    add_set(std::move(all));
  }
  std::map<std::string, std::vector<ElementFace>> by_solid;
  for (const auto& p : patches) {
    add_set({p.name, "patch", p.solid, p.faces});
    if (!p.solid.empty()) by_solid[p.solid].insert(by_solid[p.solid].end(), p.faces.begin(), p.faces.end());
  }
  for (auto& [solid, faces] : by_solid) {
    std::string name = to_abaqus_name(solid, 60);
    if (index.count(upper(name))) name += "_SOLID";
    add_set({name, "solid", solid, std::move(faces)});
  }
  if (opt.analysis) {
    auto lookup = [&](const std::string& name, const std::string& what) -> std::size_t {
      const auto it = index.find(upper(name));
      if (it == index.end()) {
        std::string known;
        for (const auto& s : sets) known += (known.empty() ? "" : ", ") + s.name;
        if (known.size() > 400) known = known.substr(0, 400) + " ...";
        throw Error(ErrorKind::BadInput, what + ": no surface named \"" + name + "\"", {}, "known: " + known);
      }
      return it->second;
    };
    for (const FeSurfaceDef& d : opt.analysis->surfaces) {
      if (!is_abaqus_name(d.name) || d.name.size() > 76)
        throw Error(ErrorKind::BadInput, "surface name \"" + d.name + "\" is not a valid Abaqus name", {},
                    "a letter, then letters, digits or '_', at most 76 characters");
      NamedFaces s{d.name, "analysis", "", {}};
      std::set<FaceKey> seen;
      for (const std::string& from : d.from)
        for (const ElementFace& f : sets[lookup(from, "surfaces." + d.name)].faces)
          if (passes(d, m, f) && seen.insert(face_key(f)).second) s.faces.push_back(f);
      if (s.faces.empty())
        throw Error(ErrorKind::BadInput, "surfaces." + d.name + " selects no face", {},
                    "check its filters against the surface list (hexconform deck prints it)");
      add_set(std::move(s));
    }
    const FeAnalysis& a = *opt.analysis;
    for (const auto& f : a.fixed) lookup(f.surface, "fixed");
    for (const auto& p : a.pressure) lookup(p.surface, "pressure");
    for (const auto& f : a.force) lookup(f.surface, "force");
    for (const auto& n : a.print_u)
      if (upper(n) != "NALL") lookup(n, "output.print_u");
  }

  // The mesh itself, then the sets.
  AbaqusWriteOptions wo;  // NALL and EALL come from here
  wo.heading = opt.heading;
  if (opt.analysis && !opt.analysis->title.empty()) wo.heading = opt.analysis->title + ": " + wo.heading;
  write_abaqus(os, m, wo);
  for (const std::string& c : opt.comments) os << "** " << c << '\n';

  rep.nodes = m.nodes.size();
  rep.elements = m.num_elements();
  for (const auto& b : m.blocks)
    if (b.size() > 0) rep.element_counts.emplace_back(b.type, b.size());
  os << "**\n** Sets for loads and supports: one node set and one element-face surface of the same\n"
        "** name per face set (face labels S1..Sn as in the Abaqus manual, by node set).\n**\n";
  for (const NamedFaces& s : sets) {
    const auto nodes = surface_nodes(m, s.faces);
    FeSurfaceSummary sum = summarise(m, s, nodes);
    write_face_set(os, m, s, sum, nodes);
    rep.surfaces.push_back(std::move(sum));
  }
  if (opt.analysis) write_step(os, m, *opt.analysis, index, sets);
  return rep;
}

FeDeckReport write_fe_deck(const std::filesystem::path& path, const Mesh& mesh, const FeDeckOptions& opt) {
  FeDeckReport rep;
  write_atomically(path, [&](std::ostream& os) { rep = write_fe_deck(os, mesh, opt); });
  return rep;
}

void print_deck_report(std::ostream& os, const FeDeckReport& r) {
  os << "deck: " << r.nodes << " nodes, " << r.elements << " elements (";
  for (std::size_t i = 0; i < r.element_counts.size(); ++i)
    os << (i ? ", " : "") << r.element_counts[i].second << " " << abaqus_element_name(r.element_counts[i].first);
  os << ")\n";
  if (r.quadratic.new_nodes > 0)
    os << "quadratic: " << r.quadratic.new_nodes << " mid-edge nodes, " << r.quadratic.moved << " of "
       << r.quadratic.boundary_edges << " boundary ones moved onto the surface (largest move "
       << num(r.quadratic.max_move) << "), " << r.quadratic.kept_straight + r.quadratic.reverted
       << " kept straight (" << r.quadratic.reverted << " to keep elements from folding)\n";
  os << "surfaces (node set and element-face surface of the same name):\n";
  os << fmt::format("  {:<12} {:>8} {:>8} {:>12}  {:<32} {}\n", "name", "faces", "nodes", "area", "centroid",
                    "mean normal");
  for (const auto& s : r.surfaces)
    os << fmt::format("  {:<12} {:>8} {:>8} {:>12.6g}  {:<32} {}{}\n", s.name, s.faces, s.nodes, s.area,
                      vec(s.centroid), vec(s.mean_normal),
                      s.kind == "patch" ? (s.solid.empty() ? "" : "  solid " + s.solid) : "  (" + s.kind + ")");
}

nlohmann::json to_json(const FeDeckReport& r) {
  nlohmann::json j;
  j["nodes"] = r.nodes;
  j["elements"] = r.elements;
  for (const auto& [t, n] : r.element_counts) j["element_counts"][to_string(t)] = n;
  auto v = [](const Vec3& p) { return nlohmann::json::array({p.x, p.y, p.z}); };
  j["surfaces"] = nlohmann::json::array();
  for (const auto& s : r.surfaces)
    j["surfaces"].push_back({{"name", s.name}, {"kind", s.kind}, {"solid", s.solid}, {"faces", s.faces},
                             {"nodes", s.nodes}, {"area", s.area}, {"centroid", v(s.centroid)},
                             {"mean_normal", v(s.mean_normal)}, {"box_min", v(s.box.min)}, {"box_max", v(s.box.max)}});
  for (std::size_t i = 0; i < r.surfaces.size(); ++i) {
    const auto& c = r.surfaces[i].cylinder;
    if (c.valid)
      j["surfaces"][i]["cylinder"] = {{"axis", v(c.axis)}, {"point", v(c.point)}, {"radius", c.radius},
                                      {"hole", c.hole}, {"rms", c.rms}};
  }
  return j;
}

}  // namespace hc
