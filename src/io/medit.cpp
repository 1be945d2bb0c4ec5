// Medit .mesh (INRIA, ASCII): Vertices, Tetrahedra, Prisms, Hexahedra, Pyramids; the reference
// after each element is its region. Linear elements only (same node order as ours).
#include <fmt/format.h>

#include <algorithm>
#include <map>

#include "io/formats.h"
#include "io/out_buffer.h"
#include "io/text_reader.h"
#include "util/error.h"

namespace hc::io {

namespace {

const char* medit_keyword(ElemType t) {
  switch (t) {
    case ElemType::Tet4: return "Tetrahedra";
    case ElemType::Prism6: return "Prisms";
    case ElemType::Hex8: return "Hexahedra";
    case ElemType::Pyramid5: return "Pyramids";
    default: return nullptr;
  }
}

}  // namespace

Mesh read_medit(std::string_view data, const std::string& name) {
  TextReader r(data, name);
  r.set_comment_char('#');
  // Sections we skip: keyword -> integers per entry (without the count line).
  static const std::map<std::string, int> skipped = {
      {"edges", 3},          {"triangles", 4},        {"quadrilaterals", 5}, {"corners", 1},
      {"ridges", 1},         {"requiredvertices", 1}, {"requirededges", 1},  {"requiredtriangles", 1},
      {"requiredquadrilaterals", 1}, {"normals", 3}, {"normalatvertices", 2}, {"tangents", 3},
      {"tangentatvertices", 2}, {"tangentatedges", 3}, {"identifier", 0}, {"geometry", 0}};
  static const std::map<std::string, ElemType> cells = {
      {"tetrahedra", ElemType::Tet4}, {"prisms", ElemType::Prism6}, {"hexahedra", ElemType::Hex8},
      {"pyramids", ElemType::Pyramid5}};

  Mesh m;
  ElementCollector col;
  bool have_version = false, have_vertices = false, any_ref = false;
  std::int64_t running = 0;
  while (!r.at_end()) {
    const std::string kw = lower(r.token("keyword"));
    if (kw == "meshversionformatted") {
      const auto v = r.integer("mesh version");
      if (v != 1 && v != 2) r.fail(fmt::format("MeshVersionFormatted {} is not supported", v), "use version 1 or 2");
      have_version = true;
    } else if (kw == "dimension") {
      const auto d = r.integer("dimension");
      if (d != 3) r.fail(fmt::format("Dimension {}: only 3D meshes are volume meshes", d));
    } else if (kw == "vertices") {
      if (!have_version) r.fail("Vertices before MeshVersionFormatted", "not a Medit file");
      const std::size_t n = r.count("number of vertices", 8);
      m.nodes.resize(n);
      for (auto& p : m.nodes) {
        p.x = r.real("x coordinate");
        p.y = r.real("y coordinate");
        p.z = r.real("z coordinate");
        r.integer("vertex reference");
      }
      have_vertices = true;
    } else if (auto c = cells.find(kw); c != cells.end()) {
      if (!have_vertices) r.fail(fmt::format("{} before Vertices", kw));
      const std::size_t n = r.count("number of elements", 2 * static_cast<std::size_t>(nodes_per_element(c->second) + 1));
      const int npe = nodes_per_element(c->second);
      std::int32_t e[8];
      for (std::size_t i = 0; i < n; ++i) {
        for (int k = 0; k < npe; ++k) {
          const auto v = r.integer("vertex index");
          if (v < 1 || v > static_cast<std::int64_t>(m.nodes.size()))
            r.fail(fmt::format("{} element {} names vertex {}, but there are {} vertices", kw, i + 1, v, m.nodes.size()));
          e[k] = static_cast<std::int32_t>(v - 1);
        }
        const auto ref = r.integer("element reference");
        any_ref |= ref != 0;
        col.add(c->second, e, running++, static_cast<std::int32_t>(std::clamp<std::int64_t>(ref, 0, 0x7fffffff)));
      }
    } else if (auto s = skipped.find(kw); s != skipped.end()) {
      if (s->second == 0) {
        r.skip_line();
        continue;
      }
      const std::size_t n = r.count("number of entries", 2 * static_cast<std::size_t>(s->second));
      for (std::size_t i = 0; i < n * static_cast<std::size_t>(s->second); ++i) r.token("entry");
    } else if (kw == "end") {
      break;
    } else {
      r.fail(fmt::format("unknown Medit keyword '{}'", show(kw)));
    }
  }
  if (!have_version) r.fail("no MeshVersionFormatted", "not a Medit file");
  if (!have_vertices) r.fail("no Vertices section");
  col.finish(m);
  // All references 0 means the file carries no regions.
  if (!any_ref)
    for (auto& b : m.blocks) b.region.clear();
  return m;
}

void write_medit(std::ostream& os, const Mesh& m) {
  OutBuffer out(os);
  out.print("MeshVersionFormatted 2\nDimension 3\nVertices\n{}\n", m.nodes.size());
  for (const auto& p : m.nodes) out.print("{} {} {} 0\n", p.x, p.y, p.z);
  for (const auto& b : m.blocks) {
    if (!b.size()) continue;
    const char* kw = medit_keyword(b.type);
    if (!kw)
      throw Error(ErrorKind::BadInput, fmt::format("Medit .mesh cannot hold {} elements", to_string(b.type)));
    out.print("{}\n{}\n", kw, b.size());
    const int npe = nodes_per_element(b.type);
    for (std::size_t i = 0; i < b.size(); ++i) {
      const auto e = b.element(i);
      for (int k = 0; k < npe; ++k) out.print("{} ", e[k] + 1);
      out.print("{}\n", b.region.empty() ? 0 : b.region[i]);
    }
  }
  out.print("End\n");
}

}  // namespace hc::io
