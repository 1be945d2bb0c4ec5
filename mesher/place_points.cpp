#include "mesher/place_points.h"

#include <CGAL/AABB_face_graph_triangle_primitive.h>
#include <CGAL/AABB_traits.h>
#include <CGAL/AABB_tree.h>
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Side_of_triangle_mesh.h>
#include <CGAL/Surface_mesh.h>

#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>
#include <unordered_map>

#include "mesh/geometry.h"
#include "mesher/lattice_frame.h"
#include "util/error.h"

namespace hc {

namespace {

using K = CGAL::Exact_predicates_inexact_constructions_kernel;
using Point = K::Point_3;
using SM = CGAL::Surface_mesh<Point>;
using AabbTree = CGAL::AABB_tree<CGAL::AABB_traits<K, CGAL::AABB_face_graph_triangle_primitive<SM>>>;

// Accepted points hashed in cubes of the separation distance: a candidate is compared with the
// points of the 27 cubes around it.
class PointHash {
 public:
  explicit PointHash(double r) : r_(r), r2_(r * r) {}
  bool has_point_near(const Vec3& p) const {
    const auto c = cell(p);
    for (int dx = -1; dx <= 1; ++dx)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dz = -1; dz <= 1; ++dz) {
          const auto it = cells_.find(key(c[0] + dx, c[1] + dy, c[2] + dz));
          if (it == cells_.end()) continue;
          for (const Vec3& q : it->second)
            if (norm2(q - p) < r2_) return true;
        }
    return false;
  }
  void add(const Vec3& p) {
    const auto c = cell(p);
    cells_[key(c[0], c[1], c[2])].push_back(p);
  }

 private:
  std::array<std::int64_t, 3> cell(const Vec3& p) const {
    return {static_cast<std::int64_t>(std::floor(p.x / r_)), static_cast<std::int64_t>(std::floor(p.y / r_)),
            static_cast<std::int64_t>(std::floor(p.z / r_))};
  }
  static std::uint64_t key(std::int64_t x, std::int64_t y, std::int64_t z) {
    const auto u = [](std::int64_t v) { return static_cast<std::uint64_t>(v) & 0x1fffff; };
    return (u(x) << 42) | (u(y) << 21) | u(z);
  }
  double r_, r2_;
  std::unordered_map<std::uint64_t, std::vector<Vec3>> cells_;
};

}  // namespace

nlohmann::json PointReport::to_json() const {
  return {{"surface_points", surface_points}, {"layer_points", layer_points}, {"layer_rejected", layer_rejected},
          {"grid_candidates", grid_candidates}, {"grid_points", grid_points}, {"grid_pushed", grid_pushed},
          {"grid_axes", {{grid_axes[0].x, grid_axes[0].y, grid_axes[0].z}, {grid_axes[1].x, grid_axes[1].y, grid_axes[1].z},
                         {grid_axes[2].x, grid_axes[2].y, grid_axes[2].z}}},
          {"grid_offset", {grid_offset.x, grid_offset.y, grid_offset.z}}, {"grid_alignment", grid_alignment}};
}

std::vector<Vec3> place_points(const Surface& surface, const PointOptions& opt, PointReport* report) {
  const double h = opt.spacing;
  if (!(h > 0)) throw Error(ErrorKind::Internal, "place_points needs a positive spacing");
  PointReport r;
  r.surface_points = surface.vertices.size();

  SM sm;
  for (const auto& p : surface.vertices) sm.add_vertex(Point(p.x, p.y, p.z));
  for (const auto& t : surface.triangles)
    sm.add_face(SM::Vertex_index(static_cast<SM::size_type>(t[0])), SM::Vertex_index(static_cast<SM::size_type>(t[1])),
                SM::Vertex_index(static_cast<SM::size_type>(t[2])));
  AabbTree tree(faces(sm).first, faces(sm).second, sm);
  tree.accelerate_distance_queries();
  const CGAL::Side_of_triangle_mesh<SM, K> side(sm);
  const auto depth = [&](const Vec3& p) { return std::sqrt(tree.squared_distance(Point(p.x, p.y, p.z))); };
  const auto inside = [&](const Vec3& p) { return side(Point(p.x, p.y, p.z)) == CGAL::ON_BOUNDED_SIDE; };

  // Inward offset direction per vertex: the angle-weighted normal, lengthened so that the
  // offset point is one unit from every incident face plane where the faces meet at an edge.
  const std::size_t nv = surface.vertices.size();
  std::vector<Vec3> nsum(nv);
  std::vector<std::vector<Vec3>> fnormals(nv);
  for (const auto& t : surface.triangles) {
    const Vec3 n = normalized(cross(surface.vertices[static_cast<std::size_t>(t[1])] - surface.vertices[static_cast<std::size_t>(t[0])],
                                    surface.vertices[static_cast<std::size_t>(t[2])] - surface.vertices[static_cast<std::size_t>(t[0])]));
    for (int k = 0; k < 3; ++k) {
      const auto v = static_cast<std::size_t>(t[static_cast<std::size_t>(k)]);
      const Vec3 a = normalized(surface.vertices[static_cast<std::size_t>(t[static_cast<std::size_t>((k + 1) % 3)])] - surface.vertices[v]);
      const Vec3 b = normalized(surface.vertices[static_cast<std::size_t>(t[static_cast<std::size_t>((k + 2) % 3)])] - surface.vertices[v]);
      const double angle = std::acos(std::clamp(dot(a, b), -1.0, 1.0));
      nsum[v] += n * angle;
      fnormals[v].push_back(n);
    }
  }
  std::vector<Vec3> offset(nv);
  for (std::size_t v = 0; v < nv; ++v) {
    const Vec3 n = normalized(nsum[v]);
    double c = 1;
    for (const Vec3& f : fnormals[v]) c = std::min(c, dot(f, n));
    offset[v] = -n / std::max(c, 0.5);
  }

  PointHash hash(opt.min_separation * h);
  for (const auto& p : surface.vertices) hash.add(p);
  std::vector<Vec3> out;
  const int layers = std::max(0, opt.layers);
  r.layer_points.assign(static_cast<std::size_t>(layers), 0);
  for (int L = 1; L <= layers; ++L) {
    for (std::size_t v = 0; v < nv; ++v) {
      const Vec3 p = surface.vertices[v] + offset[v] * (L * h);
      if (depth(p) < opt.min_depth_fraction * L * h || hash.has_point_near(p) || !inside(p)) {
        ++r.layer_rejected;
        continue;
      }
      hash.add(p);
      out.push_back(p);
      ++r.layer_points[static_cast<std::size_t>(L - 1)];
    }
    if (opt.progress) opt.progress(0.3 * L / std::max(layers, 1));
  }

  // The core grid: the caller's, or along the part's frame and offset against its planar faces.
  const Lattice lattice = opt.lattice ? *opt.lattice : surface_lattice(surface, h, opt.surface_separation * h, opt.align_grid);
  r.grid_axes = lattice.axes;
  r.grid_offset = lattice.offset;
  r.grid_alignment = frame_alignment(surface, lattice.axes);
  const auto& n = lattice.count;
  const double clearance = (layers + opt.grid_clearance) * h;
  const double surf_sep2 = opt.surface_separation * h * opt.surface_separation * h;
  PointHash surface_hash(std::max(opt.surface_separation, 1e-3) * h);
  for (const auto& p : surface.vertices) surface_hash.add(p);
  for (std::int64_t i = 0; i < n[0]; ++i) {
    for (std::int64_t j = 0; j < n[1]; ++j)
      for (std::int64_t k = 0; k < n[2]; ++k) {
        Vec3 p = lattice.point(i, j, k);
        const double d = depth(p);
        if (d < clearance) {
          // Nearer the surface than the clearance: moved inward to it when not too near, which
          // keeps a cell whose corner would otherwise be lost to tets.
          if (d < opt.push_depth * h || !(d > 0) || !inside(p)) continue;
          const Point q = tree.closest_point(Point(p.x, p.y, p.z));
          const Vec3 qv{q.x(), q.y(), q.z()};
          const Vec3 moved = qv + (p - qv) * (clearance / d);
          if (depth(moved) < 0.9 * clearance || !inside(moved)) continue;
          p = moved;
          ++r.grid_pushed;
        } else if (!inside(p)) {
          continue;
        }
        ++r.grid_candidates;
        if (surf_sep2 > 0 && surface_hash.has_point_near(p)) continue;
        if (layers > 0 && hash.has_point_near(p)) continue;
        hash.add(p);
        out.push_back(p);
        ++r.grid_points;
      }
    if (opt.progress) opt.progress(0.3 + 0.7 * static_cast<double>(i + 1) / static_cast<double>(n[0]));
  }
  if (report) *report = r;
  return out;
}

}  // namespace hc
