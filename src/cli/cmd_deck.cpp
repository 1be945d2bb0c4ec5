// hexconform deck: a volume mesh -> a CalculiX/Abaqus deck with node sets and element-face
// surfaces for the boundary and its patches, optionally quadratic and with a complete analysis.
#include <fstream>
#include <iostream>
#include <memory>

#include <nlohmann/json.hpp>

#include "cli/command.h"
#include "check/check_mesh.h"
#include "cli/deck_options.h"
#include "io/abaqus_deck.h"
#include "io/mesh_io.h"
#include "util/atomic_file.h"
#include "util/error.h"

namespace hc::cli {
namespace {

Command register_deck(CLI::App& app) {
  auto* sub = app.add_subcommand("deck", "Write a CalculiX/Abaqus deck from a volume mesh: *NSET and *SURFACE for "
                                         "the whole boundary (BOUNDARY) and each patch (P1..Pn), optionally "
                                         "quadratic, optionally a complete linear static analysis");
  struct Args {
    std::string mesh, out, surface, surfaces_json;
    bool no_check = false;
    DeckCliOptions deck;
  };
  auto a = std::make_shared<Args>();
  sub->add_option("MESH", a->mesh, "volume mesh (.msh, .vtu, .vtk, .inp, .mesh): hexes, prisms, tets")
      ->required()
      ->check(CLI::ExistingFile);
  sub->add_option("-o,--output", a->out, "output deck (.inp)")->required();
  sub->add_option("--surface", a->surface, "the input STL: patches follow its feature edges and solids, and "
                                            "quadratic boundary mid-edge nodes are put on it")
      ->check(CLI::ExistingFile);
  sub->add_option("--surfaces-json", a->surfaces_json, "also write the surface list (name, area, centroid, normal, "
                                                       "box) as JSON, for scripts that pick surfaces by geometry");
  sub->add_flag("--no-check", a->no_check,
                "write the deck even if the mesh fails hexconform check (inverted, non-conformal or pyramid elements)");
  a->deck.add_to(*sub);
  return {sub, [a]() {
            if (format_from_path(a->out) != MeshFormat::Abaqus)
              throw Error(ErrorKind::BadInput, "deck output must be an .inp file: " + a->out);
            const Mesh mesh = read_mesh(a->mesh);
            std::cout << "read " << a->mesh << ": " << mesh.nodes.size() << " nodes, " << mesh.num_elements()
                      << " elements\n";
            // A deck of an invalid mesh fails in the solver, or worse, runs: refuse it here.
            if (!a->no_check) {
              const CheckReport cr = check_mesh(mesh);
              if (!cr.passed())
                throw Error(ErrorKind::Validation,
                            a->mesh + " fails the mesh check: " +
                                (cr.issues.empty() ? format_check_report(cr) : cr.issues.front().detail),
                            {a->mesh, -1, cr.issues.empty() ? -1 : cr.issues.front().element},
                            "run hexconform check " + a->mesh + " for every problem, or give --no-check to write it anyway");
            }
            Surface stl;
            FeDeckOptions opt;
            std::unique_ptr<FeAnalysis> analysis;
            a->deck.apply(opt, analysis);
            if (!a->surface.empty()) {
              stl = read_stl(a->surface);
              opt.surface = &stl;
            }
            opt.heading = "hexconform 0.1.0 deck: " + std::filesystem::path(a->mesh).filename().string() + ", " +
                          a->deck.describe();
            opt.comments.push_back("input mesh " + a->mesh + (a->surface.empty() ? "" : ", surface " + a->surface));
            const FeDeckReport rep = write_fe_deck(a->out, mesh, opt);
            print_deck_report(std::cout, rep);
            if (!a->surfaces_json.empty())
              write_atomically(a->surfaces_json, [&](std::ostream& os) { os << to_json(rep).dump(1) << '\n'; });
            std::cout << "wrote " << a->out << (opt.analysis ? " (complete linear static deck)" : " (mesh and sets)")
                      << "\n";
            return 0;
          }};
}

const bool registered = add(&register_deck);

}  // namespace
}  // namespace hc::cli
