#include "render_frame.h"

#include <GL/gl.h>

#include <algorithm>
#include <cstdio>
#include <numbers>

#include "bitmap_font.h"

namespace hc {

namespace {
constexpr double kDeg = std::numbers::pi / 180;

void draw_text(const std::string& s, double x, double y, double scale) {
  glBegin(GL_QUADS);
  double cx = x, cy = y;
  for (char ch : s) {
    if (ch == '\n') {
      cx = x;
      cy += kLineHeight * scale;
      continue;
    }
    const auto& g = glyph(ch);
    for (int r = 0; r < kGlyphRows; ++r)
      for (int c = 0; c < kGlyphWidth; ++c)
        if (g[r] & (0x10 >> c)) {
          const double px = cx + c * scale, py = cy + r * scale;
          glVertex2d(px, py);
          glVertex2d(px + scale, py);
          glVertex2d(px + scale, py + scale);
          glVertex2d(px, py + scale);
        }
    cx += kGlyphAdvance * scale;
  }
  glEnd();
}

int line_count(const std::string& s) { return s.empty() ? 0 : 1 + int(std::count(s.begin(), s.end(), '\n')); }

// White text on a translucent dark panel, readable over any mesh colour.
void text_panel(const std::string& s, double x, double y, double scale) {
  if (s.empty()) return;
  const double pad = 4 * scale;
  const double w = text_width(s) * scale, h = line_count(s) * kLineHeight * scale;
  glColor4f(0.05f, 0.05f, 0.07f, 0.6f);
  glRectd(x - pad, y - pad, x + w + pad, y + h + pad - 2 * scale);
  glColor4f(1, 1, 1, 1);
  draw_text(s, x, y, scale);
}

void rect(const Rgb& c, double x0, double y0, double x1, double y1) {
  glColor3ub(c[0], c[1], c[2]);
  glRectd(x0, y0, x1, y1);
}

void draw_legend(const Overlay& o, const FrameStyle& st) {
  const double s = st.ui_scale, pad = 4 * s, line = kLineHeight * s, sw = 8 * s;
  if (!o.legend.empty()) {
    int tw = 0;
    for (const auto& e : o.legend) tw = std::max(tw, text_width(e.label));
    const double w = sw + 4 * s + tw * s;
    const double x = st.width - w - 2 * pad, y = 2 * pad;
    glColor4f(0.05f, 0.05f, 0.07f, 0.6f);
    glRectd(x - pad, y - pad, x + w + pad, y + line * double(o.legend.size()) + pad - 2 * s);
    for (std::size_t i = 0; i < o.legend.size(); ++i) {
      const double ly = y + line * double(i);
      rect(o.legend[i].colour, x, ly, x + sw, ly + sw);
      glColor4f(1, 1, 1, 1);
      draw_text(o.legend[i].label, x + sw + 4 * s, ly, s);
    }
  }
  if (o.quality_bar) {
    // Vertical bar, 1 at the top, 0 at the bottom, and an 'inverted' swatch below it.
    const std::string title = "scaled Jacobian";
    const double bh = 120 * s, bw = 10 * s;
    const double w = std::max<double>(text_width(title) * s, bw + 4 * s + text_width("0.75") * s);
    const double x = st.width - w - 2 * pad, y = 2 * pad;
    glColor4f(0.05f, 0.05f, 0.07f, 0.6f);
    glRectd(x - pad, y - pad, x + w + pad, y + line + bh + 2 * line + 3 * pad);
    glColor4f(1, 1, 1, 1);
    draw_text(title, x, y, s);
    const double by = y + line + pad;
    glBegin(GL_QUADS);
    const int steps = 60;
    for (int i = 0; i < steps; ++i) {
      const double t0 = 1.0 - double(i) / steps, t1 = 1.0 - double(i + 1) / steps;
      const Rgb c0 = quality_colour(std::max(t0, 1e-9)), c1 = quality_colour(std::max(t1, 1e-9));
      const double y0 = by + bh * i / steps, y1 = by + bh * (i + 1) / steps;
      glColor3ub(c0[0], c0[1], c0[2]);
      glVertex2d(x, y0);
      glVertex2d(x + bw, y0);
      glColor3ub(c1[0], c1[1], c1[2]);
      glVertex2d(x + bw, y1);
      glVertex2d(x, y1);
    }
    glEnd();
    glColor4f(1, 1, 1, 1);
    for (double t : {1.0, 0.75, 0.5, 0.25, 0.0}) {
      char buf[16];
      std::snprintf(buf, sizeof buf, "%.2g", t);
      const double ty = by + bh * (1 - t);
      glRectd(x + bw, ty - 0.5 * s, x + bw + 1.5 * s, ty + 0.5 * s);
      draw_text(buf, x + bw + 5 * s, ty - 3.5 * s, s);
    }
    if (std::isfinite(o.threshold) && o.threshold > 0) {
      const double ty = by + bh * (1 - std::min(o.threshold, 1.0));
      glColor3f(1, 1, 1);
      glRectd(x - 2 * s, ty - s, x + bw + 2 * s, ty + s);
    }
    const double iy = by + bh + pad + 2 * s;
    rect(kInvertedColour, x, iy, x + bw, iy + 8 * s);
    glColor4f(1, 1, 1, 1);
    draw_text("<= 0", x + bw + 4 * s, iy, s);
  }
}
}  // namespace

Vec3 Camera::eye_dir() const {
  return {std::cos(pitch * kDeg) * std::cos(yaw * kDeg), std::cos(pitch * kDeg) * std::sin(yaw * kDeg),
          std::sin(pitch * kDeg)};
}
Vec3 Camera::right() const { return {-std::sin(yaw * kDeg), std::cos(yaw * kDeg), 0}; }
Vec3 Camera::up() const { return cross(right(), -eye_dir()); }

void render_frame(const SceneArrays& s, const Camera& cam, double radius, const Overlay& o, const FrameStyle& st) {
  glViewport(0, 0, st.width, st.height);
  glClearColor(0.2f, 0.21f, 0.24f, 1);
  glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);

  // Background: a quiet vertical gradient, grey enough not to be mistaken for a mesh colour.
  glDisable(GL_DEPTH_TEST);
  glDisable(GL_LIGHTING);
  glMatrixMode(GL_PROJECTION);
  glLoadIdentity();
  glMatrixMode(GL_MODELVIEW);
  glLoadIdentity();
  glBegin(GL_QUADS);
  glColor3f(0.16f, 0.17f, 0.2f);
  glVertex2f(-1, -1);
  glVertex2f(1, -1);
  glColor3f(0.38f, 0.4f, 0.44f);
  glVertex2f(1, 1);
  glVertex2f(-1, 1);
  glEnd();

  // Mesh: orthographic projection around the camera target.
  const double aspect = double(st.width) / std::max(st.height, 1);
  const double depth = 2 * radius + norm(cam.target);
  glMatrixMode(GL_PROJECTION);
  glLoadIdentity();
  glOrtho(-cam.half_height * aspect, cam.half_height * aspect, -cam.half_height, cam.half_height, -depth, depth);
  glMatrixMode(GL_MODELVIEW);
  glLoadIdentity();
  const GLfloat light_dir[] = {0.25f, 0.35f, 1.0f, 0.0f};  // a headlight, a little from the upper left
  glLightfv(GL_LIGHT0, GL_POSITION, light_dir);
  const Vec3 r = cam.right(), u = cam.up(), d = cam.eye_dir(), t = cam.target;
  const GLdouble view[16] = {r.x, u.x, d.x, 0, r.y, u.y, d.y, 0, r.z, u.z, d.z, 0,
                             -dot(r, t), -dot(u, t), -dot(d, t), 1};
  glLoadMatrixd(view);

  glEnable(GL_DEPTH_TEST);
  glDepthFunc(GL_LEQUAL);
  const GLfloat ambient[] = {0.32f, 0.32f, 0.32f, 1}, diffuse[] = {0.68f, 0.68f, 0.68f, 1}, none[] = {0, 0, 0, 1};
  glLightModelfv(GL_LIGHT_MODEL_AMBIENT, none);
  glLightModeli(GL_LIGHT_MODEL_TWO_SIDE, GL_TRUE);
  glLightfv(GL_LIGHT0, GL_AMBIENT, ambient);
  glLightfv(GL_LIGHT0, GL_DIFFUSE, diffuse);
  glLightfv(GL_LIGHT0, GL_SPECULAR, none);
  glEnable(GL_LIGHT0);
  glEnable(GL_LIGHTING);
  glEnable(GL_COLOR_MATERIAL);
  glColorMaterial(GL_FRONT_AND_BACK, GL_AMBIENT_AND_DIFFUSE);
  // Faces pushed back a little so that their edges win the depth test.
  glEnable(GL_POLYGON_OFFSET_FILL);
  glPolygonOffset(1.0f, 1.0f);
  glEnableClientState(GL_VERTEX_ARRAY);
  if (!s.ghost_xyz.empty()) {
    // Front faces only, translucent, drawn first without depth so that the kept elements sit on top.
    glEnable(GL_BLEND);
    glBlendFunc(GL_SRC_ALPHA, GL_ONE_MINUS_SRC_ALPHA);
    glEnable(GL_CULL_FACE);
    glCullFace(GL_BACK);
    glDisable(GL_DEPTH_TEST);
    glDisable(GL_LIGHTING);
    glColor4f(0.85f, 0.87f, 0.9f, 0.22f);
    glVertexPointer(3, GL_FLOAT, 0, s.ghost_xyz.data());
    glDrawArrays(GL_TRIANGLES, 0, GLsizei(s.ghost_xyz.size() / 3));
    glEnable(GL_LIGHTING);
    glEnable(GL_DEPTH_TEST);
    glDisable(GL_CULL_FACE);
    glDisable(GL_BLEND);
  }
  glEnableClientState(GL_COLOR_ARRAY);
  if (!s.tri_xyz.empty()) {
    glEnableClientState(GL_NORMAL_ARRAY);
    glVertexPointer(3, GL_FLOAT, 0, s.tri_xyz.data());
    glNormalPointer(GL_FLOAT, 0, s.tri_normal.data());
    glColorPointer(3, GL_UNSIGNED_BYTE, 0, s.tri_rgb.data());
    glDrawArrays(GL_TRIANGLES, 0, GLsizei(s.tri_xyz.size() / 3));
    glDisableClientState(GL_NORMAL_ARRAY);
  }
  glDisable(GL_POLYGON_OFFSET_FILL);
  glDisable(GL_LIGHTING);
  if (st.edges && !s.line_xyz.empty()) {
    // Edges fade as elements shrink on screen, so that a dense mesh keeps its colours instead of
    // turning into a mesh of dark lines: full strength from 12 pixels per edge down to faint at 3.
    const double px = s.mean_edge * st.height / (2 * cam.half_height) / st.pixel_ratio;
    const float alpha = float(std::clamp((px - 3) / 9, 0.15, 1.0));
    glEnable(GL_BLEND);
    glBlendColor(0, 0, 0, alpha);
    glBlendFunc(GL_CONSTANT_ALPHA, GL_ONE_MINUS_CONSTANT_ALPHA);
    glLineWidth(st.line_width);
    glVertexPointer(3, GL_FLOAT, 0, s.line_xyz.data());
    glColorPointer(3, GL_UNSIGNED_BYTE, 0, s.line_rgb.data());
    glDrawArrays(GL_LINES, 0, GLsizei(s.line_xyz.size() / 3));
    glDisable(GL_BLEND);
  }
  glDisableClientState(GL_COLOR_ARRAY);
  glDisableClientState(GL_VERTEX_ARRAY);

  // Overlay in framebuffer pixels, y down.
  glDisable(GL_DEPTH_TEST);
  glEnable(GL_BLEND);
  glBlendFunc(GL_SRC_ALPHA, GL_ONE_MINUS_SRC_ALPHA);
  glMatrixMode(GL_PROJECTION);
  glLoadIdentity();
  glOrtho(0, st.width, st.height, 0, -1, 1);
  glMatrixMode(GL_MODELVIEW);
  glLoadIdentity();
  const double sc = st.ui_scale, margin = 8 * sc;
  text_panel(o.info, margin, margin, sc);
  text_panel(o.help, margin, st.height - margin - line_count(o.help) * kLineHeight * sc + 2 * sc, sc);
  draw_legend(o, st);
  glDisable(GL_BLEND);
}

}  // namespace hc
