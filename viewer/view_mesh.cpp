#include "view_mesh.h"

// GLFW pulls in GL/gl.h; glext.h gives the framebuffer-object prototypes loaded below.
#include <GLFW/glfw3.h>
#include <GL/glext.h>
#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <filesystem>

#include "render_frame.h"
#include "util/error.h"
#include "view_scene.h"

namespace hc {

namespace {

std::string g_glfw_error;
void on_glfw_error(int, const char* what) { g_glfw_error = what; }

// glfwInit .. glfwTerminate, with the reason when no display can be opened.
struct GlfwSession {
  GlfwSession() {
    glfwSetErrorCallback(on_glfw_error);
    if (!glfwInit())
      throw Error(ErrorKind::BadInput, "cannot open a window: " + g_glfw_error, {},
                  "the viewer needs an X display: set DISPLAY, or run headless with "
                  "xvfb-run -a hexconform view MESH --screenshot out.png");
  }
  ~GlfwSession() { glfwTerminate(); }
  GlfwSession(const GlfwSession&) = delete;
  GlfwSession& operator=(const GlfwSession&) = delete;
};


// Camera looking from direction v, zoomed so that the mesh's bounding box fills the frame.
Camera fitted_camera(const ViewData& d, ViewDirection v, int width, int height) {
  Camera c;
  switch (v) {
    case ViewDirection::Iso: c.yaw = -50, c.pitch = 30; break;
    case ViewDirection::PosX: c.yaw = 0, c.pitch = 0; break;
    case ViewDirection::NegX: c.yaw = 180, c.pitch = 0; break;
    case ViewDirection::PosY: c.yaw = 90, c.pitch = 0; break;
    case ViewDirection::NegY: c.yaw = -90, c.pitch = 0; break;
    case ViewDirection::PosZ: c.yaw = -90, c.pitch = 90; break;
    case ViewDirection::NegZ: c.yaw = -90, c.pitch = -90; break;
  }
  const Vec3 r = c.right(), u = c.up();
  double r0 = INFINITY, r1 = -INFINITY, u0 = INFINITY, u1 = -INFINITY;
  for (int k = 0; k < 8; ++k) {
    const Vec3 p = Vec3{k & 1 ? d.box.max.x : d.box.min.x, k & 2 ? d.box.max.y : d.box.min.y,
                        k & 4 ? d.box.max.z : d.box.min.z} - d.centre;
    r0 = std::min(r0, dot(p, r)), r1 = std::max(r1, dot(p, r));
    u0 = std::min(u0, dot(p, u)), u1 = std::max(u1, dot(p, u));
  }
  const double aspect = double(width) / std::max(height, 1);
  c.target = r * (0.5 * (r0 + r1)) + u * (0.5 * (u0 + u1));
  // A margin for the overlay panels in the corners.
  c.half_height = std::max({0.5 * (u1 - u0), 0.5 * (r1 - r0) / aspect, 1e-3 * d.radius}) * 1.18;
  return c;
}

// Everything the user can change; the scene is rebuilt when the filter or colouring changes.
struct ViewState {
  ColourBy colour = ColourBy::Type;
  ClipAxis clip = ClipAxis::None;
  double clip_pos = 0.5;  // fraction along clip_axis
  Vec3 clip_axis{1, 0, 0};
  double clip_sign = 1;   // +1: the side toward +clip_axis is removed
  bool threshold_on = false;
  double threshold = 0.3;
  bool edges = true;
  bool help = true;
  bool overlay = true;
  Camera cam;
};

void set_clip(ViewState& s, ClipAxis a) {
  s.clip = a;
  if (a == ClipAxis::None) return;
  static const Vec3 axes[3] = {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
  const Vec3 eye = s.cam.eye_dir();
  s.clip_axis = a == ClipAxis::View ? eye : axes[static_cast<int>(a) - 1];
  // Remove the side facing the camera, so that the cut is seen from the front.
  s.clip_sign = dot(eye, s.clip_axis) >= 0 ? 1 : -1;
}

ElementFilter filter_of(const ViewData& d, const ViewState& s, double* clip_value = nullptr) {
  ElementFilter f;
  if (s.clip != ClipAxis::None) {
    const auto [lo, hi] = extent_along(*d.mesh, s.clip_axis);
    const double v = lo + s.clip_pos * (hi - lo);
    if (clip_value) *clip_value = v;
    f.clip = ClipPlane{s.clip_axis * s.clip_sign, v * s.clip_sign};
  }
  if (s.threshold_on) f.below_quality = s.threshold;
  return f;
}

std::string counts_line(const std::array<std::size_t, kNumElemTypes>& n) {
  std::string out;
  for (int t = 0; t < kNumElemTypes; ++t)
    if (n[t]) out += fmt::format("  {} {}", to_string(static_cast<ElemType>(t)), n[t]);
  return out;
}

Overlay make_overlay(const ViewData& d, const SceneArrays& sc, const ViewState& s, const std::string& title,
                     bool interactive, const std::string& status) {
  Overlay o;
  std::size_t total = 0;
  for (auto n : d.count) total += n;
  std::string info = title.empty() ? "hexconform view" : "hexconform view: " + title;
  info += fmt::format("\n{} elements:{}", total, counts_line(d.count));
  info += fmt::format("\nshown {} elements, {} faces", sc.kept, sc.faces);
  if (s.clip != ClipAxis::None) {
    double v = 0;
    filter_of(d, s, &v);
    static const char* names[] = {"", "x", "y", "z", "view"};
    info += s.clip == ClipAxis::View
                ? fmt::format("\nclip across the view at {:.0f}% of the depth", 100 * s.clip_pos)
                : fmt::format("\nclip {} = {:.4g} ({:.0f}%), {} side removed", names[static_cast<int>(s.clip)],
                              v, 100 * s.clip_pos, s.clip_sign > 0 ? "+" : "-");
  }
  if (s.threshold_on) info += fmt::format("\nonly elements with scaled Jacobian < {:.2f}", s.threshold);
  if (sc.kept) info += fmt::format("\nmin scaled Jacobian shown {:.3f}", sc.kept_min_quality);
  if (!status.empty()) info += "\n" + status;
  o.info = info;
  if (interactive && s.help)
    o.help =
        "mouse: left orbit, right/middle or shift+left pan, wheel zoom\n"
        "       ctrl+left drag or ctrl+wheel: move the clip\n"
        "X Y Z: clip along the axis (again: off)  V: clip across the view  N: no clip\n"
        "Up/Down PgUp/PgDn: move the clip  F: flip the removed side\n"
        "T: colour by type  Q: colour by quality  E: edges\n"
        "B: only elements below the threshold  [ ]: threshold -/+ 0.05\n"
        "R: reset view  0: iso  1-6: from +x -x +y -y +z -z\n"
        "S: save screenshot  H: help  O: all text on/off  Esc: quit";
  if (s.colour == ColourBy::Type) {
    for (int t = 0; t < kNumElemTypes; ++t)
      if (d.count[t]) {
        const auto et = static_cast<ElemType>(t);
        o.legend.push_back({type_colour(et), fmt::format("{} {}", to_string(et), sc.kept_count[t])});
      }
  } else {
    o.quality_bar = true;
    if (s.threshold_on) o.threshold = s.threshold;
  }
  return o;
}

// Framebuffer objects for offscreen rendering (GL 3.0 / ARB_framebuffer_object), loaded at run time.
struct FboApi {
  PFNGLGENFRAMEBUFFERSPROC gen_fb = nullptr;
  PFNGLBINDFRAMEBUFFERPROC bind_fb = nullptr;
  PFNGLDELETEFRAMEBUFFERSPROC del_fb = nullptr;
  PFNGLGENRENDERBUFFERSPROC gen_rb = nullptr;
  PFNGLBINDRENDERBUFFERPROC bind_rb = nullptr;
  PFNGLDELETERENDERBUFFERSPROC del_rb = nullptr;
  PFNGLRENDERBUFFERSTORAGEPROC rb_storage = nullptr;
  PFNGLFRAMEBUFFERRENDERBUFFERPROC fb_rb = nullptr;
  PFNGLCHECKFRAMEBUFFERSTATUSPROC status = nullptr;
  bool load() {
    gen_fb = reinterpret_cast<PFNGLGENFRAMEBUFFERSPROC>(glfwGetProcAddress("glGenFramebuffers"));
    bind_fb = reinterpret_cast<PFNGLBINDFRAMEBUFFERPROC>(glfwGetProcAddress("glBindFramebuffer"));
    del_fb = reinterpret_cast<PFNGLDELETEFRAMEBUFFERSPROC>(glfwGetProcAddress("glDeleteFramebuffers"));
    gen_rb = reinterpret_cast<PFNGLGENRENDERBUFFERSPROC>(glfwGetProcAddress("glGenRenderbuffers"));
    bind_rb = reinterpret_cast<PFNGLBINDRENDERBUFFERPROC>(glfwGetProcAddress("glBindRenderbuffer"));
    del_rb = reinterpret_cast<PFNGLDELETERENDERBUFFERSPROC>(glfwGetProcAddress("glDeleteRenderbuffers"));
    rb_storage = reinterpret_cast<PFNGLRENDERBUFFERSTORAGEPROC>(glfwGetProcAddress("glRenderbufferStorage"));
    fb_rb = reinterpret_cast<PFNGLFRAMEBUFFERRENDERBUFFERPROC>(glfwGetProcAddress("glFramebufferRenderbuffer"));
    status = reinterpret_cast<PFNGLCHECKFRAMEBUFFERSTATUSPROC>(glfwGetProcAddress("glCheckFramebufferStatus"));
    return gen_fb && bind_fb && del_fb && gen_rb && bind_rb && del_rb && rb_storage && fb_rb && status;
  }
};

// Reads the bound framebuffer (w x h, bottom-up) and box-filters it down by ss into a top-down image.
RgbImage read_pixels(int w, int h, int ss) {
  std::vector<std::uint8_t> raw(std::size_t(w) * h * 3);
  glPixelStorei(GL_PACK_ALIGNMENT, 1);
  glReadPixels(0, 0, w, h, GL_RGB, GL_UNSIGNED_BYTE, raw.data());
  RgbImage img;
  img.width = w / ss;
  img.height = h / ss;
  img.rgb.resize(std::size_t(img.width) * img.height * 3);
  for (int y = 0; y < img.height; ++y)
    for (int x = 0; x < img.width; ++x)
      for (int k = 0; k < 3; ++k) {
        int sum = 0;
        for (int dy = 0; dy < ss; ++dy)
          for (int dx = 0; dx < ss; ++dx) sum += raw[3 * ((std::size_t(h) - 1 - (y * ss + dy)) * w + x * ss + dx) + k];
        img.rgb[3 * (std::size_t(y) * img.width + x) + k] = static_cast<std::uint8_t>((sum + ss * ss / 2) / (ss * ss));
      }
  return img;
}

// Font pixels grow with the image: 1 up to ~700 pixels, 2 for a typical window, 3 for 4K.
double ui_scale(int width, int height) { return std::clamp(std::round(std::min(width, height) / 560.0), 1.0, 4.0); }

void check_size(const ViewOptions& opt) {
  if (opt.width < 16 || opt.height < 16 || opt.width > 8192 || opt.height > 8192)
    throw Error(ErrorKind::BadInput, fmt::format("image size {}x{} out of range", opt.width, opt.height), {},
                "use --size WxH with 16..8192 pixels per side");
}

ViewState initial_state(const ViewData& d, const ViewOptions& opt) {
  ViewState s;
  s.colour = opt.colour;
  s.edges = opt.edges;
  s.overlay = opt.overlay;
  s.cam = fitted_camera(d, opt.view, opt.width, opt.height);
  s.clip_pos = std::clamp(opt.clip_position, 0.0, 1.0);
  set_clip(s, opt.clip);
  if (opt.threshold) {
    s.threshold_on = true;
    s.threshold = *opt.threshold;
  }
  return s;
}

// The interactive window: input changes the state, the scene is rebuilt only when the filter or
// the colouring changes, and frames are drawn only when something changed.
class Window {
 public:
  Window(const Mesh& m, const ViewOptions& opt) : opt_(opt), data_(make_view_data(m)), s_(initial_state(data_, opt)) {}

  void run() {
    // No multisampling: on software OpenGL (llvmpipe) it costs more than the whole mesh.
    const std::string title = opt_.title.empty() ? "hexconform view" : "hexconform view: " + opt_.title;
    win_ = glfwCreateWindow(opt_.width, opt_.height, title.c_str(), nullptr, nullptr);
    if (!win_) throw Error(ErrorKind::BadInput, "cannot open an OpenGL window: " + g_glfw_error);
    glfwMakeContextCurrent(win_);
    glfwSwapInterval(1);
    glfwSetWindowUserPointer(win_, this);
    glfwSetKeyCallback(win_, [](GLFWwindow* w, int key, int, int action, int mods) {
      if (action != GLFW_RELEASE) self(w)->on_key(key, mods);
    });
    glfwSetMouseButtonCallback(win_, [](GLFWwindow* w, int button, int action, int mods) {
      self(w)->on_button(button, action, mods);
    });
    glfwSetCursorPosCallback(win_, [](GLFWwindow* w, double x, double y) { self(w)->on_move(x, y); });
    glfwSetScrollCallback(win_, [](GLFWwindow* w, double, double dy) { self(w)->on_scroll(dy); });
    glfwSetFramebufferSizeCallback(win_, [](GLFWwindow* w, int, int) { self(w)->redraw_ = true; });
    glfwSetWindowRefreshCallback(win_, [](GLFWwindow* w) { self(w)->redraw_ = true; });
    rebuild();
    while (!glfwWindowShouldClose(win_)) {
      if (rebuild_) rebuild();
      if (redraw_) draw();
      glfwWaitEvents();
    }
    glfwDestroyWindow(win_);
  }

 private:
  static Window* self(GLFWwindow* w) { return static_cast<Window*>(glfwGetWindowUserPointer(w)); }

  void rebuild() {
    const auto t0 = std::chrono::steady_clock::now();
    scene_ = build_scene(data_, filter_of(data_, s_), s_.colour);
    build_ms_ = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    rebuild_ = false;
    redraw_ = true;
  }

  void draw() {
    int fw, fh, ww, wh;
    glfwGetFramebufferSize(win_, &fw, &fh);
    glfwGetWindowSize(win_, &ww, &wh);
    const double px = ww > 0 ? double(fw) / ww : 1;  // framebuffer pixels per window unit (HiDPI)
    FrameStyle st{fw, fh, ui_scale(ww, wh) * px, px, float(px), s_.edges};
    const auto t0 = std::chrono::steady_clock::now();
    const std::string status =
        status_.empty() ? fmt::format("scene built in {:.0f} ms, last frame drawn in {:.0f} ms", build_ms_, frame_ms_)
                        : status_;
    render_frame(scene_, s_.cam, data_.radius, overlay(status), st);
    if (save_) {
      save_ = false;
      glReadBuffer(GL_BACK);
      const auto img = read_pixels(fw, fh, 1);
      for (int i = 1;; ++i) {
        const std::filesystem::path p = fmt::format("hexconform-view-{}.png", i);
        if (std::filesystem::exists(p)) continue;
        write_png(p, img);
        status_ = "saved " + p.string();
        break;
      }
      render_frame(scene_, s_.cam, data_.radius, overlay(status_), st);
    }
    glfwSwapBuffers(win_);
    frame_ms_ = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    redraw_ = false;
  }

  Overlay overlay(const std::string& status) const {
    return s_.overlay ? make_overlay(data_, scene_, s_, opt_.title, true, status) : Overlay{};
  }

  void move_clip(double delta) {
    if (s_.clip == ClipAxis::None) return;
    s_.clip_pos = std::clamp(s_.clip_pos + delta, 0.0, 1.0);
    rebuild_ = true;
  }

  void on_key(int key, int mods) {
    status_.clear();
    auto toggle_clip = [&](ClipAxis a) {
      set_clip(s_, s_.clip == a ? ClipAxis::None : a);
      rebuild_ = true;
    };
    auto set_view = [&](ViewDirection v) {
      int w, h;
      glfwGetWindowSize(win_, &w, &h);
      s_.cam = fitted_camera(data_, v, w, h);
    };
    switch (key) {
      case GLFW_KEY_ESCAPE: glfwSetWindowShouldClose(win_, GLFW_TRUE); break;
      case GLFW_KEY_X: toggle_clip(ClipAxis::X); break;
      case GLFW_KEY_Y: toggle_clip(ClipAxis::Y); break;
      case GLFW_KEY_Z: toggle_clip(ClipAxis::Z); break;
      case GLFW_KEY_V: set_clip(s_, ClipAxis::View); rebuild_ = true; break;
      case GLFW_KEY_N: set_clip(s_, ClipAxis::None); rebuild_ = true; break;
      case GLFW_KEY_UP: move_clip(mods & GLFW_MOD_SHIFT ? 0.002 : 0.01); break;
      case GLFW_KEY_DOWN: move_clip(mods & GLFW_MOD_SHIFT ? -0.002 : -0.01); break;
      case GLFW_KEY_PAGE_UP: move_clip(0.1); break;
      case GLFW_KEY_PAGE_DOWN: move_clip(-0.1); break;
      case GLFW_KEY_F:
        if (s_.clip != ClipAxis::None) s_.clip_sign = -s_.clip_sign, rebuild_ = true;
        break;
      case GLFW_KEY_T: s_.colour = ColourBy::Type; rebuild_ = true; break;
      case GLFW_KEY_Q: s_.colour = ColourBy::Quality; rebuild_ = true; break;
      case GLFW_KEY_E: s_.edges = !s_.edges; break;
      case GLFW_KEY_B: s_.threshold_on = !s_.threshold_on; rebuild_ = true; break;
      case GLFW_KEY_LEFT_BRACKET:
      case GLFW_KEY_RIGHT_BRACKET:
        s_.threshold = std::clamp(s_.threshold + (key == GLFW_KEY_LEFT_BRACKET ? -0.05 : 0.05), -1.0, 1.05);
        s_.threshold = std::round(s_.threshold * 100) / 100;
        rebuild_ = s_.threshold_on;
        break;
      case GLFW_KEY_R: set_view(opt_.view); break;
      case GLFW_KEY_0: set_view(ViewDirection::Iso); break;
      case GLFW_KEY_1: set_view(ViewDirection::PosX); break;
      case GLFW_KEY_2: set_view(ViewDirection::NegX); break;
      case GLFW_KEY_3: set_view(ViewDirection::PosY); break;
      case GLFW_KEY_4: set_view(ViewDirection::NegY); break;
      case GLFW_KEY_5: set_view(ViewDirection::PosZ); break;
      case GLFW_KEY_6: set_view(ViewDirection::NegZ); break;
      case GLFW_KEY_S: save_ = true; break;
      case GLFW_KEY_H: s_.help = !s_.help; break;
      case GLFW_KEY_O: s_.overlay = !s_.overlay; break;
      default: return;
    }
    redraw_ = true;
  }

  void on_button(int button, int action, int mods) {
    if (action == GLFW_RELEASE) {
      drag_ = Drag::None;
      return;
    }
    glfwGetCursorPos(win_, &last_x_, &last_y_);
    if (button == GLFW_MOUSE_BUTTON_LEFT)
      drag_ = mods & GLFW_MOD_CONTROL ? Drag::Clip : (mods & GLFW_MOD_SHIFT ? Drag::Pan : Drag::Orbit);
    else
      drag_ = Drag::Pan;
  }

  void on_move(double x, double y) {
    const double dx = x - last_x_, dy = y - last_y_;
    last_x_ = x, last_y_ = y;
    if (drag_ == Drag::None) return;
    int w, h;
    glfwGetWindowSize(win_, &w, &h);
    switch (drag_) {
      case Drag::Orbit:
        s_.cam.yaw -= 0.4 * dx;
        s_.cam.pitch = std::clamp(s_.cam.pitch + 0.4 * dy, -90.0, 90.0);
        break;
      case Drag::Pan: {
        const double per_px = 2 * s_.cam.half_height / std::max(h, 1);
        s_.cam.target = s_.cam.target - s_.cam.right() * (dx * per_px) + s_.cam.up() * (dy * per_px);
        break;
      }
      case Drag::Clip: move_clip(-dy / std::max(h, 1)); break;
      case Drag::None: break;
    }
    redraw_ = true;
  }

  void on_scroll(double dy) {
    if (glfwGetKey(win_, GLFW_KEY_LEFT_CONTROL) == GLFW_PRESS || glfwGetKey(win_, GLFW_KEY_RIGHT_CONTROL) == GLFW_PRESS)
      move_clip(0.02 * dy);
    else
      s_.cam.half_height *= std::pow(0.88, dy);
    redraw_ = true;
  }

  enum class Drag { None, Orbit, Pan, Clip };
  ViewOptions opt_;
  ViewData data_;
  ViewState s_;
  SceneArrays scene_;
  GLFWwindow* win_ = nullptr;
  Drag drag_ = Drag::None;
  double last_x_ = 0, last_y_ = 0, build_ms_ = 0, frame_ms_ = 0;
  bool rebuild_ = true, redraw_ = true, save_ = false;
  std::string status_;
};

}  // namespace

RgbImage render_image(const Mesh& m, const ViewOptions& opt) {
  check_size(opt);
  const ViewData d = make_view_data(m);
  const ViewState s = initial_state(d, opt);
  const SceneArrays scene = build_scene(d, filter_of(d, s), s.colour);

  GlfwSession glfw;
  glfwWindowHint(GLFW_VISIBLE, GLFW_FALSE);
  GLFWwindow* win = glfwCreateWindow(64, 64, "hexconform view", nullptr, nullptr);
  if (!win) throw Error(ErrorKind::BadInput, "cannot create an OpenGL context: " + g_glfw_error);
  glfwMakeContextCurrent(win);
  FboApi fbo;
  if (!fbo.load()) {
    glfwDestroyWindow(win);
    throw Error(ErrorKind::Internal, "the OpenGL driver has no framebuffer objects (needs OpenGL 3.0 or ARB_framebuffer_object)");
  }
  // Rendered at twice the size and averaged down: smooth edges without relying on multisampling.
  GLint max_rb = 0;
  glGetIntegerv(GL_MAX_RENDERBUFFER_SIZE, &max_rb);
  const int ss = (2 * std::max(opt.width, opt.height) <= max_rb) ? 2 : 1;
  const int w = opt.width * ss, h = opt.height * ss;
  GLuint fb = 0, rb[2] = {0, 0};
  fbo.gen_fb(1, &fb);
  fbo.bind_fb(GL_FRAMEBUFFER, fb);
  fbo.gen_rb(2, rb);
  fbo.bind_rb(GL_RENDERBUFFER, rb[0]);
  fbo.rb_storage(GL_RENDERBUFFER, GL_RGBA8, w, h);
  fbo.fb_rb(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER, rb[0]);
  fbo.bind_rb(GL_RENDERBUFFER, rb[1]);
  fbo.rb_storage(GL_RENDERBUFFER, GL_DEPTH_COMPONENT24, w, h);
  fbo.fb_rb(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_RENDERBUFFER, rb[1]);
  RgbImage img;
  const bool complete = fbo.status(GL_FRAMEBUFFER) == GL_FRAMEBUFFER_COMPLETE;
  if (complete) {
    FrameStyle st{w, h, ui_scale(opt.width, opt.height) * ss, double(ss), 1.25f * ss, s.edges};
    render_frame(scene, s.cam, d.radius, opt.overlay ? make_overlay(d, scene, s, opt.title, false, {}) : Overlay{}, st);
    glFinish();
    img = read_pixels(w, h, ss);
  }
  fbo.bind_fb(GL_FRAMEBUFFER, 0);
  fbo.del_rb(2, rb);
  fbo.del_fb(1, &fb);
  glfwDestroyWindow(win);
  if (!complete) throw Error(ErrorKind::Internal, fmt::format("cannot create a {}x{} offscreen framebuffer", w, h));
  return img;
}

int view_mesh(const Mesh& m, const ViewOptions& opt) {
  if (m.num_elements() == 0) throw Error(ErrorKind::BadInput, "the mesh has no elements to show");
  if (!opt.screenshot.empty()) {
    write_png(opt.screenshot, render_image(m, opt));
    return 0;
  }
  check_size(opt);
  GlfwSession glfw;
  Window w(m, opt);
  w.run();
  return 0;
}

}  // namespace hc
