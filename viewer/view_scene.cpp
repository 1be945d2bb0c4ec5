#include "view_scene.h"

#include <algorithm>
#include <limits>

#include "colour_map.h"
#include "mesh/element_tables.h"

namespace hc {

ViewData make_view_data(const Mesh& m) {
  ViewData d;
  d.mesh = &m;
  d.faces = build_face_table(m);
  d.quality.reserve(m.num_elements());
  for (const auto& blk : m.blocks) {
    d.block_start.push_back(static_cast<std::uint32_t>(d.quality.size()));
    d.count[static_cast<int>(blk.type)] += blk.size();
    for (std::size_t i = 0; i < blk.size(); ++i) {
      const auto nodes = blk.element(i);
      d.quality.push_back(min_scaled_jacobian(blk.type, nodes, m.nodes));
      for (int c = 0; c < corners_per_element(blk.type); ++c) d.box.add(m.nodes[nodes[c]]);
    }
  }
  if (d.box.empty) d.box.add({0, 0, 0});
  d.centre = (d.box.min + d.box.max) * 0.5;
  d.radius = std::max(0.5 * d.box.diagonal(), 1e-30);
  return d;
}

SceneArrays build_scene(const ViewData& d, const ElementFilter& f, ColourBy colour) {
  const Mesh& m = *d.mesh;
  const auto keep = kept_elements(m, d.quality, f);
  const auto vis = visible_faces(d.faces, keep);
  SceneArrays s;
  s.faces = vis.size();
  s.kept_min_quality = std::numeric_limits<double>::infinity();
  for (std::size_t b = 0; b < m.blocks.size(); ++b)
    for (std::size_t i = 0; i < m.blocks[b].size(); ++i) {
      const std::size_t g = d.block_start[b] + i;
      if (!keep[g]) continue;
      ++s.kept;
      ++s.kept_count[static_cast<int>(m.blocks[b].type)];
      s.kept_min_quality = std::min(s.kept_min_quality, d.quality[g]);
    }
  if (s.kept == 0) s.kept_min_quality = 0;

  s.tri_xyz.reserve(vis.size() * 18);
  s.tri_normal.reserve(vis.size() * 18);
  s.tri_rgb.reserve(vis.size() * 18);
  s.line_xyz.reserve(vis.size() * 24);
  s.line_rgb.reserve(vis.size() * 24);
  auto put = [](std::vector<float>& v, const Vec3& p) {
    v.push_back(static_cast<float>(p.x));
    v.push_back(static_cast<float>(p.y));
    v.push_back(static_cast<float>(p.z));
  };
  auto put_rgb = [](std::vector<std::uint8_t>& v, const Rgb& c) { v.insert(v.end(), c.begin(), c.end()); };
  // Corners of a visible face relative to the centre; returns the element's block.
  auto corners = [&](const FaceUse& u, std::array<Vec3, 4>& p, const LocalFace*& lf) -> const ElementBlock& {
    // The block of a global id: block_start is sorted, and there are only a few blocks.
    const std::size_t b = std::upper_bound(d.block_start.begin(), d.block_start.end(), u.elem) - d.block_start.begin() - 1;
    const auto& blk = m.blocks[b];
    const auto nodes = blk.element(u.elem - d.block_start[b]);
    lf = &element_table(blk.type).faces[u.local];
    for (int c = 0; c < lf->size; ++c) p[c] = m.nodes[nodes[lf->v[c]]] - d.centre;
    return blk;
  };
  const int tris[2][3] = {{0, 1, 2}, {0, 2, 3}};
  if (f.below_quality) {
    const std::vector<std::uint8_t> all(m.num_elements(), 1);
    for (const FaceUse& u : visible_faces(d.faces, all)) {
      std::array<Vec3, 4> p;
      const LocalFace* lf = nullptr;
      corners(u, p, lf);
      for (int t = 0; t < lf->size - 2; ++t)
        for (int k : tris[t]) put(s.ghost_xyz, p[k]);
    }
  }
  for (const FaceUse& u : vis) {
    std::array<Vec3, 4> p;
    const LocalFace* lfp = nullptr;
    const ElementBlock& blk = corners(u, p, lfp);
    const LocalFace& lf = *lfp;
    // Newell-style normal from the diagonals (a triangle's own normal when size is 3).
    const Vec3 n = normalized(lf.size == 4 ? cross(p[2] - p[0], p[3] - p[1]) : cross(p[1] - p[0], p[2] - p[0]));
    const Rgb c = colour == ColourBy::Type ? type_colour(blk.type) : quality_colour(d.quality[u.elem]);
    // Edges in a darker shade of the face colour, so that dense meshes keep their colours.
    const Rgb ce{static_cast<std::uint8_t>(c[0] * 0.35), static_cast<std::uint8_t>(c[1] * 0.35),
                 static_cast<std::uint8_t>(c[2] * 0.35)};
    for (int t = 0; t < lf.size - 2; ++t)
      for (int k : tris[t]) {
        put(s.tri_xyz, p[k]);
        put(s.tri_normal, n);
        put_rgb(s.tri_rgb, c);
      }
    for (int e = 0; e < lf.size; ++e) {
      s.mean_edge += norm(p[(e + 1) % lf.size] - p[e]);
      put(s.line_xyz, p[e]);
      put(s.line_xyz, p[(e + 1) % lf.size]);
      put_rgb(s.line_rgb, ce);
      put_rgb(s.line_rgb, ce);
    }
  }
  if (!s.line_xyz.empty()) s.mean_edge /= double(s.line_xyz.size() / 6);
  return s;
}

}  // namespace hc
