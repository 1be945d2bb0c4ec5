#include "convert/template_construction.h"

#include <algorithm>
#include <cmath>
#include <map>

#include "convert/face_patterns.h"
#include "mesh/element_tables.h"
#include "mesh/geometry.h"
#include "util/error.h"

namespace hc::detail {

namespace {

// Core levels and shrink factors (design note 2), cap inner nodes (3.2), in centred coordinates.
constexpr double kH = 1.0 / 3, kA = 0.53, kB = 0.40;
constexpr double kLevel[5] = {-1, -kH, 0, kH, 1};
constexpr double kShrink[5] = {1, kA, kB, kA, 1};
constexpr double kP1 = 0.33, kQ1 = 0.05, kP2 = 0.36, kT1 = 0.38, kTq = 0.175, kT2 = 0.43;

constexpr int kCoreModule = -1;

// One element with explicit coordinates (centred), tagged with its module: kCoreModule or the
// face whose cap it belongs to. Modules are built as such pieces and merged by position.
struct Piece {
  ElemType type;
  std::vector<Vec3> p;
  int module;
};
using Soup = std::vector<Piece>;

// Columns of a linear map on centred coordinates.
struct Frame {
  Vec3 c0, c1, c2;
  Vec3 apply(const Vec3& X) const { return c0 * X.x + c1 * X.y + c2 * X.z; }
};

constexpr Vec3 kFaceNormal[6] = {{0, 0, -1}, {0, 0, 1}, {0, -1, 0}, {1, 0, 0}, {0, 1, 0}, {-1, 0, 0}};
constexpr int kFaceAxis[6] = {2, 2, 1, 0, 1, 0};

Vec3 axis_vec(int a) {
  Vec3 v{};
  v[a] = 1;
  return v;
}

// A cyclic permutation taking e_z to e_axis (the canonical core axis is z).
Frame core_frame(int axis) {
  if (axis == 0) return {{0, 1, 0}, {0, 0, 1}, {1, 0, 0}};
  if (axis == 1) return {{0, 0, 1}, {1, 0, 0}, {0, 1, 0}};
  return {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
}

// The canonical cap has its T-face at X = -1 and the core axis along z; columns
// [-n, A x (-n), A] put it on face f around core axis A (a proper rotation).
Frame cap_frame(int f, const Vec3& A) {
  const Vec3 m = -kFaceNormal[f];
  return {m, cross(A, m), A};
}

// 2D cells of a face pattern in (u,v) in {-1,0,1}^2, counter-clockwise.
using UV = std::array<int, 2>;
std::vector<std::vector<UV>> pattern_cells(FacePattern w) {
  if (w == FacePattern::Rect)
    return {{{-1, -1}, {0, -1}, {0, 0}, {-1, 0}},
            {{0, -1}, {1, -1}, {1, 0}, {0, 0}},
            {{0, 0}, {1, 0}, {1, 1}, {0, 1}},
            {{-1, 0}, {0, 0}, {0, 1}, {-1, 1}}};
  return {{{0, 0}, {1, 0}, {1, 1}},   {{0, 0}, {1, 1}, {0, 1}},   {{0, 0}, {0, 1}, {-1, 1}},
          {{0, 0}, {-1, 1}, {-1, 0}}, {{0, 0}, {-1, 0}, {-1, -1}}, {{0, 0}, {-1, -1}, {0, -1}},
          {{0, 0}, {0, -1}, {1, -1}}, {{0, 0}, {1, -1}, {1, 0}}};
}

// Sweeps pattern w through the given levels (z_k, shrink s_k): node (s_k u, s_k v, z_k).
void sweep(Soup& soup, FacePattern w, std::span<const double> level, std::span<const double> shrink,
           const Frame& fr, int module) {
  const ElemType type = w == FacePattern::Rect ? ElemType::Hex8 : ElemType::Prism6;
  for (const auto& cell : pattern_cells(w))
    for (std::size_t k = 0; k + 1 < level.size(); ++k) {
      Piece e{type, {}, module};
      for (std::size_t l : {k, k + 1})
        for (const UV& uv : cell) e.p.push_back(fr.apply({shrink[l] * uv[0], shrink[l] * uv[1], level[l]}));
      soup.push_back(std::move(e));
    }
}

void add_core(Soup& soup, FacePattern w, int axis) { sweep(soup, w, kLevel, kShrink, core_frame(axis), kCoreModule); }

// Canonical cap nodes (design note 3.2): outer B(k,v) on the core slot, inner I(k,v).
Vec3 cap_b(int k, int v) { return {-kShrink[k], v * kShrink[k], kLevel[k]}; }
Vec3 cap_i(int k, int v) {
  k %= 4;
  if (k == 0) return {-1.0, static_cast<double>(v), 0.0};
  const double zs = k == 1 ? -1.0 : (k == 3 ? 1.0 : 0.0);
  if (v == 0) return k == 2 ? Vec3{-1 + kP2, 0, 0} : Vec3{-1 + kP1, 0, zs * kQ1};
  const double t = k == 2 ? kT2 : kT1;
  return {-1 + t, v * (1 - t), zs * kTq};
}

enum NodeKind { B, I };
struct CapNode {
  NodeKind kind;
  int v;
};

void add_cap(Soup& soup, FacePattern pat, int face, const Vec3& axis) {
  const Frame fr = cap_frame(face, axis);
  auto at = [&](const CapNode& n, int k) { return fr.apply(n.kind == B ? cap_b(k, n.v) : cap_i(k, n.v)); };
  // Cross-section cells of the bent bar, swept layer k -> k+1.
  static const std::vector<std::vector<CapNode>> tri_cells = {
      {{B, -1}, {B, 0}, {I, 0}}, {{B, -1}, {I, 0}, {I, -1}}, {{B, 0}, {B, 1}, {I, 0}}, {{B, 1}, {I, 1}, {I, 0}}};
  static const std::vector<std::vector<CapNode>> rect_cells = {{{B, -1}, {B, 0}, {I, 0}, {I, -1}},
                                                               {{B, 0}, {B, 1}, {I, 1}, {I, 0}}};
  const auto& cells = pat == FacePattern::Tri ? tri_cells : rect_cells;
  const ElemType type = pat == FacePattern::Tri ? ElemType::Prism6 : ElemType::Hex8;
  for (int k = 0; k < 4; ++k)
    for (const auto& cell : cells) {
      Piece e{type, {}, face};
      for (int l : {k, k + 1})
        for (const CapNode& n : cell) e.p.push_back(at(n, l));
      soup.push_back(std::move(e));
    }
  // The pipe: 2 hexes between the loops I(.,-1), I(.,0), I(.,+1).
  for (auto [lo, hi] : {std::pair{0, -1}, std::pair{1, 0}}) {
    Piece e{ElemType::Hex8, {}, face};
    for (int v : {lo, hi})
      for (int k = 0; k < 4; ++k) e.p.push_back(at({I, v}, k));
    soup.push_back(std::move(e));
  }
}

// The 26 boundary node positions (hex_template.h numbering) in the reference cube.
const std::array<Vec3, 26>& boundary_positions() {
  static const std::array<Vec3, 26> pos = [] {
    std::array<Vec3, 26> p{};
    constexpr int cr[8][3] = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}, {0, 0, 1}, {1, 0, 1}, {1, 1, 1}, {0, 1, 1}};
    for (int i = 0; i < 8; ++i) p[static_cast<std::size_t>(i)] = {double(cr[i][0]), double(cr[i][1]), double(cr[i][2])};
    for (int e = 0; e < 12; ++e) {
      const auto& ed = tables::kHexEdges[static_cast<std::size_t>(e)];
      p[static_cast<std::size_t>(8 + e)] = (p[ed[0]] + p[ed[1]]) * 0.5;
    }
    for (int f = 0; f < 6; ++f) {
      const auto& v = tables::kHexFaces[static_cast<std::size_t>(f)].v;
      p[static_cast<std::size_t>(20 + f)] = (p[v[0]] + p[v[1]] + p[v[2]] + p[v[3]]) * 0.25;
    }
    return p;
  }();
  return pos;
}

// Boundary node id of a reference position, -1 if interior; throws if the position is on the
// cube surface but not one of the 26 pattern nodes (a construction bug).
int boundary_id(const Vec3& x) {
  bool on_boundary = false;
  int q[3];
  for (int i = 0; i < 3; ++i) {
    if (std::abs(x[i]) < 1e-9 || std::abs(x[i] - 1) < 1e-9) on_boundary = true;
    q[i] = static_cast<int>(std::lround(2 * x[i]));
  }
  if (!on_boundary) return -1;
  const auto& pos = boundary_positions();
  for (int id = 0; id < 26; ++id)
    if (std::abs(pos[static_cast<std::size_t>(id)].x - 0.5 * q[0]) < 1e-12 &&
        std::abs(pos[static_cast<std::size_t>(id)].y - 0.5 * q[1]) < 1e-12 &&
        std::abs(pos[static_cast<std::size_t>(id)].z - 0.5 * q[2]) < 1e-12 && norm(x - pos[static_cast<std::size_t>(id)]) < 1e-9)
      return id;
  throw Error(ErrorKind::Internal, "template construction: boundary node off the face patterns");
}

Vec3 to_ref(const Vec3& X) { return (X + Vec3{1, 1, 1}) * 0.5; }
Vec3 to_centred(const Vec3& x) { return x * 2.0 - Vec3{1, 1, 1}; }

// Reverses an element's orientation (keeps its faces' node sets).
void reverse(Piece& e) {
  auto& p = e.p;
  if (e.type == ElemType::Tet4) std::swap(p[1], p[2]);
  else {
    const std::size_t h = p.size() / 2;
    for (std::size_t i = 0; i < h; ++i) std::swap(p[i], p[i + h]);
  }
}

double piece_volume(const Piece& e) {
  std::vector<std::int32_t> ids(e.p.size());
  for (std::size_t i = 0; i < ids.size(); ++i) ids[i] = static_cast<std::int32_t>(i);
  return element_volume(e.type, ids, e.p);
}

// Merges the pieces by position into a numbered template: boundary nodes get their fixed ids,
// interior nodes 26.. in order of first use. Elements are oriented positively (the reference
// geometry is valid, so the sign of the volume decides), then every corner is checked.
HexTemplate finish(Soup soup, const FacePatterns& p, int core_axis) {
  HexTemplate t;
  t.patterns = p;
  t.class_id = template_class(p);
  t.core_axis = core_axis;
  t.ref_nodes.assign(26, Vec3{});
  const auto& bpos = boundary_positions();
  for (int i = 0; i < 26; ++i) t.ref_nodes[static_cast<std::size_t>(i)] = bpos[static_cast<std::size_t>(i)];
  std::vector<bool> used(26, false);
  std::map<std::array<long long, 3>, std::int32_t> interior;
  auto node_id = [&](const Vec3& X) -> std::int32_t {
    const Vec3 x = to_ref(X);
    const int b = boundary_id(x);
    if (b >= 0) {
      used[static_cast<std::size_t>(b)] = true;
      return b;
    }
    const std::array<long long, 3> key{std::llround(x.x * 1e8), std::llround(x.y * 1e8), std::llround(x.z * 1e8)};
    auto [it, fresh] = interior.try_emplace(key, static_cast<std::int32_t>(t.ref_nodes.size()));
    if (fresh) t.ref_nodes.push_back(x);
    return it->second;
  };
  constexpr ElemType order[3] = {ElemType::Hex8, ElemType::Prism6, ElemType::Tet4};
  for (ElemType type : order) {
    ElementBlock blk;
    blk.type = type;
    std::vector<int> modules;
    for (Piece& e : soup) {
      if (e.type != type) continue;
      if (piece_volume(e) < 0) reverse(e);
      std::vector<std::int32_t> ids;
      for (const Vec3& X : e.p) ids.push_back(node_id(X));
      blk.add(ids);
      modules.push_back(e.module);
    }
    if (blk.size() == 0) continue;
    const auto b = static_cast<std::uint32_t>(t.blocks.size());
    for (std::uint32_t i = 0; i < modules.size(); ++i)
      if (modules[i] >= 0) t.cap_elements[static_cast<std::size_t>(modules[i])].push_back({b, i});
    t.blocks.push_back(std::move(blk));
  }
  if (!std::all_of(used.begin(), used.end(), [](bool u) { return u; }))
    throw Error(ErrorKind::Internal, "template construction: a face pattern node is unused");
  for (const auto& blk : t.blocks)
    for (std::size_t i = 0; i < blk.size(); ++i)
      if (!(min_corner_jacobian(blk.type, blk.element(i), t.ref_nodes) > 0))
        throw Error(ErrorKind::Internal, "template construction: an element of " + assignment_name(p) +
                                             " is not positively oriented");
  return t;
}

Soup midpoint_split() {
  Soup s;
  constexpr int cr[8][3] = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}, {0, 0, 1}, {1, 0, 1}, {1, 1, 1}, {0, 1, 1}};
  for (int c = 0; c < 8; ++c) {
    Piece e{ElemType::Hex8, {}, kCoreModule};
    for (int v = 0; v < 8; ++v)
      e.p.push_back({-1.0 + cr[c][0] + cr[v][0], -1.0 + cr[c][1] + cr[v][1], -1.0 + cr[c][2] + cr[v][2]});
    s.push_back(std::move(e));
  }
  return s;
}

Soup centre_tets() {
  Soup s;
  const auto& bpos = boundary_positions();
  for (int f = 0; f < 6; ++f) {
    const auto n = face_patterns::template_face_nodes(f);
    for (const auto& tri : face_patterns::kTriTriangles) {
      Piece e{ElemType::Tet4, {}, kCoreModule};
      for (auto l : tri) e.p.push_back(to_centred(bpos[static_cast<std::size_t>(n[l])]));
      e.p.push_back({0, 0, 0});
      s.push_back(std::move(e));
    }
  }
  return s;
}

// The double-hoop core (design note 4), axis x, T wing at X = -1, R wing at X = +1.
Soup double_hoop_core() {
  Soup h1;
  add_core(h1, FacePattern::Rect, 2);
  add_cap(h1, FacePattern::Tri, 5, axis_vec(2));
  for (int f : {2, 3, 4}) add_cap(h1, FacePattern::Rect, f, axis_vec(2));
  Soup out;
  std::vector<std::array<Vec3, 4>> cut;
  for (Piece& e : h1) {
    double lo = 1e9, hi = -1e9;
    for (const Vec3& X : e.p) lo = std::min(lo, X.x), hi = std::max(hi, X.x);
    if (lo < -1e-12 && hi > 1e-12) throw Error(ErrorKind::Internal, "double-hoop core: an H1 element crosses X = 0");
    const bool left = hi <= 1e-12;
    if (left) {
      if (piece_volume(e) < 0) reverse(e);  // outward faces below need a positive element
      for (const LocalFace& f : element_table(e.type).faces) {
        if (f.size != 4) continue;
        bool on_cut = true;
        for (int i = 0; i < 4; ++i) on_cut = on_cut && std::abs(e.p[f.v[static_cast<std::size_t>(i)]].x) < 1e-12;
        if (on_cut) cut.push_back({e.p[f.v[0]], e.p[f.v[1]], e.p[f.v[2]], e.p[f.v[3]]});
      }
    }
    for (Vec3& X : e.p) {
      if (left) {
        const double t = X.x + 1, s = 1 + t * (kA - 1);
        X = {-1 + t * (1 - kH), s * X.y, s * X.z};
      } else {
        const double s = kA + X.x * (1 - kA);
        X = {kH + X.x * (1 - kH), s * X.y, s * X.z};
      }
    }
    e.module = kCoreModule;
    out.push_back(std::move(e));
  }
  if (cut.size() != 18) throw Error(ErrorKind::Internal, "double-hoop core: the H1 cut plane is not 18 quads");
  // Two hex layers swept from the cut pattern (its outward normal on the left half is +X).
  const double lx[3] = {-kH, 0, kH}, ls[3] = {kA, kB, kA};
  for (const auto& q : cut)
    for (int j = 0; j < 2; ++j) {
      Piece e{ElemType::Hex8, {}, kCoreModule};
      for (int l : {j, j + 1})
        for (const Vec3& X : q) e.p.push_back({lx[l], ls[l] * X.y, ls[l] * X.z});
      out.push_back(std::move(e));
    }
  return out;
}

int popcount(const FacePatterns& p) {
  return static_cast<int>(std::count(p.begin(), p.end(), FacePattern::Tri));
}

// The H5 template built directly: T faces -x (5), -y (2), -z (0).
constexpr int kH5Canonical = (1 << 0) | (1 << 2) | (1 << 5);

}  // namespace

Vec3 CubeRotation::apply(const Vec3& X) const {
  Vec3 r{};
  for (int i = 0; i < 3; ++i) r[i] = m[static_cast<std::size_t>(i)][0] * X.x + m[static_cast<std::size_t>(i)][1] * X.y + m[static_cast<std::size_t>(i)][2] * X.z;
  return r;
}

int CubeRotation::face_image(int f) const {
  const Vec3 n = apply(kFaceNormal[f]);
  for (int g = 0; g < 6; ++g)
    if (n == kFaceNormal[g]) return g;
  throw Error(ErrorKind::Internal, "CubeRotation: not a cube symmetry");
}

const std::array<CubeRotation, 24>& cube_rotations() {
  static const std::array<CubeRotation, 24> rots = [] {
    std::array<CubeRotation, 24> r{};
    std::array<int, 3> perm{0, 1, 2};
    std::size_t n = 0;
    do {
      for (int signs = 0; signs < 8; ++signs) {
        CubeRotation g;
        for (int i = 0; i < 3; ++i) g.m[static_cast<std::size_t>(i)][static_cast<std::size_t>(perm[static_cast<std::size_t>(i)])] = (signs >> i) & 1 ? -1 : 1;
        const auto& m = g.m;
        const int det = m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1]) - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0]) +
                        m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0]);
        if (det == 1) r[n++] = g;
      }
    } while (std::next_permutation(perm.begin(), perm.end()));
    return r;
  }();
  return rots;
}

HexTemplate rotate_template(const HexTemplate& t, const CubeRotation& g) {
  HexTemplate r;
  for (int f = 0; f < 6; ++f) {
    const int gf = g.face_image(f);
    r.patterns[static_cast<std::size_t>(gf)] = t.patterns[static_cast<std::size_t>(f)];
    r.cap_elements[static_cast<std::size_t>(gf)] = t.cap_elements[static_cast<std::size_t>(f)];
  }
  r.class_id = t.class_id;
  r.core_axis = -1;
  if (t.core_axis >= 0) {
    const Vec3 a = g.apply(axis_vec(t.core_axis));
    for (int i = 0; i < 3; ++i)
      if (a[i] != 0) r.core_axis = i;
  }
  std::vector<std::int32_t> perm(t.ref_nodes.size());
  r.ref_nodes.resize(t.ref_nodes.size());
  const auto& bpos = boundary_positions();
  for (std::size_t i = 0; i < t.ref_nodes.size(); ++i) {
    const Vec3 x = to_ref(g.apply(to_centred(t.ref_nodes[i])));
    int id = static_cast<int>(i);
    if (i < 26) {
      id = boundary_id(x);
      if (id < 0) throw Error(ErrorKind::Internal, "rotate_template: boundary node mapped inside");
    }
    perm[i] = id;
    r.ref_nodes[static_cast<std::size_t>(id)] = i < 26 ? bpos[static_cast<std::size_t>(id)] : x;
  }
  auto map_nodes = [&](const std::vector<Vec3>& src) {
    std::vector<Vec3> out(src.size());
    for (std::size_t i = 0; i < src.size(); ++i)
      out[static_cast<std::size_t>(perm[i])] = i < 26 ? bpos[static_cast<std::size_t>(perm[i])] : to_ref(g.apply(to_centred(src[i])));
    return out;
  };
  if (!t.ref_nodes_initial.empty()) r.ref_nodes_initial = map_nodes(t.ref_nodes_initial);
  r.blocks = t.blocks;
  for (auto& blk : r.blocks)
    for (auto& n : blk.conn) n = perm[static_cast<std::size_t>(n)];
  return r;
}

HexTemplate build_template(const FacePatterns& p) {
  const int n = popcount(p);
  if (n == 0) return finish(midpoint_split(), p, -1);
  if (n == 6) return finish(centre_tets(), p, -1);
  auto opposite_pair = [&](int axis, FacePattern w) {
    int c = 0;
    for (int f = 0; f < 6; ++f)
      if (kFaceAxis[f] == axis && p[static_cast<std::size_t>(f)] == w) ++c;
    return c == 2;
  };
  if (n == 2)
    for (int a = 0; a < 3; ++a)
      if (opposite_pair(a, FacePattern::Tri)) {
        Soup s;
        constexpr double lv[3] = {-1, 0, 1}, sh[3] = {1, 1, 1};
        sweep(s, FacePattern::Tri, lv, sh, core_frame(a), kCoreModule);
        return finish(std::move(s), p, -1);
      }
  for (FacePattern w : {FacePattern::Rect, FacePattern::Tri})
    for (int a = 0; a < 3; ++a)
      if (opposite_pair(a, w)) {
        Soup s;
        add_core(s, w, a);
        for (int f = 0; f < 6; ++f)
          if (kFaceAxis[f] != a) add_cap(s, p[static_cast<std::size_t>(f)], f, axis_vec(a));
        return finish(std::move(s), p, a);
      }
  // Three T faces meeting at a corner: build the canonical one, rotate it onto p.
  const FacePatterns canon = assignment_patterns(kH5Canonical);
  Soup s = double_hoop_core();
  for (int f : {0, 1, 2, 4}) add_cap(s, canon[static_cast<std::size_t>(f)], f, axis_vec(0));
  HexTemplate t = finish(std::move(s), canon, 0);
  if (p == canon) return t;
  for (const CubeRotation& g : cube_rotations()) {
    bool match = true;
    for (int f = 0; f < 6; ++f) match = match && p[static_cast<std::size_t>(g.face_image(f))] == canon[static_cast<std::size_t>(f)];
    if (match) return rotate_template(t, g);
  }
  throw Error(ErrorKind::Internal, "build_template: no construction for " + assignment_name(p));
}

}  // namespace hc::detail
