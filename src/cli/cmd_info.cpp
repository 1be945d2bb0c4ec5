// hexconform info FILE [--json]: what a surface or volume mesh file holds, and for a surface
// whether it is closed, manifold and oriented (with defect counts and examples).
#include <iostream>
#include <map>
#include <set>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "cli/command.h"
#include "io/mesh_io.h"
#include "mesh/geometry.h"

namespace {

using nlohmann::json;

json box_json(const hc::BoundingBox& b) {
  if (b.empty) return nullptr;
  return {{"min", {b.min.x, b.min.y, b.min.z}}, {"max", {b.max.x, b.max.y, b.max.z}}, {"diagonal", b.diagonal()}};
}

std::string box_text(const hc::BoundingBox& b) {
  if (b.empty) return "empty";
  return fmt::format("({:.6g}, {:.6g}, {:.6g}) .. ({:.6g}, {:.6g}, {:.6g}), diagonal {:.6g}", b.min.x, b.min.y, b.min.z,
                     b.max.x, b.max.y, b.max.z, b.diagonal());
}

int info_surface(const std::string& file, bool as_json) {
  hc::SurfaceReport rep;
  const hc::Surface s = hc::read_stl(file, &rep);
  const auto box = hc::bounding_box(s.vertices);
  if (as_json) {
    json j = {{"file", file},
              {"kind", "surface"},
              {"format", rep.binary ? "binary STL" : "ASCII STL"},
              {"input_triangles", rep.input_triangles},
              {"triangles", s.triangles.size()},
              {"vertices", s.vertices.size()},
              {"merge_tolerance", rep.merge_tolerance},
              {"bounding_box", box_json(box)},
              {"enclosed_volume", rep.enclosed_volume},
              {"closed", rep.closed()},
              {"manifold", rep.manifold()},
              {"oriented", rep.oriented()},
              {"outward", rep.enclosed_volume > 0},
              {"components", rep.components},
              {"defects",
               {{"open_edges", rep.open_edges},
                {"nonmanifold_edges", rep.nonmanifold_edges},
                {"nonmanifold_vertices", rep.nonmanifold_vertices},
                {"inconsistent_edges", rep.inconsistent_edges},
                {"degenerate_triangles", rep.degenerate_triangles},
                {"duplicate_triangles", rep.duplicate_triangles}}},
              {"examples", rep.examples}};
    if (!s.solid_names.empty()) j["solids"] = s.solid_names;
    std::cout << j.dump(2) << "\n";
    return 0;
  }
  auto yes = [](bool b) { return b ? "yes" : "NO"; };
  std::cout << fmt::format("{}: {} STL surface\n", file, rep.binary ? "binary" : "ASCII");
  std::cout << fmt::format("  triangles      {} ({} in the file)\n", s.triangles.size(), rep.input_triangles);
  std::cout << fmt::format("  vertices       {} (merged within {:.3g})\n", s.vertices.size(), rep.merge_tolerance);
  if (!s.solid_names.empty()) std::cout << fmt::format("  solids         {}\n", s.solid_names.size());
  std::cout << fmt::format("  bounding box   {}\n", box_text(box));
  std::cout << fmt::format("  volume         {:.6g}{}\n", rep.enclosed_volume,
                           rep.enclosed_volume > 0 ? " (normals point outward)" : " (normals point inward or the surface is open)");
  std::cout << fmt::format("  components     {}\n", rep.components);
  std::cout << fmt::format("  closed         {} ({} open edges)\n", yes(rep.closed()), rep.open_edges);
  std::cout << fmt::format("  manifold       {} ({} non-manifold edges, {} non-manifold vertices)\n", yes(rep.manifold()),
                           rep.nonmanifold_edges, rep.nonmanifold_vertices);
  std::cout << fmt::format("  oriented       {} ({} edges used twice in the same direction)\n", yes(rep.oriented()),
                           rep.inconsistent_edges);
  std::cout << fmt::format("  degenerate     {} triangles (collapsed ones removed, zero-area ones kept)\n", rep.degenerate_triangles);
  std::cout << fmt::format("  duplicates     {} triangles\n", rep.duplicate_triangles);
  for (const auto& e : rep.examples) std::cout << "  - " << e << "\n";
  return 0;
}

int info_volume(const std::string& file, bool as_json) {
  const auto fmt_kind = hc::detect_format(file);
  const hc::Mesh m = hc::read_mesh(file);
  const auto box = hc::bounding_box(m.nodes);
  std::map<std::string, std::size_t> by_type;
  for (const auto& b : m.blocks)
    if (b.size()) by_type[hc::to_string(b.type)] += b.size();
  // Elements whose corner volume is not positive: inverted or flat (wrong node order, bad mesh).
  std::size_t inverted = 0;
  hc::for_each_element(m, [&](hc::ElemRef, std::span<const std::int32_t> e, hc::ElemType t) {
    inverted += !(hc::element_volume(t, e, m.nodes) > 0);
  });
  std::map<std::int32_t, std::size_t> regions;
  for (const auto& b : m.blocks)
    for (auto r : b.region) ++regions[r];
  if (as_json) {
    json reg = json::object();
    for (auto [r, n] : regions) reg[std::to_string(r)] = n;
    json j = {{"file", file},
              {"kind", "volume"},
              {"format", hc::to_string(fmt_kind)},
              {"nodes", m.nodes.size()},
              {"elements", m.num_elements()},
              {"elements_by_type", by_type},
              {"regions", reg},
              {"inverted_elements", inverted},
              {"bounding_box", box_json(box)}};
    std::cout << j.dump(2) << "\n";
    return 0;
  }
  std::cout << fmt::format("{}: {}\n", file, hc::to_string(fmt_kind));
  std::cout << fmt::format("  nodes          {}\n", m.nodes.size());
  std::cout << fmt::format("  elements       {}\n", m.num_elements());
  for (const auto& [t, n] : by_type) std::cout << fmt::format("    {:<12} {}\n", t, n);
  if (regions.empty()) std::cout << "  regions        none\n";
  else {
    std::cout << fmt::format("  regions        {}\n", regions.size());
    for (auto [r, n] : regions) std::cout << fmt::format("    region {:<5} {} elements\n", r, n);
  }
  std::cout << fmt::format("  bounding box   {}\n", box_text(box));
  std::cout << fmt::format("  inverted       {} elements with non-positive volume\n", inverted);
  return 0;
}

hc::cli::Command register_info(CLI::App& app) {
  auto* sub = app.add_subcommand("info", "Describe a surface (.stl) or volume mesh (.msh .vtu .vtk .inp .mesh)");
  auto file = std::make_shared<std::string>();
  auto as_json = std::make_shared<bool>(false);
  sub->add_option("FILE", *file, "surface or mesh file")->required();
  sub->add_flag("--json", *as_json, "print JSON instead of text");
  return {sub, [file, as_json]() {
            if (hc::format_from_path(*file) == hc::MeshFormat::Stl) return info_surface(*file, *as_json);
            return info_volume(*file, *as_json);
          }};
}

const bool registered = hc::cli::add(&register_info);

}  // namespace
