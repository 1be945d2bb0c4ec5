// The interactive viewer of a volume mesh (GLFW window, OpenGL), and its headless screenshot mode.
// A person judges a hex-dominant mesh by looking inside it: the viewer colours elements by type or
// by scaled Jacobian, clips whole elements away along x, y, z or the view direction, and can show
// only the elements below a quality threshold.
#pragma once

#include <filesystem>
#include <optional>
#include <string>

#include "colour_map.h"
#include "mesh/mesh.h"
#include "png_write.h"

namespace hc {

enum class ClipAxis { None, X, Y, Z, View };
// Where the camera looks from: Iso is from (+x, -y, +z); PosX from the +x side looking at -x, ...
enum class ViewDirection { Iso, PosX, NegX, PosY, NegY, PosZ, NegZ };

struct ViewOptions {
  ColourBy colour = ColourBy::Type;
  ClipAxis clip = ClipAxis::None;
  // Clip plane position as a fraction of the mesh extent along the clip axis (0 = min, 1 = max;
  // for View, 0 = farthest, 1 = nearest). The elements entirely on the camera's side are removed.
  double clip_position = 0.5;
  ViewDirection view = ViewDirection::Iso;
  int width = 1280, height = 960;   // window or screenshot size in pixels
  std::optional<double> threshold;  // show only elements whose min scaled Jacobian is below this
  bool edges = true;
  bool overlay = true;              // counts, legend or colour bar (and help when interactive)
  std::string title;                // shown in the window title and on screen (e.g. the file name)
  std::filesystem::path screenshot; // when set: render one frame offscreen, write this PNG, return
};

// Opens the interactive window (until closed) or, with opt.screenshot, writes one frame as a PNG.
// Returns 0; throws hc::Error (BadInput when no display can be opened, with a hint to use xvfb-run).
int view_mesh(const Mesh& m, const ViewOptions& opt);

// Throws what view_mesh would throw when no window or context can be opened (no X display), so
// that a caller can refuse before reading a large mesh.
void check_display();

// The frame a screenshot would hold, rendered offscreen (needs an X display, e.g. Xvfb).
RgbImage render_image(const Mesh& m, const ViewOptions& opt);

}  // namespace hc
