#include "mesher/fit_boundary.h"

#include <CGAL/AABB_traits.h>
#include <CGAL/AABB_tree.h>
#include <CGAL/AABB_triangle_primitive.h>
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>

#include <algorithm>
#include <limits>
#include <nlohmann/json.hpp>
#include <vector>

#include "mesh/geometry.h"
#include "mesh/topology.h"

namespace hc {

namespace {
using K = CGAL::Exact_predicates_inexact_constructions_kernel;
using Triangle = K::Triangle_3;
using Tree = CGAL::AABB_tree<CGAL::AABB_traits<K, CGAL::AABB_triangle_primitive<K, std::vector<Triangle>::const_iterator>>>;
}  // namespace

nlohmann::json FitReport::to_json() const {
  return {{"boundary_nodes", boundary_nodes}, {"moved", moved}, {"refused", refused}, {"max_move", max_move}};
}

void fit_boundary(Mesh& m, const Surface& surface, double min_sj, FitReport* report) {
  FitReport r;
  std::vector<Triangle> tris;
  tris.reserve(surface.triangles.size());
  const auto P = [&](std::int32_t v) {
    const Vec3& p = surface.vertices[static_cast<std::size_t>(v)];
    return K::Point_3(p.x, p.y, p.z);
  };
  for (const auto& t : surface.triangles) tris.emplace_back(P(t[0]), P(t[1]), P(t[2]));
  Tree tree(tris.begin(), tris.end());
  tree.accelerate_distance_queries();

  std::vector<char> on_boundary(m.nodes.size(), 0);
  for (const ElementFace& f : boundary_faces(m))
    for (int k = 0; k < f.size; ++k) on_boundary[static_cast<std::size_t>(f.nodes[static_cast<std::size_t>(k)])] = 1;
  const auto n2e = node_to_elements(m);
  const auto worst_around = [&](std::size_t v) {
    double w = std::numeric_limits<double>::infinity();
    for (std::uint32_t e : n2e[v]) {
      const ElemRef ref = m.ref(e);
      w = std::min(w, min_scaled_jacobian(m.type(ref), m.element(ref), m.nodes));
    }
    return w;
  };
  for (std::size_t v = 0; v < m.nodes.size(); ++v) {
    if (!on_boundary[v]) continue;
    ++r.boundary_nodes;
    const Vec3 old = m.nodes[v];
    const K::Point_3 c = tree.closest_point(K::Point_3(old.x, old.y, old.z));
    const Vec3 target{c.x(), c.y(), c.z()};
    const double move = norm(target - old);
    if (move == 0) continue;
    const double floor = std::min(min_sj, worst_around(v));
    bool done = false;
    for (double t : {1.0, 0.5}) {
      m.nodes[v] = lerp(old, target, t);
      if (worst_around(v) >= floor) {
        done = true;
        ++r.moved;
        r.max_move = std::max(r.max_move, t * move);
        break;
      }
    }
    if (!done) {
      m.nodes[v] = old;
      ++r.refused;
    }
  }
  if (report) *report = r;
}

}  // namespace hc
