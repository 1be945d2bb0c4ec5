// Abaqus .inp: write the mesh part of a deck; read *NODE / *ELEMENT (C3D4/6/8/10/15/20 and their
// variants), region sets REGION_<r>, other keywords skipped. Keywords are case-insensitive.
#include "io/abaqus.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <map>
#include <string_view>

#include <fmt/format.h>

#include "io/formats.h"
#include "io/out_buffer.h"
#include "io/text_reader.h"
#include "util/error.h"

namespace hc {

const char* abaqus_element_name(ElemType t) {
  switch (t) {
    case ElemType::Tet4: return "C3D4";
    case ElemType::Prism6: return "C3D6";
    case ElemType::Hex8: return "C3D8";
    case ElemType::Tet10: return "C3D10";
    case ElemType::Prism15: return "C3D15";
    case ElemType::Hex20: return "C3D20";
    case ElemType::Pyramid5: break;
  }
  throw Error(ErrorKind::BadInput, "Abaqus/CalculiX decks cannot hold pyramid5 elements",
              Location{}, "CalculiX has no pyramid element; convert pyramids first or write .msh/.vtu");
}

std::string abaqus_region_set(std::int32_t r) { return fmt::format("REGION_{}", r); }

namespace {

// Writes a list of integers, at most per_line per data line, comma separated.
class ListWriter {
 public:
  ListWriter(io::OutBuffer& out, int per_line, bool spaced) : out_(out), per_line_(per_line), spaced_(spaced) {}
  void add(std::int64_t v) {
    if (n_ == per_line_) {
      out_.print(",\n");
      n_ = 0;
    }
    if (n_) out_.write(", ", spaced_ ? 2 : 1);
    out_.print("{}", v);
    ++n_;
  }
  void end() {
    if (n_) out_.put('\n');
    n_ = 0;
  }

 private:
  io::OutBuffer& out_;
  int per_line_;
  bool spaced_;
  int n_ = 0;
};

// Entries per line (16 at most) and separator so that a line of the widest ids stays within 132
// characters: ", " up to 6-digit ids, "," beyond.
struct LineLayout {
  int per_line;
  bool spaced;
};
LineLayout line_layout(std::size_t max_id) {
  const int digits = static_cast<int>(fmt::formatted_size("{}", max_id));
  if (16 * (digits + 2) <= 132) return {16, true};
  return {std::clamp(132 / (digits + 1), 1, 16), false};
}

// A coordinate in at most 20 characters: CalculiX reads every field of a data line as Fortran
// F20.0, cutting longer ones (the shortest exact form of -4.850967675798859e-05 has 22 characters
// and ccx refuses the node). Exact where it fits, else the most significant digits that fit (14+).
std::string_view coordinate(double v, char (&buf)[32]) {
  auto r = fmt::format_to_n(buf, sizeof buf, "{}", v);
  for (int digits = 16; r.size > 20 && digits >= 10; --digits) r = fmt::format_to_n(buf, sizeof buf, "{:.{}g}", v, digits);
  return {buf, std::min<std::size_t>(r.size, sizeof buf)};
}

}  // namespace

void write_abaqus(std::ostream& os, const Mesh& m, const AbaqusWriteOptions& opt) {
  for (const auto& b : m.blocks)
    if (b.size()) abaqus_element_name(b.type);  // refuses pyramids before writing anything
  io::OutBuffer out(os);
  std::string heading = opt.heading;
  std::replace(heading.begin(), heading.end(), '\n', ' ');
  out.print("*HEADING\n{}\n*NODE, NSET=NALL\n", heading.substr(0, 120));
  for (std::size_t i = 0; i < m.nodes.size(); ++i) {
    const auto& p = m.nodes[i];
    char bx[32], by[32], bz[32];
    out.print("{}, {}, {}, {}\n", i + 1, coordinate(p.x, bx), coordinate(p.y, by), coordinate(p.z, bz));
  }
  const std::size_t ne = m.num_elements();
  const LineLayout lay = line_layout(std::max(ne, m.nodes.size()));
  std::size_t gid = 1;
  std::vector<std::string> type_sets;
  for (const auto& b : m.blocks) {
    if (!b.size()) continue;
    const char* nm = abaqus_element_name(b.type);
    if (opt.type_elsets) {
      type_sets.push_back(fmt::format("E{}", nm));
      out.print("*ELEMENT, TYPE={}, ELSET=E{}\n", nm, nm);
    } else {
      out.print("*ELEMENT, TYPE={}\n", nm);
    }
    ListWriter lw(out, lay.per_line, lay.spaced);
    for (std::size_t i = 0; i < b.size(); ++i, ++gid) {
      lw.add(static_cast<std::int64_t>(gid));
      for (auto v : b.element(i)) lw.add(v + 1);
      lw.end();
    }
  }
  if (opt.type_elsets && !type_sets.empty()) {
    out.print("*ELSET, ELSET=EALL\n");
    for (std::size_t i = 0; i < type_sets.size(); ++i) out.print("{}{}", type_sets[i], i + 1 < type_sets.size() ? ", " : "\n");
  }
  if (opt.region_elsets && m.has_regions()) {
    std::map<std::int32_t, std::vector<std::size_t>> sets;
    std::size_t g = 1;
    for (const auto& b : m.blocks)
      for (std::size_t i = 0; i < b.size(); ++i, ++g) sets[b.region.empty() ? 0 : b.region[i]].push_back(g);
    for (const auto& [r, ids] : sets) {
      out.print("*ELSET, ELSET={}\n", abaqus_region_set(r));
      ListWriter lw(out, lay.per_line, lay.spaced);
      for (auto id : ids) lw.add(static_cast<std::int64_t>(id));
      lw.end();
    }
  }
}

namespace io {

namespace {

std::string_view trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t' || s.back() == '\r')) s.remove_suffix(1);
  return s;
}

// Splits a data line at commas (empty trailing field after a final comma dropped).
void split(std::string_view line, std::vector<std::string_view>& out) {
  out.clear();
  std::size_t b = 0;
  while (b <= line.size()) {
    const auto e = line.find(',', b);
    const auto f = trim(line.substr(b, e == std::string_view::npos ? std::string_view::npos : e - b));
    if (e == std::string_view::npos) {
      if (!f.empty()) out.push_back(f);
      break;
    }
    out.push_back(f);
    b = e + 1;
  }
}

// Our type for an Abaqus solid element name (C3D8, C3D8R, C3D10M, ...), false if not held.
bool from_abaqus_name(std::string_view u, ElemType& t) {
  auto base = [&](std::string_view p) {
    if (u.substr(0, p.size()) != p) return false;
    const auto rest = u.substr(p.size());
    return rest.empty() || (rest.find_first_of("0123456789") == std::string_view::npos);
  };
  if (base("C3D4")) t = ElemType::Tet4;
  else if (base("C3D6")) t = ElemType::Prism6;
  else if (base("C3D8")) t = ElemType::Hex8;
  else if (base("C3D10")) t = ElemType::Tet10;
  else if (base("C3D15")) t = ElemType::Prism15;
  else if (base("C3D20")) t = ElemType::Hex20;
  else return false;
  return true;
}

std::string upper(std::string_view s) {
  std::string r(s);
  for (auto& c : r) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
  return r;
}

// The value of PARAM= on a keyword line (upper case), "" if absent.
std::string param(const std::vector<std::string_view>& fields, std::string_view key) {
  for (std::size_t i = 1; i < fields.size(); ++i) {
    const auto eq = fields[i].find('=');
    if (eq == std::string_view::npos) continue;
    if (upper(trim(fields[i].substr(0, eq))) == key) return upper(trim(fields[i].substr(eq + 1)));
  }
  return {};
}

}  // namespace

Mesh read_abaqus_text(std::string_view data, const std::string& name) {
  TextReader r(data, name);
  Mesh m;
  IdMap node_ids(data.size() / 40);
  struct Raw {
    ElemType type;
    std::int64_t id;
    std::size_t conn;  // offset into raw_conn (file node ids)
    std::int64_t line;
  };
  std::vector<Raw> raw;
  std::vector<std::int64_t> raw_conn;
  std::map<std::string, std::vector<std::int64_t>> region_sets;  // REGION_<r> -> element ids
  enum class Mode { None, Node, Element, Elset, Skip } mode = Mode::None;
  ElemType etype{};
  std::string elset_name;
  bool elset_generate = false;
  std::vector<std::string_view> f;
  std::int64_t pending_need = 0;  // nodes still expected by an element continued on the next line
  bool any_keyword = false;
  while (r.offset() < data.size()) {
    const std::int64_t lineno = r.line();
    const auto line = trim(r.rest_of_line());
    if (line.empty() || line.substr(0, 2) == "**") continue;
    if (line[0] == '*') {
      if (pending_need > 0) r.fail("element data line ends with a comma but the next line is a keyword");
      any_keyword = true;
      split(line, f);
      const std::string kw = upper(trim(f[0].substr(1)));
      if (kw == "NODE") {
        mode = Mode::Node;
      } else if (kw == "ELEMENT") {
        const std::string t = param(f, "TYPE");
        if (t.empty()) r.fail("*ELEMENT without TYPE=");
        if (!from_abaqus_name(t, etype))
          throw Error(ErrorKind::BadInput, fmt::format("element type {} is not supported", show(t)), Location{name, lineno},
                      "hexconform reads C3D4, C3D6, C3D8, C3D10, C3D15, C3D20 (and their R/H/I/M variants)");
        mode = Mode::Element;
        const std::string es = param(f, "ELSET");
        elset_name = es.rfind("REGION_", 0) == 0 ? es : std::string();
      } else if (kw == "ELSET") {
        elset_name = param(f, "ELSET");
        elset_generate = false;
        for (std::size_t i = 1; i < f.size(); ++i) elset_generate |= upper(f[i]) == "GENERATE";
        mode = elset_name.rfind("REGION_", 0) == 0 ? Mode::Elset : Mode::Skip;
      } else {
        mode = Mode::Skip;
      }
      continue;
    }
    if (!any_keyword) r.fail("data line before any keyword", "not an Abaqus input file");
    auto num = [&](std::string_view s, const char* what) {
      std::int64_t v;
      if (!parse_int(s, v)) throw Error(ErrorKind::BadInput, fmt::format("expected {} (an integer), found '{}'", what, show(s)), Location{name, lineno});
      return v;
    };
    switch (mode) {
      case Mode::Node: {
        split(line, f);
        if (f.size() < 3) throw Error(ErrorKind::BadInput, "a *NODE line needs an id and at least two coordinates", Location{name, lineno});
        const auto id = num(f[0], "node id");
        Vec3 p;
        for (std::size_t k = 1; k < 4 && k < f.size(); ++k) {
          double v;
          if (!parse_real(f[k], v)) throw Error(ErrorKind::BadInput, fmt::format("expected a coordinate, found '{}'", show(f[k])), Location{name, lineno});
          if (!std::isfinite(v)) throw Error(ErrorKind::BadInput, fmt::format("node {} has a non-finite coordinate", id), Location{name, lineno}, "NaN or infinite coordinates");
          p[static_cast<int>(k - 1)] = v;
        }
        if (!node_ids.add(id, static_cast<std::int32_t>(m.nodes.size())))
          throw Error(ErrorKind::BadInput, fmt::format("node id {} is defined twice", id), Location{name, lineno});
        m.nodes.push_back(p);
        break;
      }
      case Mode::Element: {
        split(line, f);
        std::size_t k = 0;
        if (pending_need == 0) {
          if (f.empty()) break;
          raw.push_back({etype, num(f[0], "element id"), raw_conn.size(), lineno});
          if (!elset_name.empty()) region_sets[elset_name].push_back(raw.back().id);
          pending_need = nodes_per_element(etype);
          k = 1;
        }
        for (; k < f.size(); ++k) {
          if (f[k].empty()) continue;
          if (pending_need == 0)
            throw Error(ErrorKind::BadInput, fmt::format("element {} has more than {} nodes", raw.back().id, nodes_per_element(etype)), Location{name, lineno});
          raw_conn.push_back(num(f[k], "node id"));
          --pending_need;
        }
        break;
      }
      case Mode::Elset: {
        split(line, f);
        auto& ids = region_sets[elset_name];
        if (elset_generate) {
          if (f.size() < 2) throw Error(ErrorKind::BadInput, "*ELSET, GENERATE needs first, last[, step]", Location{name, lineno});
          const auto a = num(f[0], "first id"), b = num(f[1], "last id");
          const auto s = f.size() > 2 ? num(f[2], "step") : 1;
          if (s <= 0 || b < a || (b - a) / s > 100000000) throw Error(ErrorKind::BadInput, "bad GENERATE range", Location{name, lineno});
          for (auto v = a; v <= b; v += s) ids.push_back(v);
        } else {
          for (auto s : f)
            if (!s.empty()) {
              std::int64_t v;
              if (parse_int(s, v)) ids.push_back(v);
              // a set name inside a set definition is not followed
            }
        }
        break;
      }
      case Mode::None:
      case Mode::Skip: break;
    }
    if (mode != Mode::Element && pending_need > 0) pending_need = 0;
  }
  if (pending_need > 0) r.fail(fmt::format("the last element lacks {} nodes", pending_need), "the file is truncated");
  if (!any_keyword) r.fail("no keyword lines", "not an Abaqus input file");
  if (raw.empty()) r.fail("no *ELEMENT data with solid elements");
  // Regions from REGION_<r> sets.
  std::map<std::int64_t, std::int32_t> region_of;
  for (const auto& [set, ids] : region_sets) {
    std::int64_t rv;
    if (!parse_int(std::string_view(set).substr(7), rv) || rv < 0 || rv > 0x7fffffff) continue;
    for (auto id : ids) region_of[id] = static_cast<std::int32_t>(rv);
  }
  ElementCollector col;
  IdMap elem_ids(raw.size());
  std::int32_t e[20];
  for (const auto& el : raw) {
    if (!elem_ids.add(el.id, 0))
      throw Error(ErrorKind::BadInput, fmt::format("element id {} is defined twice", el.id), Location{name, el.line});
    const int n = nodes_per_element(el.type);
    for (int k = 0; k < n; ++k) {
      const auto id = raw_conn[el.conn + static_cast<std::size_t>(k)];
      const auto idx = node_ids.find(id);
      if (idx < 0) throw Error(ErrorKind::BadInput, fmt::format("element {} names node {}, which is not defined", el.id, id), Location{name, el.line});
      e[k] = idx;
    }
    std::int32_t reg = -1;
    if (!region_of.empty()) {
      const auto it = region_of.find(el.id);
      reg = it == region_of.end() ? 0 : it->second;
    }
    col.add(el.type, e, el.id, reg);
  }
  col.finish(m);
  return m;
}

}  // namespace io
}  // namespace hc
