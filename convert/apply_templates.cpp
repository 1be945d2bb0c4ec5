#include "convert/apply_templates.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "mesh/element_tables.h"

namespace hc::conv {

FacePatterns hex_face_patterns(const FaceAnalysis& fa, std::size_t c) {
  FacePatterns p{};
  for (int f = 0; f < 6; ++f) p[f] = fa.diag[FaceAnalysis::at(c, f)] != kNoEdge ? FacePattern::Tri : FacePattern::Rect;
  return p;
}

bool apply_template(const HexTemplate& t, const Cell& hex, const FaceAnalysis& fa, std::size_t c,
                    const SharedNodes& shared, std::span<const Vec3> xyz, std::int32_t first_new, bool optimise,
                    std::int32_t* out_tet, std::int32_t* out_prism, std::int32_t* out_hex, Vec3* new_xyz) {
  const std::size_t nref = t.ref_nodes.size();
  std::int32_t g[256];
  std::array<Vec3, 8> corners;
  for (int k = 0; k < 8; ++k) {
    g[k] = hex.n[k];
    corners[k] = xyz[static_cast<std::size_t>(hex.n[k])];
  }
  for (int k = 0; k < 12; ++k) {
    const auto& e = tables::kHexEdges[k];
    g[kTemplateEdge + k] = shared.edge(hex.n[e[0]], hex.n[e[1]]);
  }
  std::array<Vec3, 6> centre;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  for (int f = 0; f < 6; ++f) {
    const auto& v = tables::kHexFaces[f].v;
    const Edge d = fa.diag[FaceAnalysis::at(c, f)];
    if (d != kNoEdge) {
      g[kTemplateFace + f] = shared.edge(d[0], d[1]);
      centre[f] = xyz[static_cast<std::size_t>(g[kTemplateFace + f])];
    } else {
      g[kTemplateFace + f] = shared.quad(hex.n[v[0]], hex.n[v[1]], hex.n[v[2]], hex.n[v[3]]);
      centre[f] = Vec3{nan, nan, nan};
    }
  }
  for (std::size_t k = kTemplateInterior; k < nref; ++k)
    g[k] = first_new + static_cast<std::int32_t>(k - kTemplateInterior);
  bool placed = false;
  if (t.class_id == 0) {
    // The midpoint split: the centre is the mean of the corners, and the eight hexes need only
    // positive corner Jacobians (on the shared nodes as they are), no optimisation.
    Vec3 p[27];
    for (int k = 0; k < kTemplateInterior; ++k) p[k] = xyz[static_cast<std::size_t>(g[k])];
    p[kTemplateInterior] = ((corners[0] + corners[1]) + (corners[2] + corners[3]) + (corners[4] + corners[5]) +
                            (corners[6] + corners[7])) * 0.125;
    placed = std::all_of(t.corners.begin(), t.corners.end(), [&](const auto& k) {
      return triple(p[k[1]] - p[k[0]], p[k[2]] - p[k[0]], p[k[3]] - p[k[0]]) > 0;
    });
    if (placed) new_xyz[0] = p[kTemplateInterior];
    else if (!optimise) return false;
  }
  if (!placed && nref > kTemplateInterior) {
    PlaceOptions po;
    po.optimise = optimise;
    // Optimise only hexes whose mapped template falls well below the reference quality: the
    // others are near parallelepipeds and gain little, and the sweeps cost 10-100x the mapping.
    po.skip_fraction = 0.6;
    PlaceReport pr;
    const auto pos = place_template(t, std::span<const Vec3, 8>(corners), centre, po, &pr);
    if (!pr.valid) return false;
    for (std::size_t k = kTemplateInterior; k < nref; ++k) new_xyz[k - kTemplateInterior] = pos[k];
  }
  for (const auto& b : t.blocks) {
    std::int32_t*& out = b.type == ElemType::Tet4 ? out_tet : (b.type == ElemType::Prism6 ? out_prism : out_hex);
    for (auto v : b.conn) *out++ = g[v];
  }
  return true;
}

}  // namespace hc::conv
