// hexconform mesh IN.stl -o OUT.inp: the whole pipeline, STL to a checked conformal
// hex-dominant mesh (or an intermediate stage with --stop-after).
#include <filesystem>
#include <memory>
#include <iostream>
#include <string>
#include <vector>

#include <cmath>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "cli/command.h"
#include "io/mesh_io.h"
#include "mesher/mesh_pipeline.h"
#include "cli/deck_options.h"
#include "io/abaqus_deck.h"
#include "io/mesh_io.h"
#include "mesher/mesh_size.h"
#include "mesher/stage_progress.h"
#include "util/error.h"
#ifdef HEXCONFORM_HAVE_VIEWER
#include "viewer/view_mesh.h"
#endif

namespace {

// The conformal mesh has about kElementsPerCubicSize elements per H^3 of volume (mesh_size.h);
// checked on the input surface before any stage runs, so a refusal costs only the read.
void refuse_if_too_large(const std::string& input, double size, std::size_t max_elements) {
  const hc::Surface s = hc::read_stl(input);
  const double vol = std::abs(hc::enclosed_volume(s));
  const double H = size > 0 ? size : hc::default_mesh_size(s);
  const double predicted = hc::kElementsPerCubicSize * vol / (H * H * H);
  if (predicted > static_cast<double>(max_elements))
    throw hc::Error(hc::ErrorKind::BadInput,
                    fmt::format("about {:.0f} elements predicted at size {:.4g} (volume {:.4g}), more than "
                                "--max-elements {}",
                                predicted, H, vol, max_elements),
                    hc::Location{input},
                    fmt::format("give --size {:.3g} or larger for at most {} elements, or raise --max-elements",
                                std::cbrt(hc::kElementsPerCubicSize * vol / static_cast<double>(max_elements)),
                                max_elements));
}

// What an analyst looks at first: how much is hex and how good each type's worst element is.
std::string quality_line(const nlohmann::json& report) {
  std::string counts, worst;
  for (const auto& [type, f] : report.at("quality").at("families").items()) {
    const auto n = f.at("count").get<std::size_t>();
    if (n == 0) continue;
    counts += fmt::format("{}{} {}{} ({:.1f}%)", counts.empty() ? "" : ", ", hc::thousands(n), type, n == 1 ? "" : type == "hex" ? "es" : "s",
                          100 * f.at("volume_ratio").get<double>());
    worst += fmt::format("{}{} {:.3f}", worst.empty() ? "" : ", ", type, f.at("min_scaled_jacobian").get<double>());
  }
  return "quality: " + counts + " of the volume; worst scaled Jacobian " + worst;
}

hc::cli::Command register_mesh(CLI::App& app) {
  auto* sub = app.add_subcommand("mesh", "Mesh a closed STL surface: conformal hex-dominant mesh (hexes, prisms, tets)");
  struct Args {
    std::string input, stop_after = "conformal", keep, report;
    std::vector<std::string> outputs;
    double size = 0, feature_angle = 60, hex_min_sj = 0.3, pillow = 0.3, max_boundary_distance = 0, min_sj = 0;
    double among_tets_min_sj = hc::PipelineOptions{}.among_tets_min_scaled_jacobian;
    int flip_rounds = hc::PipelineOptions{}.flip_rounds;
    bool quiet = false, repair = false, view = false, no_flip = false, no_collapse = false, no_joint = false, no_slide = false, no_split = false, no_peel = false, no_boundary_swap = false, face_grid = false, no_face_grid = false, no_layer_retry = false;
    int threads = 0;
    std::size_t max_elements = 0;
    hc::cli::DeckCliOptions deck;
  };
  auto a = std::make_shared<Args>();
  sub->add_option("input", a->input, "closed, manifold, outward-oriented STL (ASCII or binary)")->required();
  sub->add_option("-o,--output", a->outputs,
                  "output mesh, format by extension: .inp (Abaqus/CalculiX), .vtu, .msh, .mesh; repeat for several")
      ->required()
      ->expected(1)
      ->take_all();
  sub->add_option("--size", a->size,
                  "edge length H of the final mesh, in the STL's units (default: about 100,000 elements)")
      ->check(CLI::PositiveNumber);
  sub->add_option("--stop-after", a->stop_after, "stop after this stage and write its mesh: tets, hexdom or conformal")
      ->check(CLI::IsMember({"tets", "hexdom", "conformal"}));
  sub->add_option("--keep", a->keep, "write every stage's mesh into this folder (surface.stl, tets.vtu, hexdom.vtu, conformal.vtu)");
  sub->add_option("--report", a->report, "write the statistics of every stage, quality and check as JSON");
  sub->add_flag("--quiet,-q", a->quiet, "print nothing but errors");
  sub->add_flag("--repair", a->repair, "fix inconsistent or inward orientation, duplicate triangles and small holes");
  sub->add_option("--feature-angle", a->feature_angle,
                  "edges where the normals of the two triangles differ by more than DEG degrees are kept as sharp features")
      ->check(CLI::Range(0.0, 180.0));
  sub->add_option("--hex-min-sj", a->hex_min_sj,
                  "hexes and prisms with a lower scaled Jacobian are left as tets by the recombination")
      ->check(CLI::Range(0.0, 1.0))
      ->capture_default_str();
  sub->add_option("--hex-among-tets-min-sj", a->among_tets_min_sj,
                  "hexes with tets across three or more faces (which the conversion fills with caps and cores) and a lower scaled Jacobian are left as tets (at most --hex-min-sj: off)")
      ->check(CLI::Range(0.0, 1.0))
      ->capture_default_str();
  sub->add_option("--pillow", a->pillow,
                  "thickness of the layer of hexes and prisms laid along the boundary, as a fraction of the local element "
                  "size (0: no layer)")
      ->check(CLI::Range(0.0, 0.9))
      ->capture_default_str();
  // By default the planar faces are gridded and, should the worst element then be below 0.2, the
  // mesh is built again on the plain lattice and the better one kept.
  auto* face_grid = sub->add_flag("--face-grid", a->face_grid,
                                  "build on the face grid only: the planar faces that face along the lattice's axes "
                                  "triangulated through the lattice's points, so that hexes reach them (by default the "
                                  "plain lattice is tried too when the face grid's worst element is below 0.2)");
  sub->add_flag("--no-face-grid", a->no_face_grid, "build on the plain lattice only (no planar face gridded)")
      ->excludes(face_grid);
  sub->add_flag("--no-flip", a->no_flip,
                "keep the tets as the conversion made them: no flips, no edge contraction and no node optimisation after "
                "the boundary layer");
  sub->add_flag("--no-collapse", a->no_collapse,
                "flip the tets but contract no edge: every node of the fitted mesh (and of its layer) stays");
  sub->add_flag("--no-joint", a->no_joint,
                "optimise the nodes one at a time only: no joint moves of the nodes around the elements below 0.2");
  sub->add_flag("--no-slide", a->no_slide,
                "keep the boundary nodes where the fit and the layer put them: none slides on the input surface in the flip stage");
  sub->add_flag("--no-split", a->no_split,
                "split no tet edge in the flip stage: no node is added to mend the tets below 0.2");
  sub->add_flag("--no-peel", a->no_peel,
                "remove no boundary sliver in the flip stage: no tet lying flat on the surface with two faces goes");
  sub->add_flag("--no-boundary-swap", a->no_boundary_swap,
                "remove no boundary edge in the flip stage: no diagonal of a flat boundary quad of two tets is swapped");
  sub->add_flag("--no-layer-retry", a->no_layer_retry,
                "lay the boundary layer once: not again at other thicknesses when the worst element is below 0.2");
  sub->add_option("--flip-rounds", a->flip_rounds,
                  "run the flip stage's flips, contraction and node optimisation up to this many times, while a round "
                  "raises the worst of an element type still below 0.2")
      ->check(CLI::Range(1, 100))
      ->capture_default_str();
  sub->add_option("--threads", a->threads, "threads for the conversion (0 = all cores)")->check(CLI::NonNegativeNumber);
  a->deck.add_to(*sub, "--patch-angle");  // --feature-angle is the surface preparation's
  sub->add_flag("--view", a->view, "open the result in the viewer when meshing ends");

  sub->add_option("--max-boundary-distance", a->max_boundary_distance,
                  "refuse the mesh (exit 1, nothing written) when its boundary lies farther than this many H from the "
                  "input surface (default: only reported, with a note above 0.5)")
      ->check(CLI::NonNegativeNumber);
  sub->add_option("--min-scaled-jacobian", a->min_sj,
                  "refuse the mesh (exit 1, nothing written) when an element's scaled Jacobian is below this (default: "
                  "only reported, with a note naming the worst element below 0.2)")
      ->check(CLI::Range(0.0, 1.0));
  sub->add_option("--max-elements", a->max_elements,
                  "refuse, before meshing, a run predicted (from the volume and --size) to give more elements");

  return {sub, [a]() {
#ifdef HEXCONFORM_HAVE_VIEWER
            if (a->view) hc::check_display();  // refuse before spending the meshing time
#else
            if (a->view)
              throw hc::Error(hc::ErrorKind::BadInput, "this build has no viewer", {},
                              "install libglfw3-dev and rebuild, or drop --view");
#endif
            if (a->max_elements > 0) refuse_if_too_large(a->input, a->size, a->max_elements);
            hc::PipelineOptions o;
            o.size = a->size;
            o.stop_after = hc::parse_stop_after(a->stop_after);
            o.keep_dir = a->keep;
            o.report_path = a->report;
            o.quiet = a->quiet;
            o.repair = a->repair;
            o.feature_angle_deg = a->feature_angle;
            o.threads = a->threads;
            o.hex_min_scaled_jacobian = a->hex_min_sj;
            o.among_tets_min_scaled_jacobian = a->among_tets_min_sj;
            o.pillow_thickness = a->pillow;
            o.flip_tets = !a->no_flip;
            o.collapse_edges = !a->no_collapse;
            o.joint_moves = !a->no_joint;
            o.slide_boundary = !a->no_slide;
            o.split_edges = !a->no_split;
            o.peel_slivers = !a->no_peel;
            o.boundary_edge_removal = !a->no_boundary_swap;
            o.flip_rounds = a->flip_rounds;
            o.max_boundary_distance = a->max_boundary_distance;
            o.min_scaled_jacobian = a->min_sj;
            if (a->no_layer_retry) o.layer_thicknesses_to_retry.clear();
            o.grid_planar_faces = !a->no_face_grid;
            o.lattice_retry = !a->face_grid && !a->no_face_grid;
            const std::vector<std::filesystem::path> outputs(a->outputs.begin(), a->outputs.end());
            // .inp outputs of the final mesh become full decks (sets, surfaces, order, analysis),
            // written once, below: the pipeline writes the other outputs. Were it to write them
            // too, an interrupt before the deck would leave a mesh-only .inp in place of the
            // previous output.
            const bool decks = o.stop_after == hc::StopAfter::Conformal;
            std::vector<std::filesystem::path> pipeline_outputs;
            for (const auto& out : outputs)
              if (!decks || hc::format_from_path(out) != hc::MeshFormat::Abaqus) pipeline_outputs.push_back(out);
            const hc::PipelineResult r = hc::mesh_stl(a->input, pipeline_outputs, o);
            if (decks) {
              hc::FeDeckOptions d;
              std::unique_ptr<hc::FeAnalysis> analysis;
              a->deck.apply(d, analysis);
              const hc::Surface stl = hc::read_stl(a->input);
              d.surface = &stl;
              d.heading = "hexconform 0.1.0 mesh: " + std::filesystem::path(a->input).filename().string() +
                          ", size " + std::to_string(r.size) + ", " + a->deck.describe();
              for (const auto& out : outputs)
                if (hc::format_from_path(out) == hc::MeshFormat::Abaqus) {
                  const hc::FeDeckReport rep = hc::write_fe_deck(out, r.mesh, d);
                  if (!a->quiet) hc::print_deck_report(std::cerr, rep);
                }
            }
            if (!a->quiet) {
              std::cerr << "wrote";
              for (const auto& out : a->outputs) std::cerr << " " << out;
              std::cerr << " (" << r.mesh.num_elements() << " elements, " << r.mesh.nodes.size()
                        << " nodes)";
              if (!a->report.empty()) std::cerr << "; report " << a->report;
              std::cerr << "\n" << quality_line(r.report) << "\n";
            }
#ifdef HEXCONFORM_HAVE_VIEWER
            if (a->view) return hc::view_mesh(r.mesh, hc::ViewOptions{});
#endif
            return 0;
          }};
}

const bool registered = hc::cli::add(&register_mesh);

}  // namespace
