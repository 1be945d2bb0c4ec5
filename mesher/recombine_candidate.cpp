#include "recombine_candidate.h"

#include <algorithm>
#include <cmath>

#include "mesh/element_tables.h"
#include "mesh/geometry.h"

namespace hc {

int Candidate::face_size(int f) const { return element_table(type).faces[static_cast<std::size_t>(f)].size; }

std::int32_t Candidate::face_node(int f, int c) const {
  return v[element_table(type).faces[static_cast<std::size_t>(f)].v[static_cast<std::size_t>(c)]];
}

std::array<std::int32_t, 2> Candidate::diagonal(int f) const {
  const int d = diag[static_cast<std::size_t>(f)];
  const std::int32_t a = face_node(f, d), b = face_node(f, d + 2);
  return {std::min(a, b), std::max(a, b)};
}

bool quad_shape_ok(const Vec3& p0, const Vec3& p1, const Vec3& p2, const Vec3& p3, const ShapeLimits& lim) {
  const Vec3 p[4] = {p0, p1, p2, p3};
  const Vec3 mean = cross(p2 - p0, p3 - p1);
  const double ml = norm(mean);
  if (!(ml > 0)) return false;
  Vec3 n[4];
  for (int i = 0; i < 4; ++i) {
    const Vec3 a = p[(i + 1) % 4] - p[i], b = p[(i + 3) % 4] - p[i];
    n[i] = cross(a, b);
    const double l = norm(a) * norm(b);
    if (!(l > 0) || dot(n[i], mean) / (l * ml) < lim.min_scaled_jacobian) return false;
  }
  // Split 0-2 has triangles (0,1,2), (0,2,3) whose normals are the corner normals at 1 and 3.
  auto cosang = [](const Vec3& a, const Vec3& b) { return dot(a, b) / (norm(a) * norm(b)); };
  return cosang(n[1], n[3]) >= lim.cos_max_warp && cosang(n[0], n[2]) >= lim.cos_max_warp;
}

bool bind_candidate(Candidate& c, const TetAdjacency& adj, const ShapeLimits& lim) {
  const ElementTable& tab = element_table(c.type);
  const int ncorner = c.type == ElemType::Hex8 ? 8 : 6;
  const std::span<const std::int32_t> nodes(c.v.data(), static_cast<std::size_t>(ncorner));
  for (int i = 1; i < c.ntets && !adj.region.empty(); ++i)
    if (adj.region[static_cast<std::size_t>(c.tets[static_cast<std::size_t>(i)])] != adj.region[static_cast<std::size_t>(c.tets[0])])
      return false;  // an element never spans two regions
  c.quality = min_scaled_jacobian(c.type, nodes, adj.xyz);
  if (!(c.quality >= lim.min_scaled_jacobian)) return false;

  // Corner bit masks of every face, to place each outer triangle on its face.
  auto corner_of = [&](std::int32_t node) {
    for (int i = 0; i < ncorner; ++i)
      if (c.v[static_cast<std::size_t>(i)] == node) return i;
    return -1;
  };
  std::array<unsigned, 6> face_mask{};
  for (int f = 0; f < c.num_faces(); ++f)
    for (int k = 0; k < tab.faces[static_cast<std::size_t>(f)].size; ++k)
      face_mask[static_cast<std::size_t>(f)] |= 1u << tab.faces[static_cast<std::size_t>(f)].v[static_cast<std::size_t>(k)];

  std::array<int, 6> count{};
  std::array<int, 6> omitted{};  // for quads: first omitted corner slot seen (0..3)
  c.halves.fill(FaceHalf{});
  const auto inside = [&](std::int32_t t) {
    for (int i = 0; i < c.ntets; ++i)
      if (c.tets[static_cast<std::size_t>(i)] == t) return true;
    return false;
  };
  for (int i = 0; i < c.ntets; ++i) {
    const std::int32_t t = c.tets[static_cast<std::size_t>(i)];
    const auto& tv = adj.tets[static_cast<std::size_t>(t)];
    unsigned tmask = 0;
    for (std::int32_t n : tv) {
      const int k = corner_of(n);
      if (k < 0) return false;
      tmask |= 1u << k;
    }
    for (int l = 0; l < 4; ++l) {
      const std::int32_t o = adj.nbr[static_cast<std::size_t>(t)][static_cast<std::size_t>(l)];
      if (o >= 0 && inside(o)) continue;
      const unsigned m = tmask & ~(1u << corner_of(tv[static_cast<std::size_t>(l)]));
      int f = 0;
      while (f < c.num_faces() && (m & ~face_mask[static_cast<std::size_t>(f)]) != 0) ++f;
      if (f == c.num_faces()) return false;  // an outer triangle that is not on a face
      const auto fs = static_cast<std::size_t>(f);
      const LocalFace& lf = tab.faces[fs];
      if (lf.size == 3) {
        if (count[fs]++ > 0) return false;
        c.halves[2 * fs] = {t, static_cast<std::int8_t>(l)};
        continue;
      }
      int k = 0;  // the face corner the triangle leaves out
      while (m & (1u << lf.v[static_cast<std::size_t>(k)])) ++k;
      if (count[fs] == 1 && (omitted[fs] + 2) % 4 != k) return false;  // overlapping halves
      if (count[fs]++ > 1) return false;
      omitted[fs] = k;
      c.diag[fs] = (k == 1 || k == 3) ? 0 : 1;
      c.halves[2 * fs + ((k == 3 || k == 0) ? 0 : 1)] = {t, static_cast<std::int8_t>(l)};
    }
  }
  for (int f = 0; f < c.num_faces(); ++f) {
    const auto fs = static_cast<std::size_t>(f);
    if (count[fs] != (tab.faces[fs].size == 4 ? 2 : 1)) return false;
    if (tab.faces[fs].size == 4 &&
        !quad_shape_ok(adj.xyz[static_cast<std::size_t>(c.face_node(f, 0))], adj.xyz[static_cast<std::size_t>(c.face_node(f, 1))],
                       adj.xyz[static_cast<std::size_t>(c.face_node(f, 2))], adj.xyz[static_cast<std::size_t>(c.face_node(f, 3))], lim))
      return false;
  }
  return true;
}

}  // namespace hc
