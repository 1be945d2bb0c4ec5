// hexconform check MESH [--json]: is the mesh conformal, pyramid-free and uninverted?
// Exit 0 when it is, 1 when not (listing the first offending elements with the rule they break),
// 2 when the input cannot be read.
#include <iostream>
#include <memory>

#include <nlohmann/json.hpp>

#include "check/check_mesh.h"
#include "cli/command.h"
#include "io/mesh_io.h"
#include "util/error.h"

namespace {

hc::cli::Command register_check(CLI::App& app) {
  auto* sub = app.add_subcommand(
      "check", "Check a volume mesh: conformal (no quad face touching triangles, no hanging node, no face shared "
               "by three elements), pyramid-free, uninverted. Exit 0 passed, 1 failed, 2 unreadable");
  auto file = std::make_shared<std::string>();
  auto as_json = std::make_shared<bool>(false);
  auto opt = std::make_shared<hc::CheckOptions>();
  sub->add_option("MESH", *file, "volume mesh file (.msh .vtu .vtk .inp .mesh)")->required();
  sub->add_flag("--json", *as_json, "print JSON instead of text");
  sub->add_option("--tolerance", opt->relative_tolerance,
                  "hanging/coincident node distance, relative to the local edge length")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 0.1));
  sub->add_option("--examples", opt->max_examples, "offending elements listed per rule")
      ->capture_default_str()
      ->check(CLI::Range(0, 1000000));
  return {sub, [file, as_json, opt]() {
            if (hc::format_from_path(*file) == hc::MeshFormat::Stl)
              throw hc::Error(hc::ErrorKind::BadInput, "an STL file is a surface, not a volume mesh",
                              hc::Location{*file}, "run 'hexconform info' on surfaces; 'check' needs a volume mesh");
            const hc::Mesh m = hc::read_mesh(*file);
            const hc::CheckReport r = hc::check_mesh(m, *opt);
            if (*as_json) {
              nlohmann::json j = hc::check_to_json(r);
              j["file"] = *file;
              std::cout << j.dump(2) << "\n";
            } else {
              std::cout << *file << ": " << hc::format_check_report(r);
            }
            return r.passed() ? 0 : 1;
          }};
}

const bool registered = hc::cli::add(&register_check);

}  // namespace
