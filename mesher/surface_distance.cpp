#include "mesher/surface_distance.h"

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Polygon_mesh_processing/distance.h>
#include <CGAL/Polygon_mesh_processing/measure.h>
#include <CGAL/Random.h>
#include <CGAL/Surface_mesh.h>
#include <CGAL/spatial_sort.h>

#include <algorithm>
#include <cmath>
#include <memory>
#include <utility>
#include <vector>

#include "mesh/topology.h"
#include "mesher/triangle_search.h"
#include "util/error.h"
#include "util/parallel_chunks.h"

namespace hc {

namespace {

using K = CGAL::Exact_predicates_inexact_constructions_kernel;
using SM = CGAL::Surface_mesh<K::Point_3>;
namespace PMP = CGAL::Polygon_mesh_processing;

// Triangles as a face graph; non-manifold spots are fine for distance queries, so faces CGAL
// cannot add to a halfedge mesh are added with their own copies of the vertices.
SM to_cgal(const Surface& s) {
  SM m;
  for (const auto& p : s.vertices) m.add_vertex({p.x, p.y, p.z});
  for (const auto& t : s.triangles) {
    std::array<SM::Vertex_index, 3> v{};
    for (int k = 0; k < 3; ++k) v[static_cast<std::size_t>(k)] = SM::Vertex_index(static_cast<SM::size_type>(t[static_cast<std::size_t>(k)]));
    if (m.add_face(v[0], v[1], v[2]) == SM::null_face()) {
      for (auto& x : v) {
        const K::Point_3 p = m.point(x);  // a copy: adding a vertex may move the points
        x = m.add_vertex(p);
      }
      m.add_face(v[0], v[1], v[2]);
    }
  }
  return m;
}

// Random samples on `from` as CGAL's approximate_Hausdorff_distance takes them, each measured
// to `to` with a TriangleSearch (CGAL's own tree is slow on CAD inputs' long thin triangles),
// on every core. Returns the farthest sample's distance and position.
std::pair<double, Vec3> one_sided(const SM& from, const Surface& to, double spacing, const TriangleSearch* to_search) {
  const double area = PMP::area(from);
  const auto n = static_cast<std::size_t>(std::clamp(area / (spacing * spacing), 1000.0, 300000.0));
  std::vector<K::Point_3> pts;
  // random_seed covers the face samples only; the edge samples draw from CGAL's default
  // generator, seeded from the clock: seeded here, the distance is the same on every run.
  CGAL::get_default_random() = CGAL::Random(1);
  PMP::sample_triangle_mesh(from, std::back_inserter(pts), CGAL::parameters::number_of_points_on_faces(n).random_seed(1));
  CGAL::spatial_sort(pts.begin(), pts.end());  // each query starts from the answer before
  std::unique_ptr<TriangleSearch> own_search;
  if (!to_search) own_search = std::make_unique<TriangleSearch>(to, 4 * spacing);
  const TriangleSearch& search = to_search ? *to_search : *own_search;
  constexpr std::size_t kChunk = 4096;
  std::vector<std::pair<double, Vec3>> worst(num_chunks(pts.size(), kChunk), {-1.0, Vec3{}});
  parallel_chunks(pts.size(), kChunk, [&](std::size_t c, std::size_t b, std::size_t e) {
    std::int64_t hint = -1;
    for (std::size_t i = b; i < e; ++i) {
      const Vec3 p{pts[i].x(), pts[i].y(), pts[i].z()};
      const TriangleSearch::Hit h = search.closest(p, hint);
      hint = h.triangle;
      if (const double d2 = dot(h.point - p, h.point - p); d2 > worst[c].first) worst[c] = {d2, p};
    }
  });
  const auto far = *std::max_element(worst.begin(), worst.end(), [](const auto& x, const auto& y) { return x.first < y.first; });
  return {std::sqrt(std::max(far.first, 0.0)), far.second};
}

}  // namespace

Surface boundary_surface(const Mesh& m) { return boundary_surface(m, boundary_faces(m)); }

Surface boundary_surface(const Mesh& m, const std::vector<ElementFace>& faces) {
  Surface s;
  std::vector<std::int32_t> id(m.nodes.size(), -1);
  const auto node = [&](std::int32_t v) {
    auto& i = id[static_cast<std::size_t>(v)];
    if (i < 0) {
      i = static_cast<std::int32_t>(s.vertices.size());
      s.vertices.push_back(m.nodes[static_cast<std::size_t>(v)]);
    }
    return i;
  };
  for (const ElementFace& f : faces) {
    s.triangles.push_back({node(f.nodes[0]), node(f.nodes[1]), node(f.nodes[2])});
    if (f.size == 4) s.triangles.push_back({node(f.nodes[0]), node(f.nodes[2]), node(f.nodes[3])});
  }
  return s;
}

SurfaceDistance hausdorff_distance(const Surface& a, const Surface& b, double spacing, const TriangleSearch* a_search) {
  if (a.triangles.empty() || b.triangles.empty())
    throw Error(ErrorKind::Internal, "hausdorff_distance needs two non-empty surfaces");
  const auto [ab, a_far] = one_sided(to_cgal(a), b, spacing, nullptr);
  const auto [ba, b_far] = one_sided(to_cgal(b), a, spacing, a_search);
  return {ab, ba, a_far, b_far};
}

}  // namespace hc
