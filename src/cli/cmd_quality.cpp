// hexconform quality MESH [--json]: the quality report of a volume mesh, shaped like Table 1 of
// the paper (counts, volume ratio and minimum scaled Jacobian by type, max tet radius ratio, max
// quad warp), plus means, histograms and the worst element of each measure.
// Exit 0 when the mesh was read (whatever its quality), 2 when it cannot be read.
#include <filesystem>
#include <iostream>
#include <memory>

#include <nlohmann/json.hpp>

#include "cli/command.h"
#include "io/mesh_io.h"
#include "quality/mesh_quality.h"
#include "util/error.h"

namespace {

hc::cli::Command register_quality(CLI::App& app) {
  auto* sub = app.add_subcommand(
      "quality", "Quality report of a volume mesh (.msh .vtu .vtk .inp .mesh): counts and volume ratio by type, "
                 "scaled Jacobian, tet radius ratio R/(3r), quad warp, edge aspect ratio");
  auto file = std::make_shared<std::string>();
  auto as_json = std::make_shared<bool>(false);
  sub->add_option("MESH", *file, "volume mesh file")->required();
  sub->add_flag("--json", *as_json, "print JSON instead of the table");
  return {sub, [file, as_json]() {
            if (hc::format_from_path(*file) == hc::MeshFormat::Stl)
              throw hc::Error(hc::ErrorKind::BadInput, "an STL file is a surface, not a volume mesh",
                              hc::Location{*file}, "run 'hexconform info' on surfaces; 'quality' needs a volume mesh");
            const hc::Mesh m = hc::read_mesh(*file);
            const hc::QualityReport r = hc::measure_quality(m);
            if (*as_json) {
              nlohmann::json j = hc::quality_to_json(r);
              j["file"] = *file;
              std::cout << j.dump(2) << "\n";
            } else {
              std::cout << hc::format_quality_table(r, std::filesystem::path(*file).filename().string());
            }
            return 0;
          }};
}

const bool registered = hc::cli::add(&register_quality);

}  // namespace
