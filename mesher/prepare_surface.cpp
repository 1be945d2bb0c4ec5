#include "mesher/prepare_surface.h"

#include <CGAL/AABB_face_graph_triangle_primitive.h>
#include <CGAL/AABB_traits.h>
#include <CGAL/AABB_tree.h>
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Polygon_mesh_processing/border.h>
#include <CGAL/Polygon_mesh_processing/connected_components.h>
#include <CGAL/Polygon_mesh_processing/compute_normal.h>
#include <CGAL/Polygon_mesh_processing/detect_features.h>
#include <CGAL/Polygon_mesh_processing/remesh.h>
#include <CGAL/Polygon_mesh_processing/self_intersections.h>
#include <CGAL/Polygon_mesh_processing/triangulate_hole.h>
#include <CGAL/Side_of_triangle_mesh.h>
#include <CGAL/boost/graph/Euler_operations.h>
#include <CGAL/Surface_mesh.h>

#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <memory>
#include <nlohmann/json.hpp>
#include <numbers>
#include <numeric>
#include <tuple>

#include "mesh/geometry.h"
#include "mesher/surface_distance.h"
#include "util/error.h"
#include "util/parallel_chunks.h"

namespace hc {

namespace {

using K = CGAL::Exact_predicates_inexact_constructions_kernel;
using Point = K::Point_3;
using SM = CGAL::Surface_mesh<Point>;
using VD = SM::Vertex_index;
using FD = SM::Face_index;
using HD = SM::Halfedge_index;
using ED = SM::Edge_index;
namespace PMP = CGAL::Polygon_mesh_processing;

constexpr std::size_t kExamples = 5;  // defects listed in a message
// Input edges shorter than this fraction of the target edge are collapsed before remeshing (the
// surface moves by at most that much: 0.3 H at the build size 2H, within the 0.5 H fidelity bound).
constexpr double kShortEdge = 0.15;

std::string xyz(const Vec3& p) { return fmt::format("({:.6g}, {:.6g}, {:.6g})", p.x, p.y, p.z); }

std::string vertex_text(const Surface& s, std::int32_t v) {
  return fmt::format("vertex {} {}", v, xyz(s.vertices[static_cast<std::size_t>(v)]));
}

std::string edge_text(const Surface& s, std::int32_t a, std::int32_t b) {
  return fmt::format("edge {}-{} from {} to {}", a, b, xyz(s.vertices[static_cast<std::size_t>(a)]),
                     xyz(s.vertices[static_cast<std::size_t>(b)]));
}

// ids: the input triangle id of each working triangle (-1 for triangles added by repair).
std::string triangle_text(const Surface& s, std::size_t t, const std::vector<std::int64_t>& ids) {
  const auto& tr = s.triangles[t];
  const Vec3 c = (s.vertices[static_cast<std::size_t>(tr[0])] + s.vertices[static_cast<std::size_t>(tr[1])] +
                  s.vertices[static_cast<std::size_t>(tr[2])]) / 3.0;
  const std::string id = ids[t] >= 0 ? fmt::format("triangle {}", ids[t]) : std::string("a hole-filling triangle");
  return fmt::format("{} (vertices {} {} {}, centroid {})", id, tr[0], tr[1], tr[2], xyz(c));
}

[[noreturn]] void fail(const std::string& what, std::size_t count, const std::vector<std::string>& examples,
                       const std::string& hint) {
  std::string msg = fmt::format("the surface {} ({} found", what, count);
  if (!examples.empty()) {
    msg += ": ";
    for (std::size_t i = 0; i < examples.size(); ++i) msg += (i ? "; " : "") + examples[i];
    if (count > examples.size()) msg += "; ...";
  }
  msg += ")";
  throw Error(ErrorKind::BadInput, msg, {}, hint);
}

const char* kRepairHint = "run with --repair to fix it, or fix the STL in its source";

// One directed use of an undirected edge by a triangle.
struct EdgeUse {
  std::uint64_t key;  // min * 2^32 + max
  std::uint32_t tri;
  bool forward;       // the triangle runs min -> max
};

std::vector<EdgeUse> edge_uses(const Surface& s) {
  std::vector<EdgeUse> e;
  e.reserve(s.triangles.size() * 3);
  for (std::uint32_t t = 0; t < s.triangles.size(); ++t)
    for (int k = 0; k < 3; ++k) {
      const auto a = static_cast<std::uint32_t>(s.triangles[t][static_cast<std::size_t>(k)]);
      const auto b = static_cast<std::uint32_t>(s.triangles[t][static_cast<std::size_t>((k + 1) % 3)]);
      e.push_back({(std::uint64_t{std::min(a, b)} << 32) | std::max(a, b), t, a < b});
    }
  std::sort(e.begin(), e.end(), [](const EdgeUse& x, const EdgeUse& y) { return std::tie(x.key, x.tri) < std::tie(y.key, y.tri); });
  return e;
}

std::pair<std::int32_t, std::int32_t> edge_ends(std::uint64_t key) {
  return {static_cast<std::int32_t>(key >> 32), static_cast<std::int32_t>(key & 0xffffffffu)};
}

double signed_volume(const Surface& s, const std::vector<std::size_t>& tris) {
  double v = 0;
  for (std::size_t t : tris) {
    const auto& tr = s.triangles[t];
    v += triple(s.vertices[static_cast<std::size_t>(tr[0])], s.vertices[static_cast<std::size_t>(tr[1])],
                s.vertices[static_cast<std::size_t>(tr[2])]);
  }
  return v / 6.0;
}

double surface_volume(const Surface& s) {
  std::vector<std::size_t> all(s.triangles.size());
  std::iota(all.begin(), all.end(), std::size_t{0});
  return signed_volume(s, all);
}

double surface_area(const Surface& s) {
  double a = 0;
  for (const auto& tr : s.triangles)
    a += 0.5 * norm(cross(s.vertices[static_cast<std::size_t>(tr[1])] - s.vertices[static_cast<std::size_t>(tr[0])],
                          s.vertices[static_cast<std::size_t>(tr[2])] - s.vertices[static_cast<std::size_t>(tr[0])]));
  return a;
}

void flip(std::array<std::int32_t, 3>& t) { std::swap(t[1], t[2]); }

SM to_cgal(const Surface& s) {
  SM m;
  m.reserve(static_cast<SM::size_type>(s.vertices.size()), static_cast<SM::size_type>(s.triangles.size() * 3 / 2),
            static_cast<SM::size_type>(s.triangles.size()));
  for (const auto& p : s.vertices) m.add_vertex(Point(p.x, p.y, p.z));
  for (const auto& t : s.triangles) {
    const FD f = m.add_face(VD(static_cast<SM::size_type>(t[0])), VD(static_cast<SM::size_type>(t[1])),
                            VD(static_cast<SM::size_type>(t[2])));
    if (f == SM::null_face())
      throw Error(ErrorKind::Internal, "a checked surface could not be turned into a halfedge mesh");
  }
  return m;
}

Surface from_cgal(SM m) {
  m.collect_garbage();
  Surface s;
  s.vertices.reserve(m.number_of_vertices());
  for (VD v : m.vertices()) {
    const Point& p = m.point(v);
    s.vertices.push_back({p.x(), p.y(), p.z()});
  }
  s.triangles.reserve(m.number_of_faces());
  for (FD f : m.faces()) {
    std::array<std::int32_t, 3> t{};
    int k = 0;
    for (VD v : CGAL::vertices_around_face(m.halfedge(f), m)) t[static_cast<std::size_t>(k++)] = static_cast<std::int32_t>(v.idx());
    s.triangles.push_back(t);
  }
  return s;
}

// Vertex ids and coordinates must be finite, triangles must not repeat a vertex or be flat.
void check_degenerate(const Surface& s, const std::vector<std::int64_t>& ids) {
  for (std::size_t v = 0; v < s.vertices.size(); ++v)
    if (!is_finite(s.vertices[v]))
      throw Error(ErrorKind::BadInput, fmt::format("the surface has a non-finite coordinate at vertex {}", v));
  std::vector<std::string> ex;
  std::size_t n = 0;
  for (std::size_t t = 0; t < s.triangles.size(); ++t) {
    const auto& tr = s.triangles[t];
    for (auto v : tr)
      if (v < 0 || static_cast<std::size_t>(v) >= s.vertices.size())
        throw Error(ErrorKind::BadInput, fmt::format("triangle {} refers to vertex {}, which does not exist", ids[t], v));
    const auto P = [&](int k) {
      const Vec3& p = s.vertices[static_cast<std::size_t>(tr[static_cast<std::size_t>(k)])];
      return Point(p.x, p.y, p.z);
    };
    if (tr[0] == tr[1] || tr[1] == tr[2] || tr[0] == tr[2] || CGAL::collinear(P(0), P(1), P(2))) {
      if (ex.size() < kExamples) ex.push_back(triangle_text(s, t, ids));
      ++n;
    }
  }
  if (n) fail("has degenerate (zero-area) triangles", n, ex, "remove them in the STL's source");
}

// Same vertex set twice: removed by repair (the first copy is kept), else an error.
void handle_duplicates(Surface& s, std::vector<std::int64_t>& ids, bool repair, PrepareReport& r) {
  std::vector<std::pair<std::array<std::int32_t, 3>, std::size_t>> keys(s.triangles.size());
  for (std::size_t t = 0; t < s.triangles.size(); ++t) {
    auto k = s.triangles[t];
    std::sort(k.begin(), k.end());
    keys[t] = {k, t};
  }
  std::sort(keys.begin(), keys.end());
  std::vector<char> drop(s.triangles.size(), 0);
  std::vector<std::string> ex;
  std::size_t n = 0;
  for (std::size_t i = 1; i < keys.size(); ++i)
    if (keys[i].first == keys[i - 1].first) {
      const std::size_t t = std::max(keys[i].second, keys[i - 1].second);
      if (drop[t]) continue;
      drop[t] = 1;
      ++n;
      if (ex.size() < kExamples)
        ex.push_back(fmt::format("{} repeats triangle {}", triangle_text(s, t, ids),
                                 ids[std::min(keys[i].second, keys[i - 1].second)]));
    }
  if (!n) return;
  if (!repair) fail("has duplicate triangles", n, ex, kRepairHint);
  Surface out;
  out.vertices = s.vertices;
  std::vector<std::int64_t> out_ids;
  for (std::size_t t = 0; t < s.triangles.size(); ++t)
    if (!drop[t]) {
      out.triangles.push_back(s.triangles[t]);
      out_ids.push_back(ids[t]);
    }
  s = std::move(out);
  ids = std::move(out_ids);
  r.removed_duplicates = n;
}

// Edges used by more than two triangles are never repaired; edges used twice in the same
// direction are fixed by re-orienting each component from its first triangle. Returns the
// number of open edges (used once).
std::size_t check_edges(Surface& s, const std::vector<std::int64_t>& ids, bool repair) {
  std::vector<EdgeUse> e = edge_uses(s);
  std::vector<std::string> nm_ex, inc_ex, open_ex;
  std::size_t nm = 0, inc = 0, open = 0;
  for (std::size_t i = 0; i < e.size();) {
    std::size_t j = i;
    while (j < e.size() && e[j].key == e[i].key) ++j;
    const auto [a, b] = edge_ends(e[i].key);
    if (j - i > 2) {
      ++nm;
      if (nm_ex.size() < kExamples) nm_ex.push_back(fmt::format("{} is used by {} triangles", edge_text(s, a, b), j - i));
    } else if (j - i == 2 && e[i].forward == e[i + 1].forward) {
      ++inc;
      if (inc_ex.size() < kExamples)
        inc_ex.push_back(fmt::format("{} and {} run the same way along {}", triangle_text(s, e[i].tri, ids),
                                     triangle_text(s, e[i + 1].tri, ids), edge_text(s, a, b)));
    } else if (j - i == 1) {
      ++open;
      if (open_ex.size() < kExamples) open_ex.push_back(edge_text(s, a, b));
    }
    i = j;
  }
  if (nm) fail("is not manifold: edges are shared by more than two triangles", nm, nm_ex,
               "each edge of a closed solid's surface must belong to exactly two triangles");
  if (!repair && open)
    fail("is not closed: edges belong to only one triangle", open, open_ex, kRepairHint + std::string(" (small holes)"));
  if (inc && !repair) fail("is not consistently oriented", inc, inc_ex, kRepairHint);

  if (inc) {
    // Breadth-first re-orientation across manifold edges.
    std::vector<std::vector<std::pair<std::uint32_t, std::size_t>>> nbr(s.triangles.size());  // (tri, use index)
    for (std::size_t i = 0; i + 1 < e.size(); ++i)
      if (e[i].key == e[i + 1].key && (i + 2 >= e.size() || e[i + 2].key != e[i].key) && (i == 0 || e[i - 1].key != e[i].key)) {
        nbr[e[i].tri].push_back({e[i + 1].tri, i});
        nbr[e[i + 1].tri].push_back({e[i].tri, i});
      }
    // forward flag of triangle t's use of each edge flips when t flips.
    std::vector<signed char> state(s.triangles.size(), 0);  // 0 unvisited, 1 kept, -1 flipped
    for (std::size_t seed = 0; seed < s.triangles.size(); ++seed) {
      if (state[seed]) continue;
      state[seed] = 1;
      std::vector<std::size_t> queue{seed};
      while (!queue.empty()) {
        const std::size_t t = queue.back();
        queue.pop_back();
        for (auto [u, i] : nbr[t]) {
          const bool tf = (e[i].tri == t ? e[i].forward : e[i + 1].forward) == (state[t] == 1);
          const bool uf_raw = e[i].tri == u ? e[i].forward : e[i + 1].forward;
          const signed char want = (uf_raw != tf) ? 1 : -1;  // u must run opposite to t
          if (!state[u]) {
            state[u] = want;
            queue.push_back(u);
          } else if (state[u] != want) {
            fail("is not orientable (a Moebius-like band)", 1, {triangle_text(s, u, ids)},
                 "a closed solid's surface is always orientable; fix the STL in its source");
          }
        }
      }
    }
    for (std::size_t t = 0; t < s.triangles.size(); ++t)
      if (state[t] == -1) flip(s.triangles[t]);
  }
  return open;
}

// A vertex whose triangles form more than one fan (two cones touching at a point).
void check_vertex_manifold(const Surface& s) {
  std::vector<std::vector<std::uint32_t>> vt(s.vertices.size());
  for (std::uint32_t t = 0; t < s.triangles.size(); ++t)
    for (auto v : s.triangles[t]) vt[static_cast<std::size_t>(v)].push_back(t);
  std::vector<std::string> ex;
  std::size_t n = 0;
  std::vector<std::uint32_t> parent;
  for (std::size_t v = 0; v < vt.size(); ++v) {
    const auto& ts = vt[v];
    if (ts.size() < 2) continue;
    parent.resize(ts.size());
    std::iota(parent.begin(), parent.end(), 0u);
    const auto find = [&](std::uint32_t x) {
      while (parent[x] != x) x = parent[x] = parent[parent[x]];
      return x;
    };
    // Two triangles around v are in one fan when they share a second vertex.
    for (std::size_t i = 0; i < ts.size(); ++i)
      for (std::size_t j = i + 1; j < ts.size(); ++j) {
        int shared = 0;
        for (auto a : s.triangles[ts[i]])
          for (auto b : s.triangles[ts[j]]) shared += (a == b);
        if (shared >= 2) parent[find(static_cast<std::uint32_t>(i))] = find(static_cast<std::uint32_t>(j));
      }
    std::size_t fans = 0;
    for (std::uint32_t i = 0; i < ts.size(); ++i) fans += (find(i) == i);
    if (fans > 1) {
      ++n;
      if (ex.size() < kExamples)
        ex.push_back(fmt::format("{} joins {} separate fans of triangles", vertex_text(s, static_cast<std::int32_t>(v)), fans));
    }
  }
  if (n) fail("is not manifold at vertices", n, ex, "separate the touching parts in the STL's source");
}

// Fills holes whose boundary is short; errors on the others.
void fill_holes(SM& m, double max_perimeter, PrepareReport& r) {
  std::vector<HD> borders;
  PMP::extract_boundary_cycles(m, std::back_inserter(borders));
  std::vector<std::string> big;
  for (HD h : borders) {
    double len = 0;
    std::size_t n = 0;
    for (HD x : CGAL::halfedges_around_face(h, m)) {
      len += std::sqrt(CGAL::squared_distance(m.point(m.source(x)), m.point(m.target(x))));
      ++n;
    }
    if (len > max_perimeter) {
      const Point& p = m.point(m.target(h));
      if (big.size() < kExamples)
        big.push_back(fmt::format("a hole of {} edges, {:.4g} long, through vertex {} ({:.6g}, {:.6g}, {:.6g})", n, len,
                                  m.target(h).idx(), p.x(), p.y(), p.z()));
      continue;
    }
    std::vector<FD> fs;
    std::vector<VD> vs;
    PMP::triangulate_and_refine_hole(m, h, std::back_inserter(fs), std::back_inserter(vs));
    if (fs.empty()) throw Error(ErrorKind::BadInput, "a hole of the surface could not be filled");
    ++r.filled_holes;
    r.hole_triangles += fs.size();
  }
  if (!big.empty())
    fail("is not closed: it has holes too large to fill safely", big.size(), big,
         "close the surface in its source (the repair fills only holes shorter than 10% of the bounding-box diagonal)");
}

// The connected components of a closed surface and how deeply each is nested inside the
// others (a component nested inside an odd number of others bounds a void).
struct NestedComponents {
  std::vector<std::vector<std::size_t>> tris;  // triangle ids per component
  std::vector<int> depth;
};

NestedComponents nested_components(const Surface& s) {
  SM m = to_cgal(s);
  auto fcc = m.add_property_map<FD, std::size_t>("f:cc").first;
  const std::size_t nc = PMP::connected_components(m, fcc);
  NestedComponents c;
  c.tris.resize(nc);
  for (FD f : m.faces()) c.tris[fcc[f]].push_back(f.idx());
  c.depth.assign(nc, 0);
  if (nc < 2) return c;
  for (std::size_t a = 0; a < nc; ++a) {
    Surface sa;
    sa.vertices = s.vertices;
    for (std::size_t t : c.tris[a]) sa.triangles.push_back(s.triangles[t]);
    SM ma = to_cgal(sa);
    CGAL::Side_of_triangle_mesh<SM, K> inside(ma);
    for (std::size_t b = 0; b < nc; ++b) {
      if (b == a) continue;
      const Vec3& p = s.vertices[static_cast<std::size_t>(s.triangles[c.tris[b][0]][0])];
      if (inside(Point(p.x, p.y, p.z)) == CGAL::ON_BOUNDED_SIDE) ++c.depth[b];
    }
  }
  return c;
}

// Component orientation: a component that bounds a void must face inward; all others must face
// outward.
void check_components(Surface& s, const std::vector<std::int64_t>& ids, bool repair, PrepareReport& r) {
  const NestedComponents nc = nested_components(s);
  r.components = nc.tris.size();
  std::vector<std::string> ex;
  std::size_t wrong = 0;
  for (std::size_t c = 0; c < nc.tris.size(); ++c) {
    const bool want_positive = nc.depth[c] % 2 == 0;
    if (nc.depth[c] % 2 != 0) ++r.voids;
    if ((signed_volume(s, nc.tris[c]) > 0) == want_positive) continue;
    ++wrong;
    if (ex.size() < kExamples)
      ex.push_back(fmt::format("the component with {} ({} triangles) {}", triangle_text(s, nc.tris[c][0], ids), nc.tris[c].size(),
                               want_positive ? "has its normals pointing inward" : "bounds a void but faces outward"));
    if (repair)
      for (std::size_t t : nc.tris[c]) flip(s.triangles[t]);
  }
  if (wrong && !repair) fail("is not outward oriented", wrong, ex, kRepairHint);
}

using FaceTree = CGAL::AABB_tree<CGAL::AABB_traits<K, CGAL::AABB_face_graph_triangle_primitive<SM>>>;

// One point inside each void of s (closed, oriented, voids facing inward), for TetGen's hole
// list: halfway between the void's largest triangle and the first surface the ray along that
// triangle's normal meets. Taken from the surface TetGen meshes: a point just off the input's
// triangle can lie outside the remeshed void, whose chords cut inside a curved one, and TetGen
// would then empty the solid instead (a spherical shell came out as its hollow).
std::vector<Vec3> void_seeds(const Surface& s) {
  const NestedComponents nc = nested_components(s);
  std::vector<Vec3> seeds;
  SM m;
  std::unique_ptr<FaceTree> tree;
  std::unique_ptr<CGAL::Side_of_triangle_mesh<SM, K>> side;
  for (std::size_t c = 0; c < nc.tris.size(); ++c) {
    if (nc.depth[c] % 2 == 0) continue;
    if (!tree) {
      m = to_cgal(s);
      tree = std::make_unique<FaceTree>(faces(m).first, faces(m).second, m);
      side = std::make_unique<CGAL::Side_of_triangle_mesh<SM, K>>(m);
    }
    std::size_t best = nc.tris[c][0];
    double best_a = -1;
    for (std::size_t t : nc.tris[c]) {
      const auto& tr = s.triangles[t];
      const double a = norm(cross(s.vertices[static_cast<std::size_t>(tr[1])] - s.vertices[static_cast<std::size_t>(tr[0])],
                                  s.vertices[static_cast<std::size_t>(tr[2])] - s.vertices[static_cast<std::size_t>(tr[0])]));
      if (a > best_a) best_a = a, best = t;
    }
    const auto& tr = s.triangles[best];
    const Vec3 a = s.vertices[static_cast<std::size_t>(tr[0])], b = s.vertices[static_cast<std::size_t>(tr[1])],
               d = s.vertices[static_cast<std::size_t>(tr[2])];
    const Vec3 centre = (a + b + d) / 3.0, n = triangle_normal(s, best);  // into the void
    const K::Ray_3 ray(Point(centre.x, centre.y, centre.z), K::Vector_3(n.x, n.y, n.z));
    const auto hit = tree->first_intersection(ray, [best](FD f) { return f.idx() == best; });
    const Point* q = hit ? boost::get<Point>(&hit->first) : nullptr;
    if (!q) throw Error(ErrorKind::Internal, fmt::format("no point inside the void bounded by triangle {} was found", best));
    const Vec3 seed = centre + (Vec3{q->x(), q->y(), q->z()} - centre) * 0.5;
    if ((*side)(Point(seed.x, seed.y, seed.z)) != CGAL::ON_UNBOUNDED_SIDE)
      throw Error(ErrorKind::Internal, fmt::format("the point chosen inside the void bounded by triangle {} is in the solid", best));
    seeds.push_back(seed);
  }
  return seeds;
}

void check_self_intersections(const Surface& s, const std::vector<std::int64_t>& ids) {
  const SM m = to_cgal(s);
  std::vector<std::pair<FD, FD>> pairs;
  PMP::self_intersections(m, std::back_inserter(pairs));
  if (pairs.empty()) return;
  std::vector<std::string> ex;
  for (std::size_t i = 0; i < pairs.size() && i < kExamples; ++i)
    ex.push_back(fmt::format("{} intersects {}", triangle_text(s, pairs[i].first.idx(), ids),
                             triangle_text(s, pairs[i].second.idx(), ids)));
  fail("intersects itself", pairs.size(), ex, "fix the STL in its source (self-intersections are not repaired)");
}

void edge_stats(const Surface& s, PrepareReport& r) {
  double mn = std::numeric_limits<double>::infinity(), mx = 0, sum = 0;
  std::size_t n = 0;
  for (const auto& t : s.triangles)
    for (int k = 0; k < 3; ++k) {
      const double l = norm(s.vertices[static_cast<std::size_t>(t[static_cast<std::size_t>((k + 1) % 3)])] -
                            s.vertices[static_cast<std::size_t>(t[static_cast<std::size_t>(k)])]);
      mn = std::min(mn, l), mx = std::max(mx, l), sum += l, ++n;
    }
  r.min_edge = n ? mn : 0, r.max_edge = mx, r.mean_edge = n ? sum / static_cast<double>(n) : 0;
}


// Whether a face of m lies within sqrt(r2) of q (the distance from q to its triangle).
bool face_within(const SM& m, FD f, const Point& q, double r2) {
  const HD h = m.halfedge(f);
  const Point &a = m.point(m.source(h)), &b = m.point(m.target(h)), &c = m.point(m.target(m.next(h)));
  // Most faces a traversal reaches are rejected by their plane, far cheaper than the projection.
  const K::Vector_3 n = CGAL::cross_product(b - a, c - a);
  const double s = CGAL::scalar_product(q - a, n);
  if (s * s > r2 * n.squared_length() * (1 + 1e-9)) return false;
  return CGAL::squared_distance(K().construct_projected_point_3_object()(K::Triangle_3(a, b, c), q), q) <= r2;
}

// Traversal traits for "does some face of the tree's mesh come within sqrt(r2) of the point?":
// it stops at the first such face and never opens a box farther than that. A closest-point
// query instead starts from a hint that can be far away (on long thin CAD triangles it is a
// far vertex) and opens every box nearer than the best point found so far, which made these
// tests most of the surface preparation.
class WithinDistance {
 public:
  WithinDistance(const SM& m, const Point& q, double r2) : m_(m), q_(q), r2_(r2) {}
  bool go_further() const { return found_ == FD(); }
  void intersection(const Point&, const FaceTree::Primitive& p) {
    if (found_ == FD() && face_within(m_, p.id(), q_, r2_)) found_ = p.id();
  }
  bool do_intersect(const Point&, const CGAL::AABB_node<FaceTree::AABB_traits>& node) const {
    const CGAL::Bbox_3& b = node.bbox();
    double d2 = 0;
    for (int k = 0; k < 3; ++k) {
      const double x = q_[k], d = std::max({b.min(k) - x, x - b.max(k), 0.0});
      d2 += d * d;
    }
    return d2 <= r2_ * (1 + 1e-9);  // the slack only opens a box more: never misses a face
  }
  FD found() const { return found_; }

 private:
  const SM& m_;
  Point q_;
  double r2_;
  FD found_;
};

// Whether some face of the tree's mesh m lies within sqrt(r2) of q. Neighbouring queries are
// mostly near the same face: `last` (the face found before, per caller) is tried first.
bool within(const FaceTree& tree, const SM& m, const Point& q, double r2, FD& last) {
  if (last != FD() && face_within(m, last, q, r2)) return true;
  WithinDistance w(m, q, r2);
  tree.traversal(q, w);
  if (w.found() != FD()) last = w.found();
  return w.found() != FD();
}

// Points on every triangle of m about `spacing` apart: rows parallel to the shortest edge, each
// split to the spacing, so a long thin CAD triangle costs points in proportion to its area and
// perimeter rather than to its longest edge squared.
std::vector<Point> surface_samples(const SM& m, double spacing) {
  std::vector<Point> pts;
  for (FD f : m.faces()) {
    std::array<Point, 3> c;
    int k = 0;
    for (VD v : CGAL::vertices_around_face(m.halfedge(f), m)) c[static_cast<std::size_t>(k++)] = m.point(v);
    // Apex a opposite the shortest edge bc.
    int a = 0;
    double shortest = std::numeric_limits<double>::infinity();
    for (int i = 0; i < 3; ++i) {
      const double l = CGAL::squared_distance(c[static_cast<std::size_t>((i + 1) % 3)], c[static_cast<std::size_t>((i + 2) % 3)]);
      if (l < shortest) shortest = l, a = i;
    }
    const Point& A = c[static_cast<std::size_t>(a)];
    const Point& B = c[static_cast<std::size_t>((a + 1) % 3)];
    const Point& C = c[static_cast<std::size_t>((a + 2) % 3)];
    const double side = std::sqrt(std::max(CGAL::squared_distance(A, B), CGAL::squared_distance(A, C)));
    const int rows = std::clamp(static_cast<int>(std::ceil(side / spacing)), 1, 4096);
    for (int i = 0; i <= rows; ++i) {
      const double t = static_cast<double>(i) / rows;
      const Point P = CGAL::barycenter(A, 1 - t, B, t), Q = CGAL::barycenter(A, 1 - t, C, t);
      const int n = std::clamp(static_cast<int>(std::ceil(std::sqrt(CGAL::squared_distance(P, Q)) / spacing)), 0, 4096);
      for (int j = 0; j <= n; ++j) pts.push_back(n == 0 ? P : CGAL::barycenter(P, 1 - static_cast<double>(j) / n, Q, static_cast<double>(j) / n));
    }
  }
  return pts;
}

// Collapses the input's short edges between feature vertices before remeshing. CAD tessellations
// bunch feature corners (where fillet lines meet) a few hundredths of the target apart; the
// remeshing keeps corners fixed and cannot collapse the edges between them, so their tiny triangles reach the tet mesh as
// near-flat tets (conrod_linkrod2: an output tet at scaled Jacobian 0.0004). Each collapse keeps
// the endpoint that matters more (a corner, then a feature vertex; two corners merge) where it is; a vertex carries
// the farthest distance to the points merged into it, which never exceeds max_length, so the
// surface moves by at most max_length. A collapse is refused when it breaks the link condition
// or turns a remaining triangle by more than 60 degrees or flattens it.
std::size_t collapse_short_edges(SM& m, double max_length, double feature_angle_deg) {
  const double cos_feature = std::cos(feature_angle_deg * std::numbers::pi / 180);
  const auto face_normal = [&](FD f) { return PMP::compute_face_normal(f, m); };
  std::vector<int> degree(m.num_vertices(), 0);  // sharp edges at each vertex
  for (ED e : m.edges()) {
    const HD h = m.halfedge(e);
    if (m.is_border(e)) continue;
    if (CGAL::scalar_product(face_normal(m.face(h)), face_normal(m.face(m.opposite(h)))) < cos_feature) {
      ++degree[m.source(h).idx()];
      ++degree[m.target(h).idx()];
    }
  }
  // Rank: corner 2, feature vertex 1, smooth 0.
  const auto rank = [&](VD v) { return degree[v.idx()] == 0 ? 0 : (degree[v.idx()] == 2 ? 1 : 2); };
  std::vector<double> reach(m.num_vertices(), 0.0);
  std::vector<std::pair<double, ED>> edges_by_length;
  for (ED e : m.edges()) {
    const double l = std::sqrt(CGAL::squared_distance(m.point(m.source(m.halfedge(e))), m.point(m.target(m.halfedge(e)))));
    if (l < max_length) edges_by_length.emplace_back(l, e);
  }
  std::sort(edges_by_length.begin(), edges_by_length.end());
  std::size_t collapsed = 0;
  for (const auto& [len0, e] : edges_by_length) {
    if (m.is_removed(e)) continue;
    HD h = m.halfedge(e);
    VD keep = m.target(h), gone = m.source(h);
    if (rank(gone) > rank(keep) || (rank(gone) == rank(keep) && reach[gone.idx()] > reach[keep.idx()])) {
      h = m.opposite(h);
      std::swap(keep, gone);
    }
    const Point target = m.point(keep);
    const double len = std::sqrt(CGAL::squared_distance(m.point(gone), target));
    if (rank(gone) == 0 || len + reach[gone.idx()] > max_length) continue;  // the remeshing handles the rest
    if (!CGAL::Euler::does_satisfy_link_condition(e, m)) continue;
    // The triangles around `gone` that stay (not on e) must keep their orientation and shape.
    bool ok = true;
    for (HD a : CGAL::halfedges_around_target(m.opposite(h), m)) {  // halfedges into `gone`
      const FD f = m.face(a);
      if (f == SM::null_face() || f == m.face(h) || f == m.face(m.opposite(h))) continue;
      const Point p = m.point(m.source(a)), q = m.point(m.target(m.next(a)));
      const auto n0 = CGAL::cross_product(m.point(gone) - p, q - p), n1 = CGAL::cross_product(target - p, q - p);
      const double l0 = std::sqrt(n0.squared_length()), l1 = std::sqrt(n1.squared_length());
      if (!(l1 > 1e-3 * l0) || CGAL::scalar_product(n0, n1) < 0.5 * l0 * l1) {
        ok = false;
        break;
      }
    }
    if (!ok) continue;
    const double r = std::max(reach[keep.idx()], len + reach[gone.idx()]);
    const VD v = CGAL::Euler::collapse_edge(e, m);
    m.point(v) = target;
    reach[v.idx()] = r;
    degree[v.idx()] = std::max(degree[keep.idx()], degree[v.idx()]);
    ++collapsed;
  }
  m.collect_garbage();
  return collapsed;
}

// Faces of m farther than tol from the input somewhere (either way), with their vertex
// neighbours, so a refined patch grades into its surroundings.
std::vector<FD> deviating_faces(SM& m, const SM& input, const FaceTree& input_tree, const std::vector<Point>& input_samples,
                                double tol) {
  auto mark = m.add_property_map<FD, bool>("f:deviates", false).first;
  FaceTree tree(faces(m).first, faces(m).second, m);
  tree.build();  // before the parallel queries: both trees are only read by them
  tree.accelerate_distance_queries();
  // The queries dominate the surface preparation: they run in parallel, each sample naming the
  // face it marks (or none), and the marks are set afterwards.
  const std::vector<Point> own = surface_samples(m, tol);
  const std::size_t nin = input_samples.size();
  std::vector<std::int64_t> hit(nin + own.size(), -1);
  parallel_chunks(hit.size(), 2048, [&](std::size_t, std::size_t b, std::size_t e) {
    FD last_m, last_input;
    for (std::size_t i = b; i < e; ++i) {
      if (i < nin) {
        if (!within(tree, m, input_samples[i], tol * tol, last_m))
          hit[i] = static_cast<std::int64_t>(tree.closest_point_and_primitive(input_samples[i]).second.idx());
      } else if (const Point& p = own[i - nin]; !within(input_tree, input, p, tol * tol, last_input)) {
        hit[i] = static_cast<std::int64_t>(tree.closest_point_and_primitive(p).second.idx());  // the face p lies on
      }
    }
  });
  for (const std::int64_t f : hit)
    if (f >= 0) mark[FD(static_cast<SM::size_type>(f))] = true;
  std::vector<char> near(m.number_of_vertices(), 0);
  for (FD f : m.faces())
    if (mark[f])
      for (VD v : CGAL::vertices_around_face(m.halfedge(f), m)) near[v.idx()] = 1;
  std::vector<FD> out;
  for (FD f : m.faces()) {
    bool sel = false;
    for (VD v : CGAL::vertices_around_face(m.halfedge(f), m)) sel = sel || near[v.idx()];
    if (sel) out.push_back(f);
  }
  m.remove_property_map(mark);
  return out;
}

// Unmarks the feature chains that span less than min_extent and touch no other chain (both
// ends free) or close around one or two triangles: on scanned surfaces these are noise
// (hip_bone.stl has five isolated sharp edges, femur.stl single triangles folded against all
// three neighbours). Kept, they hold the remeshing to the input's wrinkle, which becomes a
// crease of the volume mesh's boundary under elements too flat to mend. Chains that end at
// another chain are kept (a crease fading out of a corner: dropping elephant.stl's took its
// surface from 0.44 H to 0.99 H off the input), and so are longer loops (a small hole's rim:
// coupling.stl's of 5 and 6 edges). Returns the edges unmarked.
std::size_t drop_small_feature_chains(const SM& m, SM::Property_map<ED, bool>& ecm, double min_extent) {
  constexpr std::size_t kMaxWrinkleLoop = 4;
  std::size_t dropped = 0;
  std::vector<int> degree(m.num_vertices(), 0);
  for (ED e : m.edges())
    if (ecm[e]) ++degree[m.vertex(e, 0).idx()], ++degree[m.vertex(e, 1).idx()];
  const auto feature_edges_at = [&](VD v) {
    std::vector<HD> out;  // halfedges leaving v along feature edges
    for (HD h : CGAL::halfedges_around_target(m.halfedge(v), m))
      if (ecm[m.edge(h)]) out.push_back(m.opposite(h));
    return out;
  };
  // An isolated chain touches no other, so unmarking it leaves the others' degrees as they are.
  std::vector<char> seen(m.num_edges(), 0);
  for (ED e0 : m.edges()) {
    if (!ecm[e0] || seen[e0.idx()]) continue;
    // Walk both ways from e0 through vertices with two feature edges.
    std::vector<ED> chain{e0};
    seen[e0.idx()] = 1;
    CGAL::Bbox_3 box = m.point(m.vertex(e0, 0)).bbox() + m.point(m.vertex(e0, 1)).bbox();
    int free_ends = 0;
    bool closed = false;
    for (int side = 0; side < 2 && !closed; ++side) {
      HD h = side == 0 ? m.halfedge(e0) : m.opposite(m.halfedge(e0));
      for (;;) {
        const VD v = m.target(h);
        if (degree[v.idx()] != 2) {
          free_ends += degree[v.idx()] == 1;
          break;
        }
        HD next{};
        for (HD g : feature_edges_at(v))
          if (m.edge(g) != m.edge(h)) next = g;
        if (seen[m.edge(next).idx()]) {
          closed = true;
          break;
        }
        seen[m.edge(next).idx()] = 1;
        chain.push_back(m.edge(next));
        box += m.point(m.target(next)).bbox();
        h = next;
      }
    }
    const double extent = std::sqrt(CGAL::square(box.xmax() - box.xmin()) + CGAL::square(box.ymax() - box.ymin()) +
                                    CGAL::square(box.zmax() - box.zmin()));
    if ((free_ends == 2 || (closed && chain.size() <= kMaxWrinkleLoop)) && extent < min_extent) {
      for (ED e : chain) ecm[e] = false;
      dropped += chain.size();
    }
  }
  return dropped;
}

// Vertices of at most four faces on a fin: two of their faces more than 120 degrees apart (a
// thin part that the remeshing collapsed to faces folded onto each other). CGAL 5.5's
// tangential relaxation dereferences a null halfedge when it moves a vertex whose faces all
// become degenerate, which such a vertex's can (elephant.stl at --size 0.0487, a vertex of four
// faces): the refinement leaves the faces around them out of its patch. Not every fin vertex:
// that kept coupling.stl's thin walls coarse (worst hex 0.177 -> 0.019). Nor those on a feature
// edge, which the relaxation does not move (housing_t13's 45-degree wedges: worst tet 0.189 ->
// 0.139 when they were left out).
std::vector<char> fin_vertices(const SM& m, const SM::Property_map<ED, bool>& feature) {
  std::vector<K::Vector_3> normal(m.num_faces());
  for (FD f : m.faces()) normal[f.idx()] = PMP::compute_face_normal(f, m);
  std::vector<char> fin(m.num_vertices(), 0);
  std::vector<K::Vector_3> n;
  for (VD v : m.vertices()) {
    bool on_feature = false;
    for (HD h : CGAL::halfedges_around_target(m.halfedge(v), m)) on_feature = on_feature || feature[m.edge(h)];
    if (on_feature) continue;
    n.clear();
    for (FD f : CGAL::faces_around_target(m.halfedge(v), m))
      if (f != SM::null_face()) n.push_back(normal[f.idx()]);
    if (n.size() > 4) continue;
    for (std::size_t i = 0; i < n.size() && !fin[v.idx()]; ++i)
      for (std::size_t j = 0; j < i; ++j)
        if (CGAL::scalar_product(n[i], n[j]) < -0.5) fin[v.idx()] = 1;
  }
  return fin;
}

// Remeshing leaves a few caps, triangles with an angle near 180 degrees (its flips only even
// out valences, and a vertex between two near-sharp edges cannot move off the long side): each
// becomes a sliver tet, which every element the conversion cuts from it repeats (conrod_linkrod2:
// a cap of 168.5 degrees, tet 0.031 in the output). Where the cap's long edge is no feature edge
// and its two triangles turn less than kCapMaxTurnDeg, the edge is flipped when that lowers the
// pair's largest angle. Returns the number of flips.
constexpr double kCapAngleDeg = 150, kCapMaxTurnDeg = 20;

std::size_t flip_caps(SM& m, const SM::Property_map<ED, bool>& feature) {
  const auto vec = [&](VD a, VD b) { return m.point(b) - m.point(a); };
  const auto normal = [&](VD a, VD b, VD c) {
    const K::Vector_3 n = CGAL::cross_product(vec(a, b), vec(a, c));
    const double l = std::sqrt(n.squared_length());
    return l > 0 ? n / l : n;
  };
  // Largest angle of triangle (a, b, c), in degrees.
  const auto max_angle = [&](VD a, VD b, VD c) {
    double worst = 0;
    const VD t[3] = {a, b, c};
    for (int k = 0; k < 3; ++k) {
      const K::Vector_3 u = vec(t[k], t[(k + 1) % 3]), v = vec(t[k], t[(k + 2) % 3]);
      const double d = std::sqrt(u.squared_length() * v.squared_length());
      if (d > 0) worst = std::max(worst, std::acos(std::clamp(u * v / d, -1.0, 1.0)) * 180 / std::numbers::pi);
    }
    return worst;
  };
  const double cos_turn = std::cos(kCapMaxTurnDeg * std::numbers::pi / 180);
  std::size_t flips = 0;
  for (int pass = 0; pass < 3; ++pass) {
    std::size_t now = 0;
    for (FD f : m.faces()) {
      // h: the halfedge opposite the largest angle, from a to b; c the cap's apex.
      HD h = m.halfedge(f);
      double longest = -1;
      for (HD g : CGAL::halfedges_around_face(m.halfedge(f), m))
        if (const double l = vec(m.source(g), m.target(g)).squared_length(); l > longest) longest = l, h = g;
      const VD a = m.source(h), b = m.target(h), c = m.target(m.next(h));
      const double before = max_angle(a, b, c);
      if (before < kCapAngleDeg || feature[m.edge(h)] || m.is_border(m.opposite(h))) continue;
      const VD d = m.target(m.next(m.opposite(h)));
      if (d == c || m.halfedge(c, d).is_valid() || m.halfedge(d, c).is_valid()) continue;
      const K::Vector_3 n1 = normal(a, b, c), n2 = normal(b, a, d);
      if (n1 * n2 < cos_turn) continue;
      // After the flip: (a, d, c) and (d, b, c), both facing the old pair's way.
      const K::Vector_3 up = n1 + n2, m1 = normal(a, d, c), m2 = normal(d, b, c);
      if (!(m1 * up > 0 && m2 * up > 0 && m1 * m2 >= cos_turn)) continue;
      if (std::max(max_angle(a, d, c), max_angle(d, b, c)) >= std::max(before, max_angle(b, a, d))) continue;
      CGAL::Euler::flip_edge(h, m);
      ++now;
    }
    flips += now;
    if (now == 0) break;
  }
  return flips;
}

// Isotropic remeshing of a checked surface, sharp edges kept, every vertex projected back to
// the original surface after each iteration. Then, where the result is farther than
// chord_tolerance from the original (curved or thin parts, features below the angle), those
// faces are remeshed finer, halving the edge length up to refine_levels times.
SM remesh(const SM& original, double target, double feature_angle, int iterations, double chord_tolerance,
          int refine_levels, const std::function<void(double)>& progress, PrepareReport& r) {
  SM m = original;
  auto ecm = m.add_property_map<ED, bool>("e:feature", false).first;
  PMP::detect_sharp_edges(m, feature_angle, ecm);
  r.dropped_feature_edges = drop_small_feature_chains(m, ecm, target);
  // Feature degrees of what is kept: a vertex on one chain has two, a corner any other number.
  auto vdeg = m.add_property_map<VD, int>("v:feature_degree", 0).first;
  auto vcm = m.add_property_map<VD, bool>("v:corner", false).first;
  r.feature_edges = 0;
  for (ED e : m.edges())
    if (ecm[e]) ++r.feature_edges, ++vdeg[m.vertex(e, 0)], ++vdeg[m.vertex(e, 1)];
  r.corners = 0;
  for (VD v : m.vertices())
    if (vdeg[v] != 0 && vdeg[v] != 2) vcm[v] = true, ++r.corners;
  // CGAL projects onto the surface it was given: one call per iteration would project onto the
  // previous iterate and drift, so all iterations run in one call.
  PMP::isotropic_remeshing(faces(m), target, m,
                           CGAL::parameters::number_of_iterations(static_cast<unsigned>(iterations))
                               .edge_is_constrained_map(ecm)
                               .vertex_is_constrained_map(vcm)
                               .protect_constraints(false)
                               .relax_constraints(false));
  if (progress) progress(0.6);
  r.refined_faces = 0;
  r.refine_levels = 0;
  if (chord_tolerance > 0 && refine_levels > 0) {
    FaceTree input_tree(faces(original).first, faces(original).second, original);
    input_tree.build();
    input_tree.accelerate_distance_queries();
    const std::vector<Point> input_samples = surface_samples(original, chord_tolerance);
    // The refinement remeshes a patch of the current surface: its vertices are projected onto
    // the original, not onto the patch (the default would flatten what the first pass cut).
    // On thin parts and in narrow grooves the closest input point can lie on the opposite
    // sheet, which folds the surface: then the vertex goes to the closest input point within two
    // edge lengths on a triangle facing its way (search) or, should that still fold, stays put.
    double t = target;
    bool search = true;
    // Reads only (the trees, m and the settings above): the vertices' projections may run at once.
    const auto project = [&](VD v) {
      const Point& p = m.point(v);
      const auto [c, f] = input_tree.closest_point_and_primitive(p);
      const auto n = PMP::compute_vertex_normal(v, m);
      if (CGAL::scalar_product(n, PMP::compute_face_normal(f, original)) >= 0.3) return c;
      if (!search) return p;
      const double rad = 2 * t;
      std::vector<FaceTree::Primitive_id> near;
      input_tree.all_intersected_primitives(
          CGAL::Bbox_3(p.x() - rad, p.y() - rad, p.z() - rad, p.x() + rad, p.y() + rad, p.z() + rad), std::back_inserter(near));
      Point best = p;
      double best_d = rad * rad;
      for (FD g : near) {
        if (CGAL::scalar_product(n, PMP::compute_face_normal(g, original)) < 0.3) continue;
        const HD h = original.halfedge(g);
        const K::Triangle_3 tri(original.point(original.source(h)), original.point(original.target(h)),
                                original.point(original.target(original.next(h))));
        const Point q = K().construct_projected_point_3_object()(tri, p);
        if (const double d = CGAL::squared_distance(p, q); d < best_d) best_d = d, best = q;
      }
      return best;
    };
    for (int level = 1; level <= refine_levels; ++level) {
      m.collect_garbage();
      std::vector<FD> sel = deviating_faces(m, original, input_tree, input_samples, chord_tolerance);
      const std::vector<char> fin = fin_vertices(m, ecm);
      std::erase_if(sel, [&](FD f) {
        for (VD v : CGAL::vertices_around_face(m.halfedge(f), m))
          if (fin[v.idx()]) return true;
        return false;
      });
      if (sel.empty()) break;
      t *= 0.5;
      bool folded = true;
      for (const bool s : {true, false}) {
        search = s;
        SM before = m;
        PMP::isotropic_remeshing(sel, t, m,
                                 CGAL::parameters::number_of_iterations(3)
                                     .edge_is_constrained_map(ecm)
                                     .vertex_is_constrained_map(vcm)
                                     .protect_constraints(false)
                                     .relax_constraints(false)
                                     .projection_functor(project));
        if (!PMP::does_self_intersect(m)) {
          folded = false;
          break;
        }
        m = std::move(before);
        // The assignment replaced the property arrays the maps point into.
        ecm = m.property_map<ED, bool>("e:feature").first;
        vcm = m.property_map<VD, bool>("v:corner").first;
      }
      if (progress) progress(0.6 + 0.2 * level / refine_levels);
      if (folded) {  // a refined thin part folded either way: keep the level before
        r.remesh_note += fmt::format("refining to {:.4g} made the surface intersect itself, so it stopped at {:.4g}; ", t, 2 * t);
        break;
      }
      r.refined_faces += sel.size();
      r.refine_levels = level;
    }
    // Where a refined patch meets the coarser surface, CGAL splits the patch border's edges at
    // their midpoints and does not project them (nor vertices whose projection was refused):
    // those lie on chords, off the input by up to half the coarse edge's sagitta or more. They
    // go onto it now, except around the spots where that folds the surface. Only those farther
    // than half the chord tolerance move: the others are close enough and moving them would
    // change the mesh for nothing.
    m.collect_garbage();
    search = true;
    std::vector<std::pair<VD, Point>> moves;
    {
      // Each vertex alone, on every core, in vertex order per chunk.
      const std::vector<VD> verts(m.vertices().begin(), m.vertices().end());
      constexpr std::size_t kChunk = 256;
      std::vector<std::vector<std::pair<VD, Point>>> found(num_chunks(verts.size(), kChunk));
      parallel_chunks(verts.size(), kChunk, [&](std::size_t c, std::size_t lo, std::size_t hi) {
        for (std::size_t i = lo; i < hi; ++i) {
          const VD v = verts[i];
          const Point p = m.point(v);
          if (vcm[v] || CGAL::squared_distance(input_tree.closest_point(p), p) < 0.25 * chord_tolerance * chord_tolerance)
            continue;
          if (const Point q = project(v); q != p) found[c].emplace_back(v, q);
        }
      });
      for (const auto& f : found) moves.insert(moves.end(), f.begin(), f.end());
    }
    for (auto& [v, p] : moves) std::swap(m.point(v), p);  // p: where it was
    for (int round = 0; round < 4 && !moves.empty(); ++round) {
      std::vector<std::pair<FD, FD>> pairs;
      PMP::self_intersections(m, std::back_inserter(pairs));
      if (pairs.empty()) break;
      std::vector<char> undo(m.number_of_vertices(), 0);
      for (const auto& [f, g] : pairs)
        for (FD x : {f, g})
          for (VD v : CGAL::vertices_around_face(m.halfedge(x), m))
            for (VD w : CGAL::vertices_around_target(m.halfedge(v), m)) undo[w.idx()] = 1, undo[v.idx()] = 1;
      const bool last = round == 3;
      std::erase_if(moves, [&](std::pair<VD, Point>& mv) {
        if (!undo[mv.first.idx()] && !last) return false;
        m.point(mv.first) = mv.second;
        return true;
      });
    }
    r.projected_vertices = moves.size();
  }
  r.flipped_caps = flip_caps(m, ecm);
  m.collect_garbage();
  return m;
}

}  // namespace

nlohmann::json PrepareReport::to_json() const {
  return {{"input_vertices", input_vertices},
          {"input_triangles", input_triangles},
          {"removed_duplicates", removed_duplicates},
          {"flipped_triangles", flipped_triangles},
          {"filled_holes", filled_holes},
          {"hole_triangles", hole_triangles},
          {"components", components},
          {"voids", voids},
          {"feature_edges", feature_edges},
          {"dropped_feature_edges", dropped_feature_edges},
          {"corners", corners},
          {"vertices", vertices},
          {"triangles", triangles},
          {"input_volume", input_volume},
          {"volume", volume},
          {"input_area", input_area},
          {"area", area},
          {"min_edge", min_edge},
          {"mean_edge", mean_edge},
          {"max_edge", max_edge},
          {"distance_input_to_output", distance_input_to_output},
          {"distance_output_to_input", distance_output_to_input},
          {"distance_spacing", distance_spacing},
          {"remeshed", remeshed},
          {"features_kept", features_kept},
          {"refined_faces", refined_faces},
          {"collapsed_edges", collapsed_edges},
          {"refine_levels", refine_levels},
          {"projected_vertices", projected_vertices},
          {"flipped_caps", flipped_caps},
          {"remesh_note", remesh_note}};
}

Surface prepare_surface(const Surface& input, const PrepareOptions& opt, PrepareReport* report,
                        std::vector<Vec3>* void_points) {
  PrepareReport r;
  r.input_vertices = input.vertices.size();
  r.input_triangles = input.triangles.size();
  if (input.triangles.size() < 4)
    throw Error(ErrorKind::BadInput,
                fmt::format("the surface has {} triangles: a closed surface needs at least 4", input.triangles.size()));
  Surface s;
  s.vertices = input.vertices;
  s.triangles = input.triangles;
  std::vector<std::int64_t> ids(s.triangles.size());
  std::iota(ids.begin(), ids.end(), std::int64_t{0});
  const double diag = bounding_box(s.vertices).diagonal();

  check_degenerate(s, ids);
  handle_duplicates(s, ids, opt.repair, r);
  const std::size_t open = check_edges(s, ids, opt.repair);
  check_vertex_manifold(s);
  if (open) {
    SM m = to_cgal(s);
    fill_holes(m, opt.max_hole_perimeter * diag, r);
    s = from_cgal(std::move(m));  // faces keep their order; added ones come last
    ids.resize(s.triangles.size(), -1);
  }
  if (opt.progress) opt.progress(0.03);
  check_components(s, ids, opt.repair, r);
  check_self_intersections(s, ids);
  if (opt.progress) opt.progress(0.1);
  // Triangles whose winding differs from the input's (orientation repairs).
  for (std::size_t t = 0; t < s.triangles.size(); ++t) {
    if (ids[t] < 0) continue;
    const auto& a = s.triangles[t];
    const auto& b = input.triangles[static_cast<std::size_t>(ids[t])];
    const bool same = (a[0] == b[0] && a[1] == b[1]) || (a[0] == b[1] && a[1] == b[2]) || (a[0] == b[2] && a[1] == b[0]);
    r.flipped_triangles += !same;
  }
  r.input_volume = surface_volume(s);
  r.input_area = surface_area(s);
  if (!(r.input_volume > 0)) throw Error(ErrorKind::BadInput, "the surface encloses no volume");

  const double target_edge = opt.target_edge > 0 || !opt.target_edge_for ? opt.target_edge : opt.target_edge_for(s);
  Surface out = s;
  if (target_edge > 0) {
    SM original = to_cgal(s);
    r.collapsed_edges = collapse_short_edges(original, kShortEdge * target_edge, opt.feature_angle_deg);
    // Remeshing can fold thin parts onto themselves: then retry finer, else only split the
    // input's long edges (which cannot make it intersect itself).
    // Feature constraints are what folds scanned (noisy) surfaces: each size is tried with
    // them, then without (measured on femur.stl at 2H = 7.3: 2 intersecting pairs with, 0 without).
    const double t0 = target_edge;
    const std::pair<double, bool> attempts[] = {{t0, true}, {t0, false}, {0.7 * t0, true}, {0.7 * t0, false}};
    for (const auto& [target, features] : attempts) {
      SM m = remesh(original, target, features ? opt.feature_angle_deg : 180.0, opt.remesh_iterations,
                    opt.chord_tolerance * target, opt.refine_levels, opt.progress, r);
      if (PMP::does_self_intersect(m)) {
        r.remesh_note += fmt::format("remeshing at {:.4g}{} made the surface intersect itself; ", target,
                                     features ? "" : " without feature edges");
        continue;
      }
      r.features_kept = features;
      out = from_cgal(std::move(m));
      r.distance_spacing = std::max(target / 4, 1e-6 * diag);
      if (opt.measure_distance) {
        const SurfaceDistance d = hausdorff_distance(s, out, r.distance_spacing);
        r.distance_input_to_output = d.a_to_b;
        r.distance_output_to_input = d.b_to_a;
      }
      r.remeshed = true;
      break;
    }
    if (!r.remeshed) {
      SM m = original;
      PMP::split_long_edges(edges(m), target_edge, m);
      out = from_cgal(std::move(m));
      r.remesh_note += "the input's edges longer than the target were split instead";
    }
  }
  if (opt.progress) opt.progress(1.0);
  r.vertices = out.vertices.size();
  r.triangles = out.triangles.size();
  r.volume = surface_volume(out);
  r.area = surface_area(out);
  edge_stats(out, r);
  if (void_points) *void_points = void_seeds(out);
  if (report) *report = r;
  return out;
}

}  // namespace hc
