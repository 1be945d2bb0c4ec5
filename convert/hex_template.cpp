#include "convert/hex_template.h"

#include <algorithm>
#include <atomic>
#include <cstdio>
#include <cmath>
#include <memory>
#include <mutex>

#include "convert/optimise_nodes.h"
#include "convert/template_construction.h"
#include "mesh/element_tables.h"
#include "util/error.h"

namespace hc {

int assignment_index(const FacePatterns& p) {
  int idx = 0;
  for (int f = 0; f < 6; ++f)
    if (p[static_cast<std::size_t>(f)] == FacePattern::Tri) idx |= 1 << f;
  return idx;
}

FacePatterns assignment_patterns(int index) {
  if (index < 0 || index > 63) throw Error(ErrorKind::Internal, "assignment_patterns: index out of 0..63");
  FacePatterns p{};
  for (int f = 0; f < 6; ++f) p[static_cast<std::size_t>(f)] = (index >> f) & 1 ? FacePattern::Tri : FacePattern::Rect;
  return p;
}

std::string assignment_name(const FacePatterns& p) {
  std::string s;
  for (auto f : p) s += f == FacePattern::Tri ? 'T' : 'R';
  return s;
}

namespace {
// Opposite face of each face (hex face numbering).
constexpr int kOpposite[6] = {1, 0, 4, 5, 2, 3};
}  // namespace

int template_class(const FacePatterns& p) {
  int nt = 0, tt_pairs = 0, rr_pairs = 0;
  for (int f = 0; f < 6; ++f) {
    const bool t = p[static_cast<std::size_t>(f)] == FacePattern::Tri;
    nt += t;
    if (f < kOpposite[f]) {
      const bool to = p[static_cast<std::size_t>(kOpposite[f])] == FacePattern::Tri;
      tt_pairs += t && to;
      rr_pairs += !t && !to;
    }
  }
  switch (nt) {
    case 0: return 0;
    case 1: return 1;
    case 2: return tt_pairs == 1 ? 3 : 2;
    case 3: return tt_pairs == 1 ? 4 : 5;
    case 4: return rr_pairs == 1 ? 6 : 7;
    case 5: return 8;
    default: return 9;
  }
}

std::string class_name(int class_id) { return "H" + std::to_string(class_id); }

namespace {

void derive(HexTemplate& t) {
  for (int f = 0; f < 6; ++f) {
    const auto& caps = t.cap_elements[static_cast<std::size_t>(f)];
    auto& out = t.cap_interface_nodes[static_cast<std::size_t>(f)];
    out.clear();
    if (caps.empty()) continue;
    std::vector<char> in_cap(t.ref_nodes.size(), 0), outside(t.ref_nodes.size(), 0);
    for (std::uint32_t b = 0; b < t.blocks.size(); ++b)
      for (std::uint32_t i = 0; i < t.blocks[b].size(); ++i) {
        const bool cap = std::binary_search(caps.begin(), caps.end(), ElemRef{b, i});
        for (auto n : t.blocks[b].element(i)) (cap ? in_cap : outside)[static_cast<std::size_t>(n)] = 1;
      }
    for (std::size_t n = 0; n < in_cap.size(); ++n)
      if (in_cap[n] && outside[n]) out.push_back(static_cast<std::int32_t>(n));
  }
  t.corners = element_corners(t.blocks);
  const NodeCorners nc = node_corners(t.corners, t.ref_nodes.size());
  t.node_corner_begin = nc.begin;
  t.node_corners = nc.items;
  t.ref_min_sj = min_corner_sj(t.corners, t.ref_nodes);
}

// The representative assignment of a class: the lowest index, except H5 whose construction is
// written for T faces -x, -y, -z (template_construction.cpp).
int class_representative(int c) {
  if (c == 5) return (1 << 0) | (1 << 2) | (1 << 5);
  for (int i = 0; i < 64; ++i)
    if (template_class(assignment_patterns(i)) == c) return i;
  throw Error(ErrorKind::Internal, "class_representative: unknown class");
}

#include "convert/template_reference_nodes.inc"

HexTemplate closed_form(int c) {
  HexTemplate t = detail::build_template(assignment_patterns(class_representative(c)));
  t.ref_nodes_initial = t.ref_nodes;
  return t;
}

void optimise_reference(HexTemplate& t) {
  if (t.core_axis < 0) return;  // H0, H3, H9: the cube's symmetry already fixes the optimum
  std::vector<char> is_free(t.ref_nodes.size(), 0);
  for (std::size_t i = kTemplateInterior; i < is_free.size(); ++i) is_free[i] = 1;
  ReferenceTargets tg;
  if (t.class_id == 5) tg.warp_start_deg = 50;  // the double hoop cannot be flat (paper: 62 degrees)
  maximise_min_sj(t.ref_nodes, t.blocks, is_free, tg);
}

std::atomic<int> g_from_table{0};

// One optimised template per class; every assignment is a cube rotation of its class's.
const HexTemplate& class_template(int c) {
  static std::once_flag once[10];
  static std::unique_ptr<HexTemplate> cache[10];
  std::call_once(once[c], [c] {
    auto t = std::make_unique<HexTemplate>(closed_form(c));
    const RefTable& tab = kRefTables[c];
    bool used = false;
    if (tab.num_interior + kTemplateInterior == t->ref_nodes.size()) {
      std::vector<Vec3> x = t->ref_nodes;
      for (std::size_t i = 0; i < tab.num_interior; ++i)
        x[kTemplateInterior + i] = {tab.xyz[3 * i], tab.xyz[3 * i + 1], tab.xyz[3 * i + 2]};
      const auto corners = element_corners(t->blocks);
      // The table must still be an improvement of this construction (it is stale otherwise).
      if (min_corner_sj(corners, x) >= min_corner_sj(corners, t->ref_nodes) - 1e-9) {
        t->ref_nodes = std::move(x);
        used = true;
        ++g_from_table;
      }
    }
    if (!used) optimise_reference(*t);
    derive(*t);
    cache[c] = std::move(t);
  });
  return *cache[c];
}

}  // namespace

const HexTemplate& hex_template(const FacePatterns& p) {
  static std::once_flag once[64];
  static std::unique_ptr<HexTemplate> cache[64];
  const int idx = assignment_index(p);
  std::call_once(once[idx], [&p, idx] {
    const int c = template_class(p);
    const HexTemplate& base = class_template(c);
    for (const auto& g : detail::cube_rotations()) {
      bool match = true;
      for (int f = 0; f < 6; ++f)
        match = match && p[static_cast<std::size_t>(g.face_image(f))] == base.patterns[static_cast<std::size_t>(f)];
      if (!match) continue;
      auto t = std::make_unique<HexTemplate>(detail::rotate_template(base, g));
      derive(*t);
      cache[idx] = std::move(t);
      return;
    }
    throw Error(ErrorKind::Internal, "hex_template: no rotation maps " + class_name(c) + " onto " + assignment_name(p));
  });
  return *cache[idx];
}

bool reference_tables_in_use() {
  for (int c = 0; c < 10; ++c) class_template(c);
  return g_from_table == 10;
}

std::string reference_nodes_source() {
  std::string s =
      "// Generated by `hexconform templates --write-reference-table`: the optimised interior node\n"
      "// positions of each class's reference template (hex_template.cpp), closed form in\n"
      "// template_construction.cpp. Regenerate after changing either.\n"
      "struct RefTable {\n  std::size_t num_interior;\n  const double* xyz;\n};\n";
  char buf[96];
  for (int c = 0; c < 10; ++c) {
    HexTemplate t = closed_form(c);
    optimise_reference(t);
    s += "constexpr double kRefH" + std::to_string(c) + "[] = {\n";
    for (std::size_t i = kTemplateInterior; i < t.ref_nodes.size(); ++i) {
      std::snprintf(buf, sizeof buf, "    %.17g, %.17g, %.17g,\n", t.ref_nodes[i].x, t.ref_nodes[i].y, t.ref_nodes[i].z);
      s += buf;
    }
    s += "};\n";
  }
  s += "constexpr RefTable kRefTables[10] = {\n";
  for (int c = 0; c < 10; ++c)
    s += "    {sizeof(kRefH" + std::to_string(c) + ") / (3 * sizeof(double)), kRefH" + std::to_string(c) + "},\n";
  s += "};\n";
  return s;
}

namespace {

// Axis and side (0: coordinate 0, 1: coordinate 1) of each hex face in the reference cube.
constexpr int kFaceAxis[6] = {2, 2, 1, 0, 1, 0};
constexpr int kFaceSide[6] = {0, 1, 0, 1, 1, 0};

Vec3 trilinear(std::span<const Vec3, 8> c, const Vec3& r) {
  const double u = r.x, v = r.y, w = r.z;
  return c[0] * ((1 - u) * (1 - v) * (1 - w)) + c[1] * (u * (1 - v) * (1 - w)) + c[2] * (u * v * (1 - w)) +
         c[3] * ((1 - u) * v * (1 - w)) + c[4] * ((1 - u) * (1 - v) * w) + c[5] * (u * (1 - v) * w) +
         c[6] * (u * v * w) + c[7] * ((1 - u) * v * w);
}

}  // namespace

std::vector<Vec3> place_template(const HexTemplate& t, std::span<const Vec3, 8> c,
                                 std::span<const Vec3> face_centre_override, const PlaceOptions& opt,
                                 PlaceReport* report) {
  std::vector<Vec3> x(t.ref_nodes.size());
  for (int i = 0; i < 8; ++i) x[static_cast<std::size_t>(i)] = c[static_cast<std::size_t>(i)];
  for (int e = 0; e < 12; ++e) {
    const auto& ed = tables::kHexEdges[static_cast<std::size_t>(e)];
    x[static_cast<std::size_t>(kTemplateEdge + e)] = (c[ed[0]] + c[ed[1]]) * 0.5;
  }
  std::array<Vec3, 6> shift{};
  bool shifted = false;
  for (int f = 0; f < 6; ++f) {
    const auto& v = tables::kHexFaces[static_cast<std::size_t>(f)].v;
    Vec3& o = x[static_cast<std::size_t>(kTemplateFace + f)];
    o = ((c[v[0]] + c[v[2]]) + (c[v[1]] + c[v[3]])) * 0.25;  // invariant under the face's symmetries
    if (face_centre_override.size() == 6 && is_finite(face_centre_override[static_cast<std::size_t>(f)])) {
      shift[static_cast<std::size_t>(f)] = face_centre_override[static_cast<std::size_t>(f)] - o;
      o = face_centre_override[static_cast<std::size_t>(f)];
      shifted = true;
    } else if (!face_centre_override.empty() && face_centre_override.size() != 6) {
      throw Error(ErrorKind::Internal, "place_template: face_centre_override needs 0 or 6 entries");
    }
  }
  for (std::size_t i = kTemplateInterior; i < x.size(); ++i) {
    const Vec3& r = t.ref_nodes[i];
    x[i] = trilinear(c, r);
    if (!shifted) continue;
    // Each moved face centre drags the interior along: a hat over the face, fading linearly
    // to the opposite face, so the displacement field is continuous and zero elsewhere.
    for (int f = 0; f < 6; ++f) {
      const int a = kFaceAxis[f];
      const double depth = kFaceSide[f] ? 1 - r[a] : r[a];
      const double hat = (1 - std::abs(2 * r[(a + 1) % 3] - 1)) * (1 - std::abs(2 * r[(a + 2) % 3] - 1));
      x[i] += shift[static_cast<std::size_t>(f)] * (hat * (1 - depth));
    }
  }
  PlaceReport rep;
  rep.min_sj_mapped = rep.min_sj = min_corner_sj(t.corners, x);
  if (opt.optimise && rep.min_sj < opt.skip_fraction * t.ref_min_sj && x.size() > kTemplateInterior) {
    std::vector<char> is_free(x.size(), 0);
    std::fill(is_free.begin() + kTemplateInterior, is_free.end(), 1);
    const NodeCornersView nc(t.node_corner_begin, t.node_corners);
    rep.min_sj = improve_nodes_local(x, t.corners, nc, is_free, t.ref_min_sj, opt.focus, opt.max_sweeps);
    rep.optimised = true;
    if (!(rep.min_sj > 0)) {
      // Rare (a badly distorted hex): escalate to sweeps over every node, then the global
      // soft-min optimiser on the scaled Jacobian alone.
      rep.min_sj = improve_nodes_local(x, t.corners, nc, is_free, t.ref_min_sj, 2.0, 50);
      if (!(rep.min_sj > 0))
        rep.min_sj = maximise_min_sj(x, t.blocks, is_free,
                                     {.ratio_weight = 0, .warp_slope = 0, .iterations = 40, .polish_sweeps = 20});
    }
  }
  rep.valid = rep.min_sj > 0;
  if (report) *report = rep;
  else if (!rep.valid)
    throw Error(ErrorKind::Validation,
                "template " + class_name(t.class_id) + " (" + assignment_name(t.patterns) +
                    ") cannot be placed in this hex without a non-positive corner Jacobian",
                {}, "the hex is too distorted for the template; improve the input mesh around it");
  return x;
}

}  // namespace hc
