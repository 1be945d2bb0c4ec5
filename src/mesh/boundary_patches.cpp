#include "mesh/boundary_patches.h"

#include <algorithm>
#include <cmath>
#include <functional>
#include <map>
#include <numeric>

#include <fmt/format.h>

#include "mesh/surface_projector.h"

namespace hc {
namespace {

struct UnionFind {
  std::vector<std::int32_t> p;
  explicit UnionFind(std::size_t n) : p(n) { std::iota(p.begin(), p.end(), 0); }
  std::int32_t find(std::int32_t x) {
    while (p[x] != x) x = p[x] = p[p[x]];
    return x;
  }
  void unite(std::int32_t a, std::int32_t b) {
    a = find(a);
    b = find(b);
    if (a != b) p[std::max(a, b)] = std::min(a, b);  // root = smallest index: stable ordering
  }
};

// Joins items i, j that share an edge when keep(i, j); edges given as (a, b, item) triples.
void join_across_edges(std::vector<std::array<std::int32_t, 3>>& edge_items, UnionFind& uf,
                       const std::function<bool(std::int32_t, std::int32_t)>& keep) {
  std::sort(edge_items.begin(), edge_items.end());
  for (std::size_t i = 0; i < edge_items.size();) {
    std::size_t j = i;
    while (j < edge_items.size() && edge_items[j][0] == edge_items[i][0] && edge_items[j][1] == edge_items[i][1]) ++j;
    if (j - i == 2 && keep(edge_items[i][2], edge_items[i + 1][2]))  // manifold edges only
      uf.unite(edge_items[i][2], edge_items[i + 1][2]);
    i = j;
  }
}

}  // namespace

Vec3 face_normal(const ElementFace& f, std::span<const Vec3> x) {
  if (f.size == 3) return cross(x[f.nodes[1]] - x[f.nodes[0]], x[f.nodes[2]] - x[f.nodes[0]]) * 0.5;
  return cross(x[f.nodes[2]] - x[f.nodes[0]], x[f.nodes[3]] - x[f.nodes[1]]) * 0.5;
}
double face_area(const ElementFace& f, std::span<const Vec3> x) {
  if (f.size == 3) return norm(face_normal(f, x));
  // Two triangles: exact for planar quads, close for mildly warped ones.
  return 0.5 * (norm(cross(x[f.nodes[1]] - x[f.nodes[0]], x[f.nodes[2]] - x[f.nodes[0]])) +
                norm(cross(x[f.nodes[2]] - x[f.nodes[0]], x[f.nodes[3]] - x[f.nodes[0]])));
}
Vec3 face_centroid(const ElementFace& f, std::span<const Vec3> x) {
  Vec3 c{};
  for (int i = 0; i < f.size; ++i) c += x[f.nodes[i]];
  return c / f.size;
}

std::vector<std::int32_t> surface_patch_labels(const Surface& s, double feature_angle_deg) {
  const double cos_max = std::cos(feature_angle_deg * M_PI / 180.0);
  const std::size_t nt = s.triangles.size();
  std::vector<Vec3> tn(nt);
  for (std::size_t t = 0; t < nt; ++t) {
    const auto& tri = s.triangles[t];
    tn[t] = normalized(cross(s.vertices[tri[1]] - s.vertices[tri[0]], s.vertices[tri[2]] - s.vertices[tri[0]]));
  }
  std::vector<std::array<std::int32_t, 3>> ei;
  ei.reserve(3 * nt);
  for (std::size_t t = 0; t < nt; ++t)
    for (int k = 0; k < 3; ++k) {
      std::int32_t a = s.triangles[t][k], b = s.triangles[t][(k + 1) % 3];
      if (a > b) std::swap(a, b);
      ei.push_back({a, b, static_cast<std::int32_t>(t)});
    }
  UnionFind uf(nt);
  join_across_edges(ei, uf, [&](std::int32_t i, std::int32_t j) {
    if (!s.solid.empty() && s.solid[i] != s.solid[j]) return false;
    return dot(tn[i], tn[j]) >= cos_max;
  });
  std::vector<std::int32_t> label(nt);
  for (std::size_t t = 0; t < nt; ++t) label[t] = uf.find(static_cast<std::int32_t>(t));
  return label;
}

std::vector<std::int32_t> face_patch_labels(const Mesh& m, const std::vector<ElementFace>& faces,
                                            const SurfaceProjector& proj, const std::vector<std::int32_t>& tri_label) {
  const Surface& s = proj.surface();
  std::vector<Vec3> tn(s.triangles.size());
  for (std::size_t t = 0; t < tn.size(); ++t) {
    const auto& tri = s.triangles[t];
    tn[t] = normalized(cross(s.vertices[tri[1]] - s.vertices[tri[0]], s.vertices[tri[2]] - s.vertices[tri[0]]));
  }
  // Facing filter: near a feature edge of a curved patch the centroid of a face (on a chord) may
  // be closer to the flat neighbour patch than to its own.
  const double cos_facing = 0.5;
  std::vector<std::int32_t> out(faces.size());
  for (std::size_t f = 0; f < faces.size(); ++f) {
    const Vec3 c = face_centroid(faces[f], m.nodes), n = normalized(face_normal(faces[f], m.nodes));
    SurfacePoint q = proj.nearest(c, [&](std::int32_t t) { return dot(tn[t], n) >= cos_facing; });
    if (q.triangle < 0) q = proj.nearest(c);
    out[f] = tri_label[q.triangle];
  }
  return out;
}

std::vector<BoundaryPatch> boundary_patches(const Mesh& m, const PatchOptions& opt) {
  const std::vector<ElementFace> faces = boundary_faces(m);
  const double cos_max = std::cos(opt.feature_angle_deg * M_PI / 180.0);
  // Patch label per boundary face, and the order key of each label.
  std::vector<std::int32_t> label(faces.size(), 0);
  std::vector<std::string> label_solid;
  std::map<std::int32_t, int> number;  // label -> patch number (with a surface: over all STL patches)
  if (opt.surface) {
    const Surface& s = *opt.surface;
    const std::size_t nt = s.triangles.size();
    const std::vector<std::int32_t> tl = surface_patch_labels(s, opt.feature_angle_deg);
    const SurfaceProjector proj(s);
    label = face_patch_labels(m, faces, proj, tl);
    // Numbered over every STL patch, empty or not, so a name means the same piece of the STL on
    // every mesh of it (coarse meshes may miss tiny patches).
    for (std::int32_t l : tl) number.emplace(l, 0);
    int k = 0;
    for (auto& [l, n] : number) n = ++k;
    label_solid.resize(nt);
    if (!s.solid.empty())
      for (std::size_t t = 0; t < nt; ++t)
        label_solid[t] = s.solid[t] >= 0 && static_cast<std::size_t>(s.solid[t]) < s.solid_names.size()
                             ? s.solid_names[s.solid[t]] : std::string();
  } else {
    std::vector<Vec3> fn(faces.size());
    for (std::size_t f = 0; f < faces.size(); ++f) fn[f] = normalized(face_normal(faces[f], m.nodes));
    std::vector<std::array<std::int32_t, 3>> ei;
    for (std::size_t f = 0; f < faces.size(); ++f)
      for (int k = 0; k < faces[f].size; ++k) {
        std::int32_t a = faces[f].nodes[k], b = faces[f].nodes[(k + 1) % faces[f].size];
        if (a > b) std::swap(a, b);
        ei.push_back({a, b, static_cast<std::int32_t>(f)});
      }
    UnionFind uf(faces.size());
    join_across_edges(ei, uf, [&](std::int32_t i, std::int32_t j) { return dot(fn[i], fn[j]) >= cos_max; });
    for (std::size_t f = 0; f < faces.size(); ++f) label[f] = uf.find(static_cast<std::int32_t>(f));
  }

  // Labels are union-find roots = smallest member index, so ordering by label is stable.
  std::map<std::int32_t, BoundaryPatch> by_label;
  for (std::size_t f = 0; f < faces.size(); ++f) {
    BoundaryPatch& p = by_label[label[f]];
    const ElementFace& ef = faces[f];
    const double a = face_area(ef, m.nodes);
    p.faces.push_back(ef);
    p.area += a;
    p.centroid += face_centroid(ef, m.nodes) * a;
    p.mean_normal += normalized(face_normal(ef, m.nodes)) * a;
    for (int i = 0; i < ef.size; ++i) p.box.add(m.nodes[ef.nodes[i]]);
  }
  std::vector<BoundaryPatch> out;
  for (auto& [l, p] : by_label) {
    if (p.area > 0) {
      p.centroid /= p.area;
      p.mean_normal /= p.area;
    }
    if (!label_solid.empty()) p.solid = label_solid[l];
    p.name = fmt::format("P{}", number.empty() ? static_cast<int>(out.size()) + 1 : number.at(l));
    out.push_back(std::move(p));
  }
  return out;
}

}  // namespace hc
