// Draws one frame with legacy fixed-function OpenGL (runs on Mesa llvmpipe): the scene's faces,
// lit by a headlight, their element edges, and a 2D overlay of text, legend or colour bar.
// Needs a current OpenGL context; draws into the bound framebuffer.
#pragma once

#include <cmath>
#include <string>
#include <vector>

#include "colour_map.h"
#include "view_scene.h"

namespace hc {

// Orthographic camera orbiting a target, z up. Angles in degrees: yaw about z, pitch above the
// xy plane; the eye sits in direction eye_dir() from the target.
struct Camera {
  double yaw = -45, pitch = 35.26;
  Vec3 target{};            // relative to ViewData::centre
  double half_height = 1;   // world units from the view centre to the top edge
  Vec3 eye_dir() const;
  Vec3 right() const;
  Vec3 up() const;
};

struct LegendEntry {
  Rgb colour;
  std::string label;
};

struct Overlay {
  std::string info;                  // top left, '\n' separated lines
  std::string help;                  // bottom left; empty hides it
  std::vector<LegendEntry> legend;   // top right swatches (colour by type)
  bool quality_bar = false;          // top right colour bar (colour by quality)
  double threshold = NAN;            // marked on the colour bar when set
};

struct FrameStyle {
  int width = 0, height = 0;  // framebuffer pixels
  double ui_scale = 2;        // framebuffer pixels per font pixel
  double pixel_ratio = 1;      // framebuffer pixels per pixel seen (supersampling, HiDPI)
  float line_width = 1;
  bool edges = true;
};

void render_frame(const SceneArrays& s, const Camera& cam, double radius, const Overlay& o, const FrameStyle& st);

}  // namespace hc
