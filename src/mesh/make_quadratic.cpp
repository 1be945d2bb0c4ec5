#include "mesh/make_quadratic.h"

#include <algorithm>
#include <map>
#include <memory>
#include <unordered_map>

#include "mesh/boundary_patches.h"
#include "mesh/element_tables.h"
#include "mesh/geometry.h"
#include "mesh/quadratic_jacobian.h"
#include "mesh/topology.h"
#include "util/error.h"

namespace hc {
namespace {

std::uint64_t edge_code(std::int32_t a, std::int32_t b) {
  if (a > b) std::swap(a, b);
  return (static_cast<std::uint64_t>(static_cast<std::uint32_t>(a)) << 32) | static_cast<std::uint32_t>(b);
}

// Puts moved mid-edge nodes back on their straight edges wherever curving spoiled an element;
// repeats because a reverted node also changes the neighbours that share it.
void revert_folding(Mesh& q, std::size_t first_new, double min_ratio, QuadraticReport& rep) {
  const std::vector<Vec3> curved = q.nodes;
  std::vector<Vec3> straight = q.nodes;
  std::vector<char> moved(q.nodes.size(), 0);
  for (const auto& b : q.blocks) {
    if (!is_quadratic(b.type)) continue;
    const auto& edges = element_table(b.type).edges;
    const int nc = corners_per_element(b.type);
    for (std::size_t i = 0; i < b.size(); ++i) {
      const auto e = b.element(i);
      for (std::size_t k = 0; k < edges.size(); ++k) {
        const std::int32_t mid = e[nc + k];
        if (static_cast<std::size_t>(mid) < first_new) continue;
        straight[mid] = (q.nodes[e[edges[k][0]]] + q.nodes[e[edges[k][1]]]) * 0.5;
        moved[mid] = norm2(straight[mid] - curved[mid]) > 0;
      }
    }
  }
  for (int pass = 0; pass < 20; ++pass) {
    std::size_t changed = 0;
    for (const auto& b : q.blocks) {
      if (!is_quadratic(b.type)) continue;
      const int n = nodes_per_element(b.type);
      for (std::size_t i = 0; i < b.size(); ++i) {
        const auto e = b.element(i);
        bool any = false;
        for (int k = 0; k < n; ++k) any |= moved[e[k]] != 0;
        if (!any) continue;
        const double r = jacobian_ratio(b.type, e, q.nodes);
        if (r >= min_ratio) continue;
        const double r0 = jacobian_ratio(b.type, e, straight);
        if (r >= 0.5 * r0 && r > 0) continue;  // no worse than half of what straight edges give
        for (int k = 0; k < n; ++k)
          if (moved[e[k]]) {
            q.nodes[e[k]] = straight[e[k]];
            moved[e[k]] = 0;
            ++changed;
          }
      }
    }
    rep.reverted += changed;
    if (changed == 0) break;
  }
}

}  // namespace

Mesh make_quadratic(const Mesh& m, const QuadraticOptions& opt, QuadraticReport* report) {
  QuadraticReport rep;
  for (const auto& b : m.blocks)
    if (b.type == ElemType::Pyramid5 && b.size() > 0)
      throw Error(ErrorKind::BadInput,
                  "quadratic elements: the mesh has " + std::to_string(b.size()) + " pyramids, which have no "
                  "quadratic form (CalculiX has no pyramid element)",
                  {}, "convert the mesh to a conformal hex/prism/tet mesh first");

  // Edge -> mid-edge node id, first from elements that already have them.
  std::unordered_map<std::uint64_t, std::int32_t> mid;
  for (const auto& b : m.blocks) {
    if (!is_quadratic(b.type)) continue;
    const auto& edges = element_table(b.type).edges;
    const int nc = corners_per_element(b.type);
    for (std::size_t i = 0; i < b.size(); ++i) {
      const auto e = b.element(i);
      for (std::size_t k = 0; k < edges.size(); ++k) mid.emplace(edge_code(e[edges[k][0]], e[edges[k][1]]), e[nc + k]);
    }
  }

  Mesh out;
  out.nodes = m.nodes;
  // New nodes in sorted edge order, so the numbering does not depend on hashing.
  const auto edges = unique_edges(m);
  for (const auto& e : edges) {
    auto [it, inserted] = mid.emplace(edge_code(e[0], e[1]), static_cast<std::int32_t>(out.nodes.size()));
    if (!inserted) continue;
    out.nodes.push_back((m.nodes[e[0]] + m.nodes[e[1]]) * 0.5);
    ++rep.new_nodes;
  }

  if (opt.boundary_midpoint) {
    std::map<std::uint64_t, std::array<std::int32_t, 2>> bedges;  // ordered: deterministic
    for (const auto& f : boundary_faces(m))
      for (int i = 0; i < f.size; ++i) {
        const std::int32_t a = f.nodes[i], b = f.nodes[(i + 1) % f.size];
        bedges.emplace(edge_code(a, b), std::array<std::int32_t, 2>{std::min(a, b), std::max(a, b)});
      }
    rep.boundary_edges = bedges.size();
    for (const auto& [code, e] : bedges) {
      const std::int32_t id = mid.at(code);
      if (id < static_cast<std::int32_t>(m.nodes.size())) continue;  // an existing quadratic node: leave it
      const Vec3 pa = m.nodes[e[0]], pb = m.nodes[e[1]];
      const Vec3 q = opt.boundary_midpoint(e[0], e[1], pa, pb);
      const double move = norm(q - out.nodes[id]);
      if (!is_finite(q) || move > opt.max_relative_move * norm(pb - pa)) {
        ++rep.kept_straight;
        continue;
      }
      if (move > 0) ++rep.moved;
      rep.max_move = std::max(rep.max_move, move);
      out.nodes[id] = q;
    }
  }

  for (const auto& b : m.blocks) {
    if (is_quadratic(b.type)) {
      out.blocks.push_back(b);
      continue;
    }
    ElementBlock q;
    q.type = quadratic_type(b.type);
    q.region = b.region;
    const auto& tedges = element_table(b.type).edges;
    const int nc = corners_per_element(b.type);
    q.conn.reserve(b.size() * static_cast<std::size_t>(nodes_per_element(q.type)));
    for (std::size_t i = 0; i < b.size(); ++i) {
      const auto e = b.element(i);
      for (int c = 0; c < nc; ++c) q.conn.push_back(e[c]);
      for (const auto& te : tedges) q.conn.push_back(mid.at(edge_code(e[te[0]], e[te[1]])));
    }
    out.blocks.push_back(std::move(q));
  }
  if (rep.moved > 0) revert_folding(out, m.nodes.size(), opt.min_jacobian_ratio, rep);
  if (report) *report = rep;
  return out;
}

EdgeMidpointFn project_to_surface(const Mesh& linear, const SurfaceProjector& projector, double feature_angle_deg) {
  auto tri_label = std::make_shared<std::vector<std::int32_t>>(surface_patch_labels(projector.surface(), feature_angle_deg));
  const std::vector<ElementFace> faces = boundary_faces(linear);
  const std::vector<std::int32_t> face_label = face_patch_labels(linear, faces, projector, *tri_label);
  // Edge -> the labels of its boundary faces (two on a manifold boundary; kept up to two distinct).
  auto edge_labels = std::make_shared<std::unordered_map<std::uint64_t, std::array<std::int32_t, 2>>>();
  for (std::size_t f = 0; f < faces.size(); ++f)
    for (int i = 0; i < faces[f].size; ++i) {
      auto [it, inserted] = edge_labels->emplace(edge_code(faces[f].nodes[i], faces[f].nodes[(i + 1) % faces[f].size]),
                                                 std::array<std::int32_t, 2>{face_label[f], -1});
      if (!inserted && it->second[0] != face_label[f]) it->second[1] = face_label[f];
    }
  const double tol = 1e-12 * bounding_box(projector.surface().vertices).diagonal();
  return [&projector, tri_label, edge_labels, tol](std::int32_t a, std::int32_t b, const Vec3& pa, const Vec3& pb) {
    const Vec3 mid = (pa + pb) * 0.5;
    const auto it = edge_labels->find(edge_code(a, b));
    if (it == edge_labels->end()) return projector.nearest(mid).point;
    auto on = [&](std::int32_t l, const Vec3& x) {
      const SurfacePoint q = projector.nearest(x, [&](std::int32_t t) { return (*tri_label)[t] == l; });
      return q.triangle >= 0 ? q.point : x;
    };
    const auto [la, lb] = it->second;
    if (lb < 0) return on(la, mid);
    Vec3 x = mid;
    for (int iter = 0; iter < 100; ++iter) {
      const Vec3 y = on(lb, on(la, x));
      const bool done = norm(y - x) <= tol;
      x = y;
      if (done) break;
    }
    return x;
  };
}

}  // namespace hc
