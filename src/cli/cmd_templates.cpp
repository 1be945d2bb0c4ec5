// `hexconform templates`: the conversion templates in the unit cube, one mesh per class (or all
// 64 assignments), and their quality table (the paper's Table 3).
#include <filesystem>
#include <iostream>

#include <fmt/format.h>

#include "cli/command.h"
#include "convert/hex_template.h"
#include "convert/template_quality.h"
#include "io/mesh_io.h"
#include "util/atomic_file.h"
#include "util/error.h"

namespace hc::cli {
namespace {

struct TemplatesArgs {
  std::string out_dir;
  bool all = false;
  std::string format = "vtu";
  bool closed_form = false;
  std::string reference_table;
};

// One template as a mesh in the unit cube; region 0 is the core, 1+f the cap on face f.
Mesh template_mesh(const HexTemplate& t, bool closed_form) {
  Mesh m;
  m.nodes = closed_form ? t.ref_nodes_initial : t.ref_nodes;
  m.blocks = t.blocks;
  for (auto& b : m.blocks) b.region.assign(b.size(), 0);
  for (int f = 0; f < 6; ++f)
    for (ElemRef r : t.cap_elements[static_cast<std::size_t>(f)]) m.blocks[r.block].region[r.index] = 1 + f;
  return m;
}

int run_templates(const TemplatesArgs& a) {
  if (!a.reference_table.empty()) {
    const std::string src = reference_nodes_source();
    write_atomically(a.reference_table, [&](std::ostream& os) { os << src; });
    std::cout << "wrote " << a.reference_table << "\n";
    return 0;
  }
  // Paper's Table 3 (min scaled Jacobian of its templates); H4 is missing there.
  const double paper[10] = {NAN, 0.34, 0.34, NAN, NAN, 0.20, 0.34, 0.34, 0.34, NAN};
  std::filesystem::path dir(a.out_dir);
  if (!a.out_dir.empty()) {
    std::error_code ec;
    std::filesystem::create_directories(dir, ec);
    if (ec) throw Error(ErrorKind::BadInput, "cannot create output folder " + a.out_dir + ": " + ec.message());
  }
  std::cout << "Conversion templates in the unit cube (minimum scaled Jacobian, worst edge-length ratio, largest\n"
               "quad warp in degrees; closed form = construction before the reference node optimisation)\n\n";
  std::cout << fmt::format("{:<5} {:<8} {:>4} {:>5} {:>4} {:>5} | {:>7} {:>6} {:>5} | {:>7} {:>6} {:>5} | {:>9}\n", "class",
                           "example", "hex", "prism", "tet", "nodes", "closed", "aspect", "warp", "optim.", "aspect",
                           "warp", "paper SJ");
  int written = 0;
  const std::string ext = "." + a.format;
  for (int c = 0; c < 10; ++c) {
    int rep = -1;
    for (int i = 0; i < 64 && rep < 0; ++i)
      if (template_class(assignment_patterns(i)) == c) rep = i;
    const HexTemplate& t = hex_template(assignment_patterns(rep));
    const auto q0 = element_set_quality(t.blocks, t.ref_nodes_initial);
    const auto q = element_set_quality(t.blocks, t.ref_nodes);
    std::cout << fmt::format("{:<5} {:<8} {:>4} {:>5} {:>4} {:>5} | {:>7.3f} {:>6.2f} {:>5.1f} | {:>7.3f} {:>6.2f} {:>5.1f} | {:>9}\n",
                             class_name(c), assignment_name(t.patterns), q.hexes, q.prisms, q.tets, t.ref_nodes.size(),
                             q0.min_sj, q0.max_aspect, q0.max_warp_deg, q.min_sj, q.max_aspect, q.max_warp_deg,
                             std::isnan(paper[c]) ? std::string("-") : fmt::format("{:.2f}", paper[c]));
    if (!a.out_dir.empty() && !a.all) {
      write_mesh(dir / (class_name(c) + ext), template_mesh(t, a.closed_form));
      ++written;
    }
  }
  if (!a.out_dir.empty() && a.all)
    for (int i = 0; i < 64; ++i) {
      const HexTemplate& t = hex_template(assignment_patterns(i));
      write_mesh(dir / ("hex_" + assignment_name(t.patterns) + ext), template_mesh(t, a.closed_form));
      ++written;
    }
  std::cout << "\nFace order of the names: z=0, z=1, y=0, x=1, y=1, x=0 (T triangular, R rectangular); region 0 is\n"
               "the core, region 1+f the cap on face f.\n";
  if (written) std::cout << fmt::format("wrote {} {} files to {}\n", written, a.format, a.out_dir);
  return 0;
}

Command register_templates(CLI::App& app) {
  auto args = std::make_shared<TemplatesArgs>();
  auto* sub = app.add_subcommand("templates", "Write the conversion templates (unit cube) and print their quality table");
  sub->add_option("-o,--output", args->out_dir, "Folder for the meshes (without it only the table is printed)");
  sub->add_flag("--all", args->all, "Write all 64 face-pattern assignments (hex_TRRRRR...) instead of one per class");
  sub->add_option("--format", args->format, "Mesh format of the files")->check(CLI::IsMember({"vtu", "msh", "inp"}));
  sub->add_flag("--closed-form", args->closed_form, "Write the closed-form node positions (before optimisation)");
  sub->add_option("--write-reference-table", args->reference_table,
                  "Developer: re-optimise the reference templates and write convert/template_reference_nodes.inc")
      ->group("");
  return {sub, [args] { return run_templates(*args); }};
}

const bool registered = add(&register_templates);

}  // namespace
}  // namespace hc::cli
