// hexconform view MESH: the interactive viewer, or one frame to a PNG with --screenshot.
#include <fmt/format.h>

#include <cmath>
#include <filesystem>
#include <iostream>
#include <memory>
#include <string>

#include "cli/command.h"
#include "io/mesh_io.h"
#include "util/error.h"
#ifdef HEXCONFORM_HAVE_VIEWER
#include "viewer/view_mesh.h"
#endif

namespace hc::cli {

namespace {

struct ViewArgs {
  std::string mesh, screenshot, colour = "type", clip, view = "iso", size, threshold;
  bool no_edges = false, no_overlay = false;
};

#ifdef HEXCONFORM_HAVE_VIEWER
[[noreturn]] void usage(const std::string& what, const std::string& hint) {
  throw Error(ErrorKind::BadInput, what, {}, hint);
}

double parse_number(const std::string& s, const char* what) {
  std::size_t used = 0;
  double v = 0;
  try {
    v = std::stod(s, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used != s.size() || !std::isfinite(v)) usage(fmt::format("{} '{}' is not a number", what, s), "");
  return v;
}

ViewOptions to_options(const ViewArgs& a) {
  ViewOptions o;
  o.title = std::filesystem::path(a.mesh).filename().string();
  o.screenshot = a.screenshot;
  o.edges = !a.no_edges;
  o.overlay = !a.no_overlay;
  if (a.colour == "type") o.colour = ColourBy::Type;
  else if (a.colour == "quality") o.colour = ColourBy::Quality;
  else usage("--color '" + a.colour + "' is unknown", "use --color type or --color quality");
  if (!a.clip.empty()) {
    const auto colon = a.clip.find(':');
    const std::string axis = a.clip.substr(0, colon);
    if (axis == "x") o.clip = ClipAxis::X;
    else if (axis == "y") o.clip = ClipAxis::Y;
    else if (axis == "z") o.clip = ClipAxis::Z;
    else if (axis == "view") o.clip = ClipAxis::View;
    else usage("--clip '" + a.clip + "' is unknown", "use --clip x|y|z|view[:POS], POS in 0..1 (default 0.5)");
    if (colon != std::string::npos) {
      o.clip_position = parse_number(a.clip.substr(colon + 1), "--clip position");
      if (o.clip_position < 0 || o.clip_position > 1)
        usage("--clip position must be in 0..1", "it is a fraction of the mesh extent, e.g. --clip x:0.3");
    }
  }
  static const std::pair<const char*, ViewDirection> views[] = {
      {"iso", ViewDirection::Iso}, {"x", ViewDirection::PosX},  {"-x", ViewDirection::NegX}, {"y", ViewDirection::PosY},
      {"-y", ViewDirection::NegY}, {"z", ViewDirection::PosZ}, {"-z", ViewDirection::NegZ}};
  bool found = false;
  for (const auto& [name, v] : views)
    if (a.view == name) o.view = v, found = true;
  if (!found) usage("--view '" + a.view + "' is unknown", "use --view iso|x|y|z|-x|-y|-z");
  if (!a.size.empty()) {
    const auto x = a.size.find('x');
    if (x == std::string::npos) usage("--size '" + a.size + "' is not WxH", "e.g. --size 1600x1200");
    const double w = parse_number(a.size.substr(0, x), "--size width"), h = parse_number(a.size.substr(x + 1), "--size height");
    if (w != std::floor(w) || h != std::floor(h) || w < 16 || h < 16 || w > 8192 || h > 8192)
      usage("--size '" + a.size + "' out of range", "width and height are whole pixels, 16..8192");
    o.width = int(w);
    o.height = int(h);
  }
  if (!a.threshold.empty()) {
    o.threshold = parse_number(a.threshold, "--threshold");
    if (*o.threshold < -1 || *o.threshold > 1)
      usage("--threshold must be in -1..1", "it is a scaled Jacobian: e.g. --threshold 0.3 shows elements below 0.3");
  }
  return o;
}
#endif

Command register_view(CLI::App& app) {
  auto* sub = app.add_subcommand("view", "Look inside a volume mesh: colour by element type or scaled Jacobian, "
                                         "clip whole elements away, show only poor elements "
                                         "(an interactive window, or one frame to a PNG with --screenshot)");
  auto a = std::make_shared<ViewArgs>();
  sub->add_option("MESH", a->mesh, "volume mesh (.msh .vtu .vtk .inp .mesh)")->required()->check(CLI::ExistingFile);
  sub->add_option("--screenshot", a->screenshot, "render one frame offscreen into this PNG and exit (needs an X "
                                                 "display; headless: xvfb-run -a hexconform view ...)");
  sub->add_option("--color,--colour", a->colour, "type (hex, prism, tet, pyramid) or quality (min scaled Jacobian)")
      ->capture_default_str();
  sub->add_option("--clip", a->clip, "x|y|z|view[:POS]: remove the elements entirely on the camera's side of a "
                                     "plane at fraction POS (0..1, default 0.5) of the extent");
  sub->add_option("--view", a->view, "iso|x|y|z|-x|-y|-z: the side the camera looks from")
      ->capture_default_str();
  sub->add_option("--size", a->size, "WxH pixels of the window or screenshot (default 1280x960)");
  sub->add_option("--threshold", a->threshold, "show only elements whose min scaled Jacobian is below SJ");
  sub->add_flag("--no-edges", a->no_edges, "do not draw element edges");
  sub->add_flag("--no-overlay", a->no_overlay, "no counts, legend or colour bar in the picture");
  return {sub, [a]() -> int {
#ifdef HEXCONFORM_HAVE_VIEWER
            const ViewOptions opt = to_options(*a);
            check_display();
            std::cout << "hexconform view: reading " << a->mesh << std::endl;
            const Mesh m = read_mesh(a->mesh);
            std::cout << fmt::format("hexconform view: {} nodes, {} elements", m.nodes.size(), m.num_elements());
            for (const auto& b : m.blocks) std::cout << fmt::format(", {} {}", b.size(), to_string(b.type));
            std::cout << std::endl;
            const int rc = view_mesh(m, opt);
            if (rc == 0 && !opt.screenshot.empty())
              std::cout << fmt::format("hexconform view: wrote {} ({}x{})", opt.screenshot.string(), opt.width, opt.height)
                        << std::endl;
            return rc;
#else
            std::cerr << "hexconform view: this build has no viewer (GLFW or OpenGL was not found when it was "
                         "built; install libglfw3-dev and libgl-dev, then rebuild)\n";
            return 2;
#endif
          }};
}

const bool registered = add(&register_view);

}  // namespace

}  // namespace hc::cli
