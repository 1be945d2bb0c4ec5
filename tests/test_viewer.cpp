// The viewer: visible-face selection and clipping on tiny inline meshes, the PNG encoder, and
// screenshots under a private Xvfb whose pixels must show what the options ask for.
#include <gtest/gtest.h>

#ifdef HEXCONFORM_HAVE_VIEWER

#include <poll.h>
#include <signal.h>
#include <fcntl.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>
#include <zlib.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <thread>

#include "io/mesh_io.h"
#include "mesh/element_tables.h"
#include "mesh/topology.h"
#include "viewer/colour_map.h"
#include "viewer/element_filter.h"
#include "viewer/png_write.h"
#include "viewer/view_mesh.h"
#include "viewer/view_scene.h"
#include "viewer/visible_faces.h"

// Last: Xlib's macros (None, Bool, Status) would clash with the headers above.
#ifdef HC_HAVE_X11
#include <X11/Xlib.h>
#include <X11/Xutil.h>
#include <X11/keysym.h>
#endif


using namespace hc;
namespace fs = std::filesystem;

namespace {

// A block of nx*ny*nz cells, gently warped so that element quality varies: the two columns of
// cells at low x are split into prisms (quad sides conform to the hexes), an interior core of cells
// into six tets each, the rest are hexes. The tets cannot be seen from outside.
Mesh sample_block(int nx = 8, int ny = 6, int nz = 5) {
  Mesh m;
  auto id = [&](int i, int j, int k) { return i + (nx + 1) * (j + (ny + 1) * k); };
  for (int k = 0; k <= nz; ++k)
    for (int j = 0; j <= ny; ++j)
      for (int i = 0; i <= nx; ++i)
        m.nodes.push_back({i + 0.12 * std::sin(1.3 * j + 0.7 * k), j + 0.1 * std::sin(0.9 * i), k + 0.08 * i * j / nx});
  for (int k = 0; k < nz; ++k)
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i < nx; ++i) {
        const std::int32_t c[8] = {id(i, j, k),         id(i + 1, j, k),         id(i + 1, j + 1, k),
                                   id(i, j + 1, k),     id(i, j, k + 1),         id(i + 1, j, k + 1),
                                   id(i + 1, j + 1, k + 1), id(i, j + 1, k + 1)};
        if (i < 2) {
          m.block(ElemType::Prism6).add({c[0], c[1], c[2], c[4], c[5], c[6]});
          m.block(ElemType::Prism6).add({c[0], c[2], c[3], c[4], c[6], c[7]});
        } else if (i >= 3 && i <= 5 && j >= 2 && j <= 3 && k >= 1 && k <= 3) {
          // Freudenthal split: one tet per path 000 -> 111 along the axes in each order.
          const int perms[6][3] = {{0, 1, 2}, {0, 2, 1}, {1, 0, 2}, {1, 2, 0}, {2, 0, 1}, {2, 1, 0}};
          auto corner = [&](int bits) { return c[(bits & 4 ? 4 : 0) + std::array{0, 1, 3, 2}[bits & 3]]; };
          for (const auto& p : perms) {
            int b1 = 1 << p[0], b2 = b1 | (1 << p[1]);
            std::array<std::int32_t, 4> t{corner(0), corner(b1), corner(b2), corner(7)};
            const Vec3 &a = m.nodes[t[0]], &b = m.nodes[t[1]], &cc = m.nodes[t[2]], &d = m.nodes[t[3]];
            if (triple(b - a, cc - a, d - a) < 0) std::swap(t[1], t[2]);
            m.block(ElemType::Tet4).add({t[0], t[1], t[2], t[3]});
          }
        } else {
          m.block(ElemType::Hex8).add(std::span<const std::int32_t>(c, 8));
        }
      }
  return m;
}

Mesh unit_hex_block(int n) {
  Mesh m;
  auto id = [&](int i, int j, int k) { return i + (n + 1) * (j + (n + 1) * k); };
  for (int k = 0; k <= n; ++k)
    for (int j = 0; j <= n; ++j)
      for (int i = 0; i <= n; ++i) m.nodes.push_back({double(i), double(j), double(k)});
  for (int k = 0; k < n; ++k)
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i)
        m.block(ElemType::Hex8).add({id(i, j, k), id(i + 1, j, k), id(i + 1, j + 1, k), id(i, j + 1, k),
                                     id(i, j, k + 1), id(i + 1, j, k + 1), id(i + 1, j + 1, k + 1),
                                     id(i, j + 1, k + 1)});
  return m;
}

}  // namespace

TEST(VisibleFaces, AllKeptGivesTheBoundary) {
  const Mesh m = sample_block();
  const FaceTable t = build_face_table(m);
  const std::vector<std::uint8_t> keep(m.num_elements(), 1);
  const auto vis = visible_faces(t, keep);
  // Same answer as the topology module's boundary (which groups faces its own way).
  EXPECT_EQ(vis.size(), boundary_faces(m).size());
  std::size_t uses = 0;
  for (const auto& b : m.blocks) uses += b.size() * element_table(b.type).faces.size();
  EXPECT_EQ(t.uses.size(), uses);
}

TEST(VisibleFaces, ExactCountsOnAHexBlock) {
  const Mesh m = unit_hex_block(3);  // 27 hexes
  const FaceTable t = build_face_table(m);
  EXPECT_EQ(t.num_groups(), 3u * 4 * 9);  // 108 distinct quads: 3 directions x 4 planes x 9
  std::vector<std::uint8_t> keep(27, 1);
  EXPECT_EQ(visible_faces(t, keep).size(), 54u);
  keep.assign(27, 0);
  keep[13] = 1;  // the centre hex alone: its 6 faces, outward
  const auto one = visible_faces(t, keep);
  ASSERT_EQ(one.size(), 6u);
  for (const auto& u : one) EXPECT_EQ(u.elem, 13u);
  keep.assign(27, 0);
  EXPECT_TRUE(visible_faces(t, keep).empty());
}

TEST(ElementFilter, ClipRemovesWholeElementsAndKeepsCutOnes) {
  const Mesh m = unit_hex_block(3);
  ElementFilter f;
  f.clip = ClipPlane{{1, 0, 0}, 1.5};  // cuts the middle layer of hexes: they stay whole
  auto keep = kept_elements(m, {}, f);
  EXPECT_EQ(std::count(keep.begin(), keep.end(), 1), 18);
  f.clip = ClipPlane{{-1, 0, 0}, -1.2};  // removes the layer x in [0, 1]: all its corners have x < 1.2
  keep = kept_elements(m, {}, f);
  EXPECT_EQ(std::count(keep.begin(), keep.end(), 1), 18);
  const FaceTable t = build_face_table(m);
  // a 3x3x2 box of hexes shows 2*(3*3) + 2*(3*2) + 2*(3*2) = 42 faces.
  EXPECT_EQ(visible_faces(t, keep).size(), 42u);
  const auto [lo, hi] = extent_along(m, {0, 0, 1});
  EXPECT_EQ(lo, 0);
  EXPECT_EQ(hi, 3);
}

TEST(ElementFilter, ThresholdKeepsOnlyPoorElements) {
  const Mesh m = sample_block();
  const ViewData d = make_view_data(m);
  ElementFilter f;
  f.below_quality = 0.5;
  const auto keep = kept_elements(m, d.quality, f);
  std::size_t expect = 0;
  for (double q : d.quality) expect += q < 0.5;
  EXPECT_EQ(std::size_t(std::count(keep.begin(), keep.end(), 1)), expect);
  EXPECT_GT(expect, 0u);  // the tets of the core (Freudenthal tets have scaled Jacobian ~0.41)
  EXPECT_LT(expect, m.num_elements());
}

TEST(Png, EncodesWhatZlibDecodes) {
  RgbImage img;
  img.width = 3;
  img.height = 2;
  img.rgb = {255, 0, 0, 0, 255, 0, 0, 0, 255, 10, 20, 30, 40, 50, 60, 70, 80, 90};
  const auto png = encode_png(img);
  ASSERT_GT(png.size(), 8u + 25 + 12 + 12);
  EXPECT_EQ(std::string(png.begin() + 1, png.begin() + 4), "PNG");
  EXPECT_EQ(std::string(png.begin() + 12, png.begin() + 16), "IHDR");
  EXPECT_EQ(png[19], 3);  // width low byte
  EXPECT_EQ(png[23], 2);  // height low byte
  // IDAT follows IHDR (8 + 4 + 4 + 13 + 4 bytes): inflate it, expect filter byte 0 and the rows.
  const std::size_t at = 33;
  const std::uint32_t len = (png[at] << 24) | (png[at + 1] << 16) | (png[at + 2] << 8) | png[at + 3];
  EXPECT_EQ(std::string(png.begin() + at + 4, png.begin() + at + 8), "IDAT");
  std::vector<std::uint8_t> raw(2 * (1 + 9));
  uLongf rawlen = raw.size();
  ASSERT_EQ(uncompress(raw.data(), &rawlen, png.data() + at + 8, len), Z_OK);
  ASSERT_EQ(rawlen, raw.size());
  EXPECT_EQ(raw[0], 0);
  EXPECT_EQ(raw[10], 0);
  EXPECT_EQ(std::vector<std::uint8_t>(raw.begin() + 1, raw.begin() + 10), std::vector<std::uint8_t>(img.rgb.begin(), img.rgb.begin() + 9));
  // The CRC of IEND is fixed by the format.
  EXPECT_EQ(png[png.size() - 4], 0xAE);
  EXPECT_EQ(png[png.size() - 1], 0x82);
}

// ---- Screenshots under a private X server --------------------------------------------------------

namespace {

// Starts a private Xvfb for the whole suite and points DISPLAY at it. Xvfb picks a free display
// itself (-displayfd), so parallel test processes never share or race for one.
class Xvfb : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    int fd[2];
    if (pipe(fd) != 0) {
      why_ = "pipe() failed";
      return;
    }
    // fork/exec rather than posix_spawn: the child asks to die with this test process (even on a
    // crash), and its output goes to /dev/null so that an Xvfb can never hold CTest's pipes open.
    const std::string wfd = std::to_string(fd[1]);
    const pid_t parent = getpid();
    const pid_t pid = fork();
    if (pid == 0) {
      prctl(PR_SET_PDEATHSIG, SIGTERM);
      if (getppid() != parent) _exit(127);
      close(fd[0]);
      const int devnull = open("/dev/null", O_RDWR);
      dup2(devnull, 0), dup2(devnull, 1), dup2(devnull, 2);
      // -noreset: by default the server resets when its last client leaves, and a client
      // connecting during the reset is refused (the screenshot tests flaked on it).
      execlp("Xvfb", "Xvfb", "-displayfd", wfd.c_str(), "-screen", "0", "1280x1024x24", "-nolisten", "tcp",
             "-noreset", static_cast<char*>(nullptr));
      _exit(127);
    }
    close(fd[1]);
    if (pid < 0) {
      close(fd[0]);
      why_ = "fork() failed";
      return;
    }
    // Xvfb writes the display number and a newline once it accepts connections.
    std::string num;
    pollfd p{fd[0], POLLIN, 0};
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(20);
    while (num.find('\n') == std::string::npos && std::chrono::steady_clock::now() < deadline) {
      if (poll(&p, 1, 200) <= 0) continue;
      char buf[16];
      const ssize_t n = read(fd[0], buf, sizeof buf);
      if (n <= 0) break;  // Xvfb exited
      num.append(buf, std::size_t(n));
    }
    close(fd[0]);
    if (num.find('\n') == std::string::npos) {
      kill(pid, SIGTERM);
      waitpid(pid, nullptr, 0);
      why_ = "Xvfb did not start (is it installed? apt-get install xvfb)";
      return;
    }
    pid_ = pid;
    setenv("DISPLAY", (":" + num.substr(0, num.find('\n'))).c_str(), 1);
    setenv("LIBGL_ALWAYS_SOFTWARE", "1", 1);
  }
  static void TearDownTestSuite() {
    if (pid_ > 0) {
      kill(pid_, SIGTERM);
      waitpid(pid_, nullptr, 0);
      pid_ = 0;
    }
  }
  void SetUp() override {
    if (pid_ <= 0) GTEST_SKIP() << "no X server for the screenshot tests: " << why_;
  }
  static inline pid_t pid_ = 0;
  static inline std::string why_;
};

// Hue in degrees and saturation of a pixel (HSV).
void hue_sat(const std::uint8_t* p, double& hue, double& sat, double& val) {
  const double r = p[0] / 255.0, g = p[1] / 255.0, b = p[2] / 255.0;
  const double mx = std::max({r, g, b}), mn = std::min({r, g, b}), c = mx - mn;
  val = mx;
  sat = mx > 0 ? c / mx : 0;
  if (c <= 0) {
    hue = 0;
    return;
  }
  double h = mx == r ? std::fmod((g - b) / c, 6.0) : (mx == g ? (b - r) / c + 2 : (r - g) / c + 4);
  hue = 60 * (h < 0 ? h + 6 : h);
}

// Pixels of the image (inside the central box, away from legend and text) whose hue is that of colour c.
std::size_t count_like(const RgbImage& img, const Rgb& c) {
  double h0, s0, v0;
  hue_sat(c.data(), h0, s0, v0);
  std::size_t n = 0;
  for (int y = img.height / 5; y < img.height * 4 / 5; ++y)
    for (int x = img.width / 5; x < img.width * 4 / 5; ++x) {
      double h, s, v;
      hue_sat(img.pixel(x, y), h, s, v);
      const double dh = std::min(std::abs(h - h0), 360 - std::abs(h - h0));
      n += s > 0.45 && v > 0.12 && dh < 12;
    }
  return n;
}

std::size_t differing_pixels(const RgbImage& a, const RgbImage& b) {
  std::size_t n = 0;
  for (std::size_t i = 0; i + 2 < a.rgb.size(); i += 3) {
    int d = 0;
    for (int k = 0; k < 3; ++k) d = std::max(d, std::abs(int(a.rgb[i + k]) - int(b.rgb[i + k])));
    n += d > 40;
  }
  return n;
}

// Colour counts are taken on the mesh alone: no text or legend drawn.
ViewOptions small(ViewOptions o = {}) {
  o.width = 480;
  o.height = 360;
  o.overlay = false;
  return o;
}

// Decodes the PNGs write_png makes (RGB, filter 0 on every row).
RgbImage read_own_png(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  const std::vector<std::uint8_t> b((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  auto u32 = [&](std::size_t at) { return std::uint32_t(b[at]) << 24 | b[at + 1] << 16 | b[at + 2] << 8 | b[at + 3]; };
  RgbImage img;
  std::vector<std::uint8_t> z;
  for (std::size_t at = 8; at + 12 <= b.size();) {
    const std::uint32_t len = u32(at);
    const std::string type(b.begin() + at + 4, b.begin() + at + 8);
    if (type == "IHDR") img.width = int(u32(at + 8)), img.height = int(u32(at + 12));
    if (type == "IDAT") z.insert(z.end(), b.begin() + at + 8, b.begin() + at + 8 + len);
    at += 12 + len;
  }
  const std::size_t row = std::size_t(img.width) * 3;
  std::vector<std::uint8_t> raw((row + 1) * img.height);
  uLongf n = raw.size();
  if (img.width <= 0 || uncompress(raw.data(), &n, z.data(), z.size()) != Z_OK || n != raw.size()) return {};
  for (int y = 0; y < img.height; ++y) {
    if (raw[y * (row + 1)] != 0) return {};
    img.rgb.insert(img.rgb.end(), raw.begin() + y * (row + 1) + 1, raw.begin() + (y + 1) * (row + 1));
  }
  return img;
}

const fs::path kTmp = HC_TEST_TMP;

}  // namespace

TEST_F(Xvfb, ScreenshotIsNotBlankAndShowsTypeColours) {
  const Mesh m = sample_block();
  const RgbImage img = render_image(m, small());
  ASSERT_EQ(img.width, 480);
  ASSERT_EQ(img.height, 360);
  write_png(kTmp / "viewer_type.png", img);
  // Not blank: many distinct colours, and the outside hex and prism colours are there.
  std::vector<std::uint32_t> colours;
  for (std::size_t i = 0; i < img.rgb.size(); i += 3)
    colours.push_back(img.rgb[i] << 16 | img.rgb[i + 1] << 8 | img.rgb[i + 2]);
  std::sort(colours.begin(), colours.end());
  EXPECT_GT(std::unique(colours.begin(), colours.end()) - colours.begin(), 100);
  EXPECT_GT(count_like(img, type_colour(ElemType::Hex8)), 5000u);
  EXPECT_GT(count_like(img, type_colour(ElemType::Prism6)), 1000u);
  // The tets are all inside: none seen without a clip.
  EXPECT_LT(count_like(img, type_colour(ElemType::Tet4)), 20u);

  // With the overlay, the legend (top right) has a swatch for every type, tets included, and
  // the counts (top left) are white text.
  ViewOptions o = small();
  o.overlay = true;
  const RgbImage ov = render_image(m, o);
  write_png(kTmp / "viewer_type_overlay.png", ov);
  auto count_in = [&](int x0, int y0, int x1, int y1, auto pred) {
    std::size_t n = 0;
    for (int y = y0; y < y1; ++y)
      for (int x = x0; x < x1; ++x) n += pred(ov.pixel(x, y));
    return n;
  };
  for (ElemType t : {ElemType::Hex8, ElemType::Prism6, ElemType::Tet4}) {
    const Rgb c = type_colour(t);
    EXPECT_GT(count_in(360, 0, 480, 60, [&](const std::uint8_t* p) { return p[0] == c[0] && p[1] == c[1] && p[2] == c[2]; }), 20u)
        << to_string(t);
  }
  EXPECT_GT(count_in(0, 0, 240, 60, [](const std::uint8_t* p) { return p[0] > 240 && p[1] > 240 && p[2] > 240; }), 200u);
}

TEST_F(Xvfb, ClipShowsInteriorElements) {
  const Mesh m = sample_block();
  ViewOptions o = small();
  o.clip = ClipAxis::Y;
  o.clip_position = 0.5;
  const RgbImage img = render_image(m, o);
  write_png(kTmp / "viewer_type_clip_y.png", img);
  EXPECT_GT(count_like(img, type_colour(ElemType::Hex8)), 3000u);
  EXPECT_GT(count_like(img, type_colour(ElemType::Prism6)), 500u);
  EXPECT_GT(count_like(img, type_colour(ElemType::Tet4)), 1000u);
  // Across the view direction, too.
  o.clip = ClipAxis::View;
  const RgbImage view = render_image(m, o);
  write_png(kTmp / "viewer_type_clip_view.png", view);
  EXPECT_GT(count_like(view, type_colour(ElemType::Tet4)), 500u);
}

TEST_F(Xvfb, QualityColouringDiffersFromTypeColouring) {
  const Mesh m = sample_block();
  ViewOptions o = small();
  o.clip = ClipAxis::X;
  const RgbImage type = render_image(m, o);
  o.colour = ColourBy::Quality;
  const RgbImage quality = render_image(m, o);
  write_png(kTmp / "viewer_quality_clip_x.png", quality);
  // The prisms (scaled Jacobian ~0.7: yellow-green) and the tets (~0.34..0.41: orange) change
  // colour; the near-perfect hexes stay blue in both.
  EXPECT_GT(differing_pixels(type, quality), std::size_t(480 * 360 / 20));
  EXPECT_GT(count_like(quality, quality_colour(0.7)), 2000u);
  EXPECT_LT(count_like(type, quality_colour(0.7)), 20u);
  EXPECT_GT(count_like(quality, quality_colour(0.38)), 500u);
  EXPECT_LT(count_like(quality, type_colour(ElemType::Tet4)), 20u);
}

TEST_F(Xvfb, ThresholdShowsOnlyPoorElements) {
  const Mesh m = sample_block();
  ViewOptions o = small();
  o.threshold = 0.5;  // only the tets
  const RgbImage img = render_image(m, o);
  write_png(kTmp / "viewer_threshold.png", img);
  EXPECT_GT(count_like(img, type_colour(ElemType::Tet4)), 1000u);
  EXPECT_LT(count_like(img, type_colour(ElemType::Hex8)), 20u);
  EXPECT_LT(count_like(img, type_colour(ElemType::Prism6)), 20u);
  // The rest of the mesh is a faint ghost around them: lighter than the background there.
  const std::uint8_t* corner = img.pixel(img.width * 22 / 100, img.height / 2);
  const std::uint8_t* outside = img.pixel(img.width / 20, img.height / 2);
  EXPECT_GT(int(corner[0]) + corner[1] + corner[2], int(outside[0]) + outside[1] + outside[2] + 30);
}

TEST_F(Xvfb, ViewDirectionsAndPyramidsRender) {
  Mesh m = unit_hex_block(2);
  // A pyramid on top of the block (from the centre of the top face upwards).
  const std::int32_t apex = static_cast<std::int32_t>(m.nodes.size());
  m.nodes.push_back({0.5, 0.5, 2.8});
  m.block(ElemType::Pyramid5).add({18, 19, 22, 21, apex});
  for (ViewDirection v : {ViewDirection::PosX, ViewDirection::NegY, ViewDirection::PosZ, ViewDirection::NegZ}) {
    ViewOptions o = small();
    o.view = v;
    const RgbImage img = render_image(m, o);
    EXPECT_GT(count_like(img, type_colour(ElemType::Hex8)), 3000u) << int(v);
    if (v != ViewDirection::NegZ) {
      EXPECT_GT(count_like(img, type_colour(ElemType::Pyramid5)), 100u) << int(v);
    }
  }
}

// ---- The CLI: hexconform view --------------------------------------------------------------------

namespace {
// The last run's output, for failure messages.
std::string g_last_output;
int run(const std::string& args, const std::string& env = "") {
  const fs::path log = kTmp / "viewer_cli_run.log";
  const int st = std::system((env + std::string(HC_EXE) + " " + args + " >'" + log.string() + "' 2>&1").c_str());
  std::ifstream in(log);
  g_last_output.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
}
}  // namespace

TEST(ViewCli, BadUsageIsExit2) {
  const fs::path mesh = kTmp / "viewer_cli_sample.vtu";
  write_mesh(mesh, sample_block());
  EXPECT_EQ(run("view " + (kTmp / "no_such_mesh.vtu").string()), 2) << g_last_output;
  EXPECT_EQ(run("view " + mesh.string() + " --clip w --screenshot x.png"), 2) << g_last_output;
  EXPECT_EQ(run("view " + mesh.string() + " --clip x:1.5 --screenshot x.png"), 2) << g_last_output;
  EXPECT_EQ(run("view " + mesh.string() + " --color pink --screenshot x.png"), 2) << g_last_output;
  EXPECT_EQ(run("view " + mesh.string() + " --view diagonal --screenshot x.png"), 2) << g_last_output;
  EXPECT_EQ(run("view " + mesh.string() + " --size 100 --screenshot x.png"), 2) << g_last_output;
  EXPECT_EQ(run("view " + mesh.string() + " --threshold abc --screenshot x.png"), 2) << g_last_output;
  // No X display: a clear refusal, before the mesh is read.
  EXPECT_EQ(run("view " + mesh.string() + " --screenshot x.png", "env -u DISPLAY "), 2) << g_last_output;
  EXPECT_FALSE(fs::exists("x.png"));
}

// The whole route a script takes: a mesh file in, a PNG out, pixels as asked.
TEST_F(Xvfb, CliScreenshotOfAMeshFile) {
  const fs::path mesh = kTmp / "viewer_cli_sample.msh";
  write_mesh(mesh, sample_block());
  const fs::path png = kTmp / "viewer_cli_clip.png";
  fs::remove(png);
  ASSERT_EQ(run("view " + mesh.string() + " --screenshot " + png.string() +
                " --color type --clip y:0.5 --view iso --size 480x360 --no-overlay"), 0) << g_last_output;
  const RgbImage img = read_own_png(png);
  ASSERT_EQ(img.width, 480);
  ASSERT_EQ(img.height, 360);
  EXPECT_GT(count_like(img, type_colour(ElemType::Tet4)), 1000u);
  EXPECT_GT(count_like(img, type_colour(ElemType::Prism6)), 500u);
  EXPECT_GT(count_like(img, type_colour(ElemType::Hex8)), 3000u);
  const fs::path q = kTmp / "viewer_cli_quality.png";
  ASSERT_EQ(run("view " + mesh.string() + " --screenshot " + q.string() +
                " --color quality --view=-x --threshold 0.5 --size 480x360 --no-overlay"), 0) << g_last_output;
  const RgbImage qi = read_own_png(q);
  ASSERT_EQ(qi.width, 480);
  EXPECT_GT(count_like(qi, quality_colour(0.38)), 500u);
  EXPECT_LT(count_like(qi, quality_colour(1.0)), 20u);
}

#ifdef HC_HAVE_X11
namespace {

Window find_window(Display* d, Window w, const std::string& name) {
  char* got = nullptr;
  if (XFetchName(d, w, &got) && got) {
    const bool match = name == got;
    XFree(got);
    if (match) return w;
  }
  Window root, parent, *kids = nullptr;
  unsigned n = 0;
  Window found = 0;
  if (XQueryTree(d, w, &root, &parent, &kids, &n)) {
    for (unsigned i = 0; i < n && !found; ++i) found = find_window(d, kids[i], name);
    if (kids) XFree(kids);
  }
  return found;
}

void send_pointer(Display* d, Window w, int type, int x, int y, unsigned button = 0) {
  XEvent ev{};
  if (type == MotionNotify) {
    ev.xmotion = XMotionEvent{};
    ev.xmotion.type = MotionNotify;
    ev.xmotion.display = d;
    ev.xmotion.window = w;
    ev.xmotion.root = DefaultRootWindow(d);
    ev.xmotion.x = x, ev.xmotion.y = y;
    ev.xmotion.state = Button1Mask;
    ev.xmotion.same_screen = True;
    XSendEvent(d, w, True, PointerMotionMask, &ev);
  } else {
    ev.xbutton = XButtonEvent{};
    ev.xbutton.type = type;
    ev.xbutton.display = d;
    ev.xbutton.window = w;
    ev.xbutton.root = DefaultRootWindow(d);
    ev.xbutton.x = x, ev.xbutton.y = y;
    ev.xbutton.button = button;
    ev.xbutton.same_screen = True;
    XSendEvent(d, w, True, type == ButtonPress ? ButtonPressMask : ButtonReleaseMask, &ev);
  }
  XFlush(d);
}

void send_key(Display* d, Window w, KeySym sym) {
  for (int type : {KeyPress, KeyRelease}) {
    XKeyEvent ev{};
    ev.type = type;
    ev.display = d;
    ev.window = w;
    ev.root = DefaultRootWindow(d);
    ev.time = CurrentTime;
    ev.keycode = XKeysymToKeycode(d, sym);
    ev.same_screen = True;
    XSendEvent(d, w, True, type == KeyPress ? KeyPressMask : KeyReleaseMask, reinterpret_cast<XEvent*>(&ev));
  }
  XFlush(d);
}

}  // namespace

// The window opens, answers keys (clip along x, colour by quality, save a screenshot) and closes
// on Escape; the frame it saved shows the interior tets in their quality colour. The viewer runs in
// a child process so that a window that never closes fails the test instead of hanging it.
TEST_F(Xvfb, InteractiveWindowAnswersKeys) {
  const fs::path dir = kTmp / "viewer_interactive";
  fs::remove_all(dir);
  fs::create_directories(dir);
  const Mesh m = sample_block();
  ViewOptions o;
  o.width = 640;
  o.height = 480;
  o.title = "interactive-test";
  const pid_t parent = getpid();
  const pid_t child = fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    prctl(PR_SET_PDEATHSIG, SIGKILL);
    if (getppid() != parent) _exit(126);
    int rc = 125;
    try {
      fs::current_path(dir);
      rc = view_mesh(m, o);
    } catch (const std::exception& e) {
      std::fprintf(stderr, "viewer: %s\n", e.what());
    }
    _exit(rc);
  }
  const char* name = "hexconform view: interactive-test";
  Display* d = XOpenDisplay(nullptr);
  ASSERT_NE(d, nullptr);
  Window w = 0;
  for (int i = 0; i < 600 && !w; ++i) {
    w = find_window(d, DefaultRootWindow(d), name);
    if (!w) std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  EXPECT_NE(w, Window(0)) << "the viewer window never appeared";
  if (w) {
    std::this_thread::sleep_for(std::chrono::milliseconds(500));
    send_key(d, w, XK_x);
    send_key(d, w, XK_q);
    std::this_thread::sleep_for(std::chrono::milliseconds(300));
    send_key(d, w, XK_s);
    auto wait_for = [&](const char* f) {
      for (int i = 0; i < 600 && !fs::exists(dir / f); ++i) std::this_thread::sleep_for(std::chrono::milliseconds(50));
    };
    wait_for("hexconform-view-1.png");
    // Zoom in with the wheel and orbit with a left drag: a different picture.
    for (int i = 0; i < 3; ++i) {
      send_pointer(d, w, ButtonPress, 320, 240, 4);
      send_pointer(d, w, ButtonRelease, 320, 240, 4);
    }
    send_pointer(d, w, MotionNotify, 320, 240);
    send_pointer(d, w, ButtonPress, 320, 240, 1);
    for (int x = 330; x <= 420; x += 10) send_pointer(d, w, MotionNotify, x, 240 + (x - 320) / 4);
    send_pointer(d, w, ButtonRelease, 420, 265, 1);
    std::this_thread::sleep_for(std::chrono::milliseconds(300));
    send_key(d, w, XK_s);
    wait_for("hexconform-view-2.png");
    // R resets the camera (the clip and colouring stay): the first picture again.
    send_key(d, w, XK_r);
    std::this_thread::sleep_for(std::chrono::milliseconds(300));
    send_key(d, w, XK_s);
    wait_for("hexconform-view-3.png");
    // Escape until the window is gone (the viewer may still be busy drawing).
    for (int i = 0; i < 100 && find_window(d, DefaultRootWindow(d), name); ++i) {
      send_key(d, w, XK_Escape);
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
  }
  XCloseDisplay(d);
  int status = 0;
  pid_t done = 0;
  for (int i = 0; i < 300 && done == 0; ++i) {
    done = waitpid(child, &status, WNOHANG);
    if (done == 0) std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  if (done == 0) {
    kill(child, SIGKILL);
    waitpid(child, &status, 0);
    FAIL() << "the viewer did not close on Escape";
  }
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 0);
  const RgbImage img = read_own_png(dir / "hexconform-view-1.png");
  ASSERT_EQ(img.width, 640);
  ASSERT_EQ(img.height, 480);
  EXPECT_GT(count_like(img, quality_colour(0.38)), 500u);        // tets seen through the x clip
  EXPECT_LT(count_like(img, type_colour(ElemType::Tet4)), 20u);  // and no longer in type colours
  const RgbImage moved = read_own_png(dir / "hexconform-view-2.png");
  const RgbImage reset = read_own_png(dir / "hexconform-view-3.png");
  ASSERT_EQ(moved.rgb.size(), img.rgb.size());
  ASSERT_EQ(reset.rgb.size(), img.rgb.size());
  EXPECT_GT(differing_pixels(img, moved), img.rgb.size() / 3 / 10);
  // Same view after the reset; only the timing line of the text may change.
  EXPECT_LT(differing_pixels(img, reset), img.rgb.size() / 3 / 100);
}
#endif

#else
TEST(Viewer, NotBuilt) { GTEST_SKIP() << "built without the viewer (GLFW or OpenGL not found)"; }
#endif
