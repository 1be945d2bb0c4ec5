// Dispatch by file extension to the per-format readers and writers (formats.h).
#include "io/mesh_io.h"

#include <algorithm>
#include <cctype>
#include <fstream>

#include <fmt/format.h>

#include "io/abaqus.h"
#include "io/formats.h"
#include "io/text_reader.h"
#include "util/atomic_file.h"
#include "util/error.h"

namespace hc {

MeshFormat format_from_path(const std::filesystem::path& p) {
  const std::string ext = io::lower(p.extension().string());
  if (ext == ".msh") return MeshFormat::Msh41;
  if (ext == ".vtu") return MeshFormat::Vtu;
  if (ext == ".vtk") return MeshFormat::VtkLegacy;
  if (ext == ".inp") return MeshFormat::Abaqus;
  if (ext == ".mesh") return MeshFormat::Medit;
  if (ext == ".stl") return MeshFormat::Stl;
  throw Error(ErrorKind::BadInput,
              ext.empty() ? std::string("no file extension") : fmt::format("unknown file extension '{}'", ext),
              Location{p.string()}, "use .msh, .vtu, .vtk, .inp, .mesh (volume) or .stl (surface)");
}

const char* to_string(MeshFormat f) {
  switch (f) {
    case MeshFormat::Msh41: return "Gmsh MSH 4.1";
    case MeshFormat::Msh22: return "Gmsh MSH 2.2";
    case MeshFormat::Vtu: return "VTK XML unstructured grid (.vtu)";
    case MeshFormat::VtkLegacy: return "legacy VTK (.vtk)";
    case MeshFormat::Abaqus: return "Abaqus input (.inp)";
    case MeshFormat::Medit: return "Medit (.mesh)";
    case MeshFormat::Stl: return "STL";
  }
  return "?";
}

MeshFormat detect_format(const std::filesystem::path& p) {
  const MeshFormat f = format_from_path(p);
  if (f != MeshFormat::Msh41) return f;
  std::ifstream in(p, std::ios::binary);
  std::string head(256, '\0');
  in.read(head.data(), static_cast<std::streamsize>(head.size()));
  head.resize(static_cast<std::size_t>(std::max<std::streamsize>(in.gcount(), 0)));
  const auto at = head.find("$MeshFormat");
  if (at == std::string::npos) return f;
  std::size_t v = at + 11;
  while (v < head.size() && std::isspace(static_cast<unsigned char>(head[v]))) ++v;
  return head.compare(v, 2, "2.") == 0 || head.compare(v, 2, "2 ") == 0 ? MeshFormat::Msh22 : MeshFormat::Msh41;
}

bool format_supports(MeshFormat f, ElemType t) {
  switch (f) {
    case MeshFormat::Abaqus: return t != ElemType::Pyramid5;
    case MeshFormat::Medit: return !is_quadratic(t);
    case MeshFormat::Stl: return false;
    default: return true;
  }
}

Mesh read_mesh_from_memory(std::string_view data, MeshFormat f, const std::string& name) {
  if (data.empty()) throw_bad_input(name, -1, "empty file");
  Mesh m;
  switch (f) {
    case MeshFormat::Msh41:
    case MeshFormat::Msh22: m = io::read_msh(data, name); break;
    case MeshFormat::Vtu: m = io::read_vtu(data, name); break;
    case MeshFormat::VtkLegacy: m = io::read_vtk_legacy(data, name); break;
    case MeshFormat::Abaqus: m = io::read_abaqus_text(data, name); break;
    case MeshFormat::Medit: m = io::read_medit(data, name); break;
    case MeshFormat::Stl:
      throw Error(ErrorKind::BadInput, "an STL file is a surface, not a volume mesh", Location{name},
                  "read it with read_stl");
  }
  io::check_node_refs(m, name);
  return m;
}

Mesh read_mesh(const std::filesystem::path& p) {
  const MeshFormat f = format_from_path(p);
  if (f == MeshFormat::Stl)
    throw Error(ErrorKind::BadInput, "an STL file is a surface, not a volume mesh", Location{p.string()});
  const std::string data = io::load_file(p);
  return read_mesh_from_memory(data, f, p.string());
}

void write_mesh(const std::filesystem::path& p, const Mesh& m) {
  const MeshFormat f = format_from_path(p);
  if (f == MeshFormat::Stl)
    throw Error(ErrorKind::BadInput, "cannot write a volume mesh as STL", Location{p.string()},
                "use .msh, .vtu, .vtk, .inp or .mesh");
  for (const auto& b : m.blocks)
    if (b.size() && !format_supports(f, b.type))
      throw Error(ErrorKind::BadInput, fmt::format("{} cannot hold {} elements", to_string(f), to_string(b.type)),
                  Location{p.string()},
                  b.type == ElemType::Pyramid5 ? "CalculiX has no pyramid element; write .msh or .vtu instead"
                                               : "write .msh, .vtu or .inp instead");
  for (const auto& b : m.blocks)
    if (!b.region.empty() && b.region.size() != b.size())
      throw Error(ErrorKind::Internal, "write_mesh: region ids do not match the element count", Location{p.string()});
  // A writer must never emit a file whose elements name nodes that are not there.
  io::check_node_refs(m, p.string(), ErrorKind::Internal);
  switch (f) {
    case MeshFormat::Msh41:
    case MeshFormat::Msh22: write_atomically(p, [&](std::ostream& os) { io::write_msh41(os, m); }); break;
    case MeshFormat::Vtu: write_atomically(p, [&](std::ostream& os) { io::write_vtu(os, m); }); break;
    case MeshFormat::VtkLegacy: write_atomically(p, [&](std::ostream& os) { io::write_vtk_legacy(os, m); }); break;
    case MeshFormat::Abaqus: write_atomically(p, [&](std::ostream& os) { write_abaqus(os, m, {}); }); break;
    case MeshFormat::Medit: write_atomically(p, [&](std::ostream& os) { io::write_medit(os, m); }); break;
    case MeshFormat::Stl: break;
  }
}

}  // namespace hc
