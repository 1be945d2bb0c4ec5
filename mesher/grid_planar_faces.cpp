#include "mesher/grid_planar_faces.h"

#include <CGAL/Constrained_Delaunay_triangulation_2.h>
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Triangulation_face_base_with_info_2.h>
#include <CGAL/Triangulation_vertex_base_with_info_2.h>

#include <algorithm>
#include <cmath>
#include <deque>
#include <nlohmann/json.hpp>
#include <limits>
#include <numbers>
#include <unordered_map>

#include "mesh/topology.h"

namespace hc {

namespace {

using K = CGAL::Exact_predicates_inexact_constructions_kernel;
using Vb = CGAL::Triangulation_vertex_base_with_info_2<std::int64_t, K>;
using Fb = CGAL::Constrained_triangulation_face_base_2<K, CGAL::Triangulation_face_base_with_info_2<int, K>>;
using Tds = CGAL::Triangulation_data_structure_2<Vb, Fb>;
using Cdt = CGAL::Constrained_Delaunay_triangulation_2<K, Tds, CGAL::Exact_predicates_tag>;
using P2 = K::Point_2;

// Nesting depth of every face: 0 outside, odd inside the outline (holes count up again).
void mark_domains(Cdt& cdt) {
  for (auto f = cdt.all_faces_begin(); f != cdt.all_faces_end(); ++f) f->info() = -1;
  std::deque<std::pair<Cdt::Face_handle, int>> seeds{{cdt.infinite_face(), 0}};
  while (!seeds.empty()) {
    const auto [start, level] = seeds.front();
    seeds.pop_front();
    if (start->info() != -1) continue;
    std::deque<Cdt::Face_handle> queue{start};
    start->info() = level;
    while (!queue.empty()) {
      const Cdt::Face_handle f = queue.front();
      queue.pop_front();
      for (int i = 0; i < 3; ++i) {
        const Cdt::Face_handle g = f->neighbor(i);
        if (g->info() != -1) continue;
        if (cdt.is_constrained({f, i})) {
          seeds.emplace_back(g, level + 1);
        } else {
          g->info() = level;
          queue.push_back(g);
        }
      }
    }
  }
}

double segment_distance2(const Vec3& p, const Vec3& a, const Vec3& b) {
  const Vec3 ab = b - a;
  const double l2 = dot(ab, ab);
  const double t = l2 > 0 ? std::clamp(dot(p - a, ab) / l2, 0.0, 1.0) : 0.0;
  return norm2(p - (a + ab * t));
}

}  // namespace

nlohmann::json PlanarGridReport::to_json() const {
  return {{"faces", faces},
          {"grid_vertices", grid_vertices},
          {"removed_vertices", removed_vertices},
          {"triangles_before", triangles_before},
          {"triangles_after", triangles_after},
          {"area_fraction", area_fraction}};
}

void grid_planar_faces(Surface& s, const Lattice& lattice, const PlanarGridOptions& opt, PlanarGridReport* report) {
  PlanarGridReport r;
  const std::size_t nt = s.triangles.size();
  r.triangles_before = nt;
  const double h = lattice.spacing;
  const auto vtx = [&](std::int32_t v) -> const Vec3& { return s.vertices[static_cast<std::size_t>(v)]; };

  std::vector<Vec3> normal(nt);
  std::vector<double> area(nt);
  double total_area = 0;
  for (std::size_t t = 0; t < nt; ++t) {
    const auto& tri = s.triangles[t];
    const Vec3 x = cross(vtx(tri[1]) - vtx(tri[0]), vtx(tri[2]) - vtx(tri[0]));
    area[t] = 0.5 * norm(x);
    normal[t] = area[t] > 0 ? x / (2 * area[t]) : Vec3{};
    total_area += area[t];
  }
  // The triangle across each edge (the surface is closed and manifold: two per edge).
  std::unordered_map<std::uint64_t, std::array<std::int64_t, 2>> across;
  across.reserve(3 * nt / 2);
  for (std::size_t t = 0; t < nt; ++t)
    for (int k = 0; k < 3; ++k) {
      auto [it, fresh] = across.try_emplace(edge_key(s.triangles[t][static_cast<std::size_t>(k)], s.triangles[t][static_cast<std::size_t>((k + 1) % 3)]),
                                            std::array<std::int64_t, 2>{-1, -1});
      it->second[it->second[0] < 0 ? 0 : 1] = static_cast<std::int64_t>(t);
    }
  const auto neighbour = [&](std::size_t t, int k) {
    const auto& e = across.at(edge_key(s.triangles[t][static_cast<std::size_t>(k)], s.triangles[t][static_cast<std::size_t>((k + 1) % 3)]));
    return e[0] == static_cast<std::int64_t>(t) ? e[1] : e[0];
  };

  const double cos_max = std::cos(opt.angle_deg * std::numbers::pi / 180);
  const double tol = opt.plane_tolerance * h;
  const double clearance2 = opt.edge_clearance * h * opt.edge_clearance * h;
  const auto facing_axis = [&](std::size_t t) {
    for (int k = 0; k < 3; ++k) {
      const double d = dot(normal[t], lattice.axes[static_cast<std::size_t>(k)]);
      if (std::abs(d) >= cos_max) return d > 0 ? k + 1 : -(k + 1);
    }
    return 0;
  };

  std::vector<int> region(nt, -1);
  std::vector<bool> drop(nt, false);
  std::vector<std::array<std::int32_t, 3>> added;
  std::vector<std::int32_t> added_solid;
  const auto solid_of = [&](std::size_t t) { return s.solid.empty() ? 0 : s.solid[t]; };
  int regions = 0;
  for (std::size_t seed = 0; seed < nt; ++seed) {
    if (region[seed] >= 0) continue;
    const int axis = facing_axis(seed);
    if (axis == 0) continue;
    const Vec3 e = lattice.axes[static_cast<std::size_t>(std::abs(axis) - 1)];
    const double c0 = dot(vtx(s.triangles[seed][0]), e);
    const auto on_plane = [&](std::size_t t) {
      for (const auto v : s.triangles[t])
        if (std::abs(dot(vtx(v), e) - c0) > tol) return false;
      return true;
    };
    if (!on_plane(seed)) continue;
    // The face: triangles facing the same way on the same plane, reached across edges.
    const int id = regions++;
    std::vector<std::size_t> tris{seed};
    region[seed] = id;
    for (std::size_t q = 0; q < tris.size(); ++q)
      for (int k = 0; k < 3; ++k) {
        const std::int64_t u = neighbour(tris[q], k);
        if (u < 0 || region[static_cast<std::size_t>(u)] >= 0) continue;
        const auto uu = static_cast<std::size_t>(u);
        if (facing_axis(uu) != axis || solid_of(uu) != solid_of(seed) || !on_plane(uu)) continue;
        region[uu] = id;
        tris.push_back(uu);
      }
    double face_area = 0;
    Vec3 n_sum;
    for (const std::size_t t : tris) {
      face_area += area[t];
      n_sum += normal[t] * area[t];
    }
    if (face_area < opt.min_area * h * h) continue;

    // Its outline: the edges to triangles of other faces, as oriented in the face.
    std::vector<std::array<std::int32_t, 2>> outline;
    for (const std::size_t t : tris)
      for (int k = 0; k < 3; ++k) {
        const std::int64_t u = neighbour(t, k);
        if (u >= 0 && region[static_cast<std::size_t>(u)] == id) continue;
        outline.push_back({s.triangles[t][static_cast<std::size_t>(k)], s.triangles[t][static_cast<std::size_t>((k + 1) % 3)]});
      }

    // Plane coordinates with (a, b, face normal) right-handed, so that counter-clockwise
    // triangles of the plane face outward like the old ones.
    const int k0 = std::abs(axis) - 1;
    Vec3 a = lattice.axes[static_cast<std::size_t>((k0 + 1) % 3)], b = lattice.axes[static_cast<std::size_t>((k0 + 2) % 3)];
    if (axis < 0) std::swap(a, b);
    const Vec3 plane_n = normalized(n_sum);
    Vec3 plane_p;
    for (const auto& ed : outline) plane_p += vtx(ed[0]);
    plane_p = plane_p / static_cast<double>(outline.size());
    const auto to3 = [&](double u, double v) {
      const Vec3 q = a * u + b * v;
      const double w = dot(plane_p - q, plane_n) / dot(e, plane_n);
      return q + e * w;
    };

    Cdt cdt;
    std::unordered_map<std::int32_t, Cdt::Vertex_handle> handle;
    double umin = 1e300, umax = -1e300, vmin = 1e300, vmax = -1e300;
    for (const auto& ed : outline)
      for (const std::int32_t v : ed) {
        if (handle.count(v)) continue;
        const double u = dot(vtx(v), a), w = dot(vtx(v), b);
        umin = std::min(umin, u), umax = std::max(umax, u), vmin = std::min(vmin, w), vmax = std::max(vmax, w);
        const auto vh = cdt.insert(P2(u, w));
        vh->info() = v;
        handle[v] = vh;
      }
    if (cdt.number_of_vertices() != handle.size()) continue;  // two outline vertices at one point
    for (const auto& ed : outline) cdt.insert_constraint(handle[ed[0]], handle[ed[1]]);
    mark_domains(cdt);

    std::vector<std::array<Vec3, 2>> outline2;  // plane coordinates in x, y
    const auto plane_xy = [&](std::int32_t v) {
      const P2& p = handle.at(v)->point();
      return Vec3{p.x(), p.y(), 0};
    };
    for (const auto& ed : outline) outline2.push_back({plane_xy(ed[0]), plane_xy(ed[1])});
    const auto outline_distance2 = [&](const Vec3& p) {
      double d2 = std::numeric_limits<double>::max();
      for (const auto& [pa, pb] : outline2) d2 = std::min(d2, segment_distance2(p, pa, pb));
      return d2;
    };
    // The lattice's columns through the face, kept clear of its outline.
    const double u0 = dot(lattice.base, a), v0 = dot(lattice.base, b);
    std::vector<Vec3> grid;  // plane coordinates in x, y
    for (auto i = static_cast<std::int64_t>(std::ceil((umin - u0) / h)); u0 + static_cast<double>(i) * h <= umax; ++i)
      for (auto j = static_cast<std::int64_t>(std::ceil((vmin - v0) / h)); v0 + static_cast<double>(j) * h <= vmax; ++j) {
        const double u = u0 + static_cast<double>(i) * h, v = v0 + static_cast<double>(j) * h;
        const Cdt::Face_handle f = cdt.locate(P2(u, v));
        if (cdt.is_infinite(f) || f->info() % 2 == 0) continue;
        const Vec3 p{u, v, 0};
        if (outline_distance2(p) >= clearance2) grid.push_back(p);
      }
    if (grid.empty()) continue;
    const std::size_t outline_vertices = handle.size();
    const auto first_new = static_cast<std::int64_t>(s.vertices.size());
    for (std::size_t g = 0; g < grid.size(); ++g) {
      const auto vh = cdt.insert(P2(grid[g].x, grid[g].y));
      vh->info() = first_new + static_cast<std::int64_t>(g);
    }
    mark_domains(cdt);
    // The strip between the outline and the grid is up to 1.5 cells wide, and the outline's
    // vertices are often closer than a cell: its triangles would be long and thin (and so
    // would the tets on them). Thin triangles touching the outline whose circle is wider than
    // fill_radius cells get a vertex at their centroid, a few rounds.
    const double fill2 = opt.fill_clearance * opt.fill_clearance * h * h;
    for (int round = 0; round < opt.fill_rounds; ++round) {
      std::vector<Vec3> centroids;
      for (auto f = cdt.finite_faces_begin(); f != cdt.finite_faces_end(); ++f) {
        if (f->info() % 2 == 0) continue;
        bool on_outline = false;
        for (int k = 0; k < 3; ++k) on_outline |= f->vertex(k)->info() < first_new;
        if (!on_outline) continue;
        const P2 &pa = f->vertex(0)->point(), &pb = f->vertex(1)->point(), &pc = f->vertex(2)->point();
        if (CGAL::squared_radius(pa, pb, pc) <= opt.fill_radius * opt.fill_radius * h * h) continue;
        // Only thin ones: a wide triangle of fine shape gains nothing from a vertex inside.
        const double e2[3] = {CGAL::squared_distance(pb, pc), CGAL::squared_distance(pc, pa), CGAL::squared_distance(pa, pb)};
        const int shortest = static_cast<int>(std::min_element(e2, e2 + 3) - e2);
        const P2& apex = f->vertex(shortest)->point();
        const P2& o1 = f->vertex((shortest + 1) % 3)->point();
        const P2& o2 = f->vertex((shortest + 2) % 3)->point();
        const double cos_apex = ((o1.x() - apex.x()) * (o2.x() - apex.x()) + (o1.y() - apex.y()) * (o2.y() - apex.y())) /
                                std::sqrt(e2[(shortest + 1) % 3] * e2[(shortest + 2) % 3]);
        if (cos_apex < std::cos(opt.fill_angle_deg * std::numbers::pi / 180)) continue;
        const Vec3 c{(pa.x() + pb.x() + pc.x()) / 3, (pa.y() + pb.y() + pc.y()) / 3, 0};
        // Not near the outline or another vertex: that would make a sliver of its own.
        double near2 = std::numeric_limits<double>::max();  // to the face's and its neighbours' vertices
        for (int k = 0; k < 3; ++k) {
          near2 = std::min(near2, CGAL::squared_distance(f->vertex(k)->point(), P2(c.x, c.y)));
          const auto g = f->neighbor(k);
          if (!cdt.is_infinite(g)) near2 = std::min(near2, CGAL::squared_distance(g->vertex(g->index(f))->point(), P2(c.x, c.y)));
        }
        if (near2 < fill2 || outline_distance2(c) < fill2) continue;
        bool apart = true;
        for (const Vec3& o : centroids) apart = apart && norm2(o - c) >= fill2;
        if (apart) centroids.push_back(c);
      }
      if (centroids.empty()) break;
      for (const Vec3& c : centroids) {
        const auto vh = cdt.insert(P2(c.x, c.y));
        vh->info() = first_new + static_cast<std::int64_t>(grid.size());
        grid.push_back(c);
      }
      mark_domains(cdt);
    }
    // The constraints must come out whole: no vertex beyond the outline's and the added ones.
    if (cdt.number_of_vertices() != outline_vertices + grid.size()) continue;
    std::vector<std::array<std::int32_t, 3>> faces;
    for (auto f = cdt.finite_faces_begin(); f != cdt.finite_faces_end(); ++f)
      if (f->info() % 2 == 1)
        faces.push_back({static_cast<std::int32_t>(f->vertex(0)->info()), static_cast<std::int32_t>(f->vertex(1)->info()),
                         static_cast<std::int32_t>(f->vertex(2)->info())});

    // Same outline, same area, all faces facing outward: else the face keeps its triangles.
    double new_area = 0;
    const auto pos = [&](std::int32_t v) {
      return v >= first_new ? to3(grid[static_cast<std::size_t>(v - first_new)].x, grid[static_cast<std::size_t>(v - first_new)].y) : vtx(v);
    };
    bool facing = true;
    for (const auto& f : faces) {
      const Vec3 x = cross(pos(f[1]) - pos(f[0]), pos(f[2]) - pos(f[0]));
      facing = facing && dot(x, plane_n) > 0;
      new_area += 0.5 * norm(x);
    }
    if (!facing || std::abs(new_area - face_area) > 1e-6 * face_area) continue;

    for (const auto& g : grid) s.vertices.push_back(to3(g.x, g.y));
    for (const std::size_t t : tris) drop[t] = true;
    for (const auto& f : faces) {
      added.push_back(f);
      added_solid.push_back(solid_of(seed));
    }
    ++r.faces;
    r.grid_vertices += grid.size();
    r.area_fraction += face_area;
  }
  if (r.faces == 0) {
    r.triangles_after = nt;
    if (report) *report = r;
    return;
  }

  // The new triangle list, then only the vertices it uses.
  std::vector<std::array<std::int32_t, 3>> tris;
  std::vector<std::int32_t> solid;
  for (std::size_t t = 0; t < nt; ++t)
    if (!drop[t]) {
      tris.push_back(s.triangles[t]);
      if (!s.solid.empty()) solid.push_back(s.solid[t]);
    }
  for (std::size_t i = 0; i < added.size(); ++i) {
    tris.push_back(added[i]);
    if (!s.solid.empty()) solid.push_back(added_solid[i]);
  }
  std::vector<std::int32_t> remap(s.vertices.size(), -1);
  for (const auto& t : tris)
    for (const auto v : t) remap[static_cast<std::size_t>(v)] = 0;
  std::vector<Vec3> verts;
  for (std::size_t v = 0; v < remap.size(); ++v)
    if (remap[v] == 0) {
      remap[v] = static_cast<std::int32_t>(verts.size());
      verts.push_back(s.vertices[v]);
    }
  r.removed_vertices = s.vertices.size() - verts.size();
  for (auto& t : tris)
    for (auto& v : t) v = remap[static_cast<std::size_t>(v)];
  s.vertices = std::move(verts);
  s.triangles = std::move(tris);
  if (!s.solid.empty()) s.solid = std::move(solid);
  r.triangles_after = s.triangles.size();
  r.area_fraction = total_area > 0 ? r.area_fraction / total_area : 0;
  if (report) *report = r;
}

}  // namespace hc
