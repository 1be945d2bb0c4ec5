#include "mesher/fit_boundary.h"

#include <CGAL/AABB_segment_primitive.h>
#include <CGAL/AABB_traits.h>
#include <CGAL/AABB_tree.h>
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <numbers>
#include <vector>

#include "check/check_mesh.h"
#include "mesh/geometry.h"
#include "mesh/topology.h"
#include "mesher/improve_nodes.h"
#include "mesher/triangle_search.h"
#include "util/parallel_chunks.h"

namespace hc {

namespace {
using K = CGAL::Exact_predicates_inexact_constructions_kernel;
using Triangle = K::Triangle_3;
using Segment = K::Segment_3;
using SegTree = CGAL::AABB_tree<CGAL::AABB_traits<K, CGAL::AABB_segment_primitive<K, std::vector<Segment>::const_iterator>>>;

K::Point_3 kp(const Vec3& p) { return {p.x, p.y, p.z}; }
Vec3 vp(const K::Point_3& p) { return {p.x(), p.y(), p.z()}; }

// Edges of the input where the normals of its two triangles differ by more than the angle.
std::vector<Segment> feature_segments(const Surface& s, double angle_deg) {
  std::map<std::uint64_t, std::vector<std::size_t>> tris_of_edge;
  for (std::size_t t = 0; t < s.triangles.size(); ++t)
    for (int k = 0; k < 3; ++k)
      tris_of_edge[edge_key(s.triangles[t][static_cast<std::size_t>(k)], s.triangles[t][static_cast<std::size_t>((k + 1) % 3)])]
          .push_back(t);
  const auto normal = [&](std::size_t t) {
    const auto& tr = s.triangles[t];
    const Vec3 &a = s.vertices[static_cast<std::size_t>(tr[0])], &b = s.vertices[static_cast<std::size_t>(tr[1])],
               &c = s.vertices[static_cast<std::size_t>(tr[2])];
    return normalized(cross(b - a, c - a));
  };
  const double cos_limit = std::cos(angle_deg * std::numbers::pi / 180);
  std::vector<Segment> seg;
  for (const auto& [key, tris] : tris_of_edge) {
    if (tris.size() != 2 || dot(normal(tris[0]), normal(tris[1])) >= cos_limit) continue;
    seg.emplace_back(kp(s.vertices[key >> 32]), kp(s.vertices[key & 0xffffffffu]));
  }
  return seg;
}

}  // namespace

nlohmann::json FitReport::to_json() const {
  return {{"boundary_nodes", boundary_nodes},
          {"feature_nodes", feature_nodes},
          {"corner_nodes", corner_nodes},
          {"on_feature", on_feature},
          {"taken_back", taken_back},
          {"readvanced", readvanced},
          {"check_rounds", check_rounds},
          {"polish_moves", polish_moves},
          {"polish_undone", polish_undone},
          {"max_move", max_move},
          {"max_distance_after", max_distance_after},
          {"improve_candidates", improve_candidates},
          {"improve_moves", improve_moves},
          {"min_sj_before", min_sj_before},
          {"min_sj_fitted", min_sj_fitted},
          {"min_sj_after", min_sj_after}};
}

void fit_boundary(Mesh& m, const Surface& surface, const FitOptions& opt, FitReport* report) {
  FitReport r;
  std::vector<Triangle> tris;
  tris.reserve(surface.triangles.size());
  for (const auto& t : surface.triangles)
    tris.emplace_back(kp(surface.vertices[static_cast<std::size_t>(t[0])]), kp(surface.vertices[static_cast<std::size_t>(t[1])]),
                      kp(surface.vertices[static_cast<std::size_t>(t[2])]));
  const std::vector<Segment> segs = feature_segments(surface, opt.feature_angle_deg);
  SegTree seg_tree(segs.begin(), segs.end());
  if (!segs.empty()) seg_tree.accelerate_distance_queries();

  const std::size_t nn = m.nodes.size();
  const std::vector<Vec3> orig = m.nodes;
  const std::vector<double> q_orig = element_min_scaled_jacobians(m);
  r.min_sj_before = q_orig.empty() ? 0 : *std::min_element(q_orig.begin(), q_orig.end());

  // Boundary nodes, the boundary's sharp edges (feature degree per node) and a local length.
  const std::vector<ElementFace> bf = boundary_faces(m);
  std::vector<char> on_boundary(nn, 0);
  std::vector<std::pair<std::uint64_t, Vec3>> edge_normals;  // per boundary edge use, in face order
  edge_normals.reserve(4 * bf.size());
  std::vector<double> len(nn, 0);
  std::vector<int> nlen(nn, 0);
  for (const ElementFace& f : bf) {
    const Vec3 &a = m.nodes[static_cast<std::size_t>(f.nodes[0])], &b = m.nodes[static_cast<std::size_t>(f.nodes[1])],
               &c = m.nodes[static_cast<std::size_t>(f.nodes[2])];
    const Vec3 n = f.size == 4 ? normalized(cross(c - a, m.nodes[static_cast<std::size_t>(f.nodes[3])] - b))
                               : normalized(cross(b - a, c - a));
    for (int k = 0; k < f.size; ++k) {
      const std::int32_t u = f.nodes[static_cast<std::size_t>(k)], w = f.nodes[static_cast<std::size_t>((k + 1) % f.size)];
      on_boundary[static_cast<std::size_t>(u)] = 1;
      edge_normals.emplace_back(edge_key(u, w), n);
      const double l = norm(m.nodes[static_cast<std::size_t>(u)] - m.nodes[static_cast<std::size_t>(w)]);
      len[static_cast<std::size_t>(u)] += l, ++nlen[static_cast<std::size_t>(u)];
      len[static_cast<std::size_t>(w)] += l, ++nlen[static_cast<std::size_t>(w)];
    }
  }
  const double cos_limit = std::cos(opt.feature_angle_deg * std::numbers::pi / 180);
  std::vector<int> feature_degree(nn, 0);
  // Grouped by edge, each edge's normals still in face order.
  std::stable_sort(edge_normals.begin(), edge_normals.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
  for (std::size_t i = 0, j = 0; i < edge_normals.size(); i = j) {
    while (j < edge_normals.size() && edge_normals[j].first == edge_normals[i].first) ++j;
    const std::uint64_t key = edge_normals[i].first;
    if (j - i == 2 && dot(edge_normals[i].second, edge_normals[i + 1].second) < cos_limit) {
      ++feature_degree[key >> 32];
      ++feature_degree[key & 0xffffffffu];
    }
  }
  double mean_len = 0;
  std::size_t nb = 0;
  for (std::size_t v = 0; v < nn; ++v)
    if (nlen[v]) len[v] /= nlen[v], mean_len += len[v], ++nb;
  mean_len = nb ? mean_len / static_cast<double>(nb) : bounding_box(surface.vertices).diagonal();
  // Pieces a few boundary edges long: the nodes' queries are an edge apart (on
  // pillow_block_prt2 pieces one edge long cost more to build than they save).
  std::unique_ptr<TriangleSearch> own_search;
  if (!opt.input_search) own_search = std::make_unique<TriangleSearch>(surface, 4 * mean_len);
  const TriangleSearch& search = opt.input_search ? *opt.input_search : *own_search;

  // Where each boundary node goes. kind: 0 interior, 1 surface, 2 feature curve, 3 fixed corner.
  std::vector<char> kind(nn, 0);
  std::vector<Vec3> target = m.nodes;
  // The input triangle closest to each node's target: later searches near it start there.
  std::vector<std::int64_t> tri_hint(nn, -1);
  std::int64_t last = -1;  // that of the boundary node before
  const auto closest_surface = [&](const Vec3& p, std::int64_t& hint) {
    const TriangleSearch::Hit h = search.closest(p, hint);
    hint = h.triangle;
    return h.point;
  };
  const auto closest_feature = [&](const Vec3& p) { return vp(seg_tree.closest_point(kp(p))); };
  for (std::size_t v = 0; v < nn; ++v) {
    if (!on_boundary[v]) continue;
    ++r.boundary_nodes;
    const int deg = feature_degree[v];
    if (deg == 0) {
      kind[v] = 1;
      target[v] = closest_surface(m.nodes[v], last);
      tri_hint[v] = last;
    } else if (deg == 2) {
      ++r.feature_nodes;
      kind[v] = 1;
      target[v] = closest_surface(m.nodes[v], last);
      tri_hint[v] = last;
      if (!segs.empty()) {
        // The mesh's sharp edge follows an input feature when one is near; else it is an
        // artefact of the coarse surface and the node just goes onto the surface.
        const Vec3 c = closest_feature(m.nodes[v]);
        if (norm(c - m.nodes[v]) < 0.5 * len[v]) kind[v] = 2, target[v] = c, ++r.on_feature;
      }
    } else {
      ++r.corner_nodes;
      kind[v] = 3;
    }
    r.max_move = std::max(r.max_move, norm(target[v] - m.nodes[v]));
  }

  // Node neighbours (corner edges), for spreading the displacement into the interior.
  const auto edges = unique_edges(m);
  std::vector<std::uint32_t> nstart(nn + 1, 0);
  for (const auto& e : edges) ++nstart[static_cast<std::size_t>(e[0]) + 1], ++nstart[static_cast<std::size_t>(e[1]) + 1];
  for (std::size_t i = 0; i < nn; ++i) nstart[i + 1] += nstart[i];
  std::vector<std::int32_t> nbr(nstart.back());
  {
    std::vector<std::uint32_t> fill(nstart.begin(), nstart.end() - 1);
    for (const auto& e : edges) {
      nbr[fill[static_cast<std::size_t>(e[0])]++] = e[1];
      nbr[fill[static_cast<std::size_t>(e[1])]++] = e[0];
    }
  }
  std::vector<Vec3> disp(nn, Vec3{});
  for (std::size_t v = 0; v < nn; ++v)
    if (kind[v]) disp[v] = target[v] - m.nodes[v];
  if (opt.spread_rings > 0) {
    // Interior nodes up to spread_rings edges from the boundary, in ring order; the displacement
    // is relaxed towards the average of the neighbours' (zero beyond the last ring).
    std::vector<int> ring(nn, -1);
    std::vector<std::size_t> order;
    for (std::size_t v = 0; v < nn; ++v)
      if (on_boundary[v]) ring[v] = 0;
    std::vector<std::size_t> front;
    for (std::size_t v = 0; v < nn; ++v)
      if (ring[v] == 0) front.push_back(v);
    for (int k = 1; k <= opt.spread_rings; ++k) {
      std::vector<std::size_t> next;
      for (std::size_t v : front)
        for (auto i = nstart[v]; i < nstart[v + 1]; ++i) {
          const auto w = static_cast<std::size_t>(nbr[i]);
          if (ring[w] < 0) ring[w] = k, next.push_back(w), order.push_back(w);
        }
      front = std::move(next);
    }
    for (int it = 0; it < 2 * opt.spread_rings; ++it)
      for (std::size_t v : order) {
        Vec3 s{};
        for (auto i = nstart[v]; i < nstart[v + 1]; ++i) s += disp[static_cast<std::size_t>(nbr[i])];
        disp[v] = s / static_cast<double>(nstart[v + 1] - nstart[v]);
      }
  }
  for (std::size_t v = 0; v < nn; ++v) m.nodes[v] += disp[v];
  for (std::size_t v = 0; v < nn; ++v)
    if (kind[v] == 1 || kind[v] == 2) m.nodes[v] = target[v];  // exactly, not up to rounding
  // The elements' scaled Jacobians as the mesh stands, kept by improve_nodes; empty once nodes
  // move otherwise (then computed again where needed).
  std::vector<double> q_cur = element_min_scaled_jacobians(m);
  r.min_sj_fitted = q_cur.empty() ? 0 : *std::min_element(q_cur.begin(), q_cur.end());

  // Node moves stay local: each boundary node is projected onto the input triangles (or feature
  // edges) near its target only, which is much faster than the whole tree and cannot jump to a
  // distant sheet of a thin part.
  std::vector<std::uint32_t> lstart(nn + 1, 0);
  std::vector<std::uint32_t> local;
  {
    // Each node's list alone, on every core.
    std::vector<std::vector<std::uint32_t>> near(nn);
    parallel_chunks(nn, 2048, [&](std::size_t, std::size_t lo, std::size_t hi) {
      std::vector<std::uint32_t> hits;
      std::vector<SegTree::Primitive_id> shits;
      for (std::size_t v = lo; v < hi; ++v) {
        if (kind[v] != 1 && kind[v] != 2) continue;
        const double rad = 1.5 * len[v];
        const Vec3& t = target[v];
        const CGAL::Bbox_3 box(t.x - rad, t.y - rad, t.z - rad, t.x + rad, t.y + rad, t.z + rad);
        if (kind[v] == 1) {
          search.near(t - Vec3{rad, rad, rad}, t + Vec3{rad, rad, rad}, hits);
          for (auto h : hits)
            if (CGAL::do_intersect(box, tris[h])) near[v].push_back(h);
        } else {
          shits.clear();
          seg_tree.all_intersected_primitives(box, std::back_inserter(shits));
          for (auto h : shits) near[v].push_back(static_cast<std::uint32_t>(h - segs.cbegin()));
        }
      }
    });
    for (std::size_t v = 0; v < nn; ++v) lstart[v + 1] = lstart[v] + static_cast<std::uint32_t>(near[v].size());
    local.reserve(lstart.back());
    for (auto& l : near) local.insert(local.end(), l.begin(), l.end());
  }
  const auto project_local = [&](std::size_t v, const Vec3& p) -> Vec3 {
    if (lstart[v] == lstart[v + 1]) {
      std::int64_t h = tri_hint[v];
      return kind[v] == 2 ? closest_feature(p) : closest_surface(p, h);
    }
    const K::Point_3 x = kp(p);
    K::Point_3 best = x;
    double bd = std::numeric_limits<double>::infinity();
    for (auto i = lstart[v]; i < lstart[v + 1]; ++i) {
      const K::Point_3 c = kind[v] == 2 ? K().construct_projected_point_3_object()(segs[local[i]], x)
                                        : K().construct_projected_point_3_object()(tris[local[i]], x);
      const double d = CGAL::squared_distance(c, x);
      if (d < bd) bd = d, best = c;
    }
    return vp(best);
  };

  std::vector<char> movable(nn, 0);
  for (std::size_t v = 0; v < nn; ++v) movable[v] = kind[v] != 3;
  const NodeConstraint constrain = [&](std::size_t v, const Vec3& p) -> Vec3 {
    return kind[v] == 1 || kind[v] == 2 ? project_local(v, p) : p;
  };
  ImproveOptions io;
  io.sweeps = opt.improve_sweeps;
  io.target = opt.improve_target;
  const ImproveStats is = improve_nodes(m, movable, constrain, io, &q_cur);
  r.improve_candidates = is.candidates;
  r.improve_moves = is.moves;

  // Take moves back around elements still below their floor: halfway, again, then wholly.
  std::vector<char> taken(nn, 0);
  const auto take_back_below_floor = [&](int first_round) {
    for (int round = first_round;; ++round) {
      if (q_cur.empty()) q_cur = element_min_scaled_jacobians(m);
      const auto& q = q_cur;
      std::vector<char> bad_node(nn, 0);
      bool any = false;
      std::size_t g = 0;
      for_each_element(m, [&](ElemRef, std::span<const std::int32_t> nodes, ElemType) {
        if (q[g] < std::min(opt.floor, q_orig[g])) {
          any = true;
          for (auto n : nodes) bad_node[static_cast<std::size_t>(n)] = 1;
        }
        ++g;
      });
      if (!any) break;
      // Halve the moves four times, letting the nodes around adapt after each; then take back.
      const double t = round < 4 ? 0.5 : 0.0;
      for (std::size_t v = 0; v < nn; ++v)
        if (bad_node[v]) {
          m.nodes[v] = lerp(orig[v], m.nodes[v], t);
          if (kind[v]) taken[v] = 1;
        }
      q_cur.clear();
      if (round < 4) {
        // The nodes taken back are held; later rounds only take back, so the loop ends (at worst
        // at the unfitted positions, which meet every floor).
        ImproveOptions once = io;
        once.sweeps = 1;
        improve_nodes(m, movable, [&](std::size_t v, const Vec3& p) { return taken[v] ? m.nodes[v] : constrain(v, p); }, once,
                      &q_cur);
      }
    }
  };
  take_back_below_floor(0);
  // Taking back works on whole elements: every node of an element below its floor gave up part
  // of its move, also those that did not cause it. So each boundary node taken back tries again
  // alone, twice over: from where it stands towards the input, the whole way or 3/4, 1/2, 1/4 of
  // it, as far as every element around it stays at or above its floor without folding.
  {
    const std::size_t readvanced_before = r.readvanced;
    const auto n2e = node_to_elements(m);
    std::vector<ElemRef> refs(q_orig.size());
    for (std::size_t e = 0; e < refs.size(); ++e) refs[e] = m.ref(e);
    // Each element around the node must also stay at or above min(what it was before this
    // step, improve_target), so no type's minimum below that target gets worse.
    std::vector<double> q_now;
    const auto sj = [&](std::uint32_t e) {
      const ElemRef er = refs[e];
      return min_scaled_jacobian(m.type(er), m.element(er), m.nodes);
    };
    const auto fine_around = [&](std::size_t v) {
      for (std::size_t i = 0; i < n2e[v].size(); ++i) {
        const std::uint32_t e = n2e[v][i];
        const ElemRef er = refs[e];
        const double q = sj(e);
        if (q < std::min(opt.floor, q_orig[e]) || q < std::min(q_now[i], opt.improve_target) ||
            folds_inside(m.type(er), m.element(er), m.nodes))
          return false;
      }
      return true;
    };
    for (int pass = 0; pass < 2; ++pass)
      for (std::size_t v = 0; v < nn; ++v) {
        if (!taken[v] || (kind[v] != 1 && kind[v] != 2)) continue;
        const Vec3 here = m.nodes[v];
        const Vec3 goal = project_local(v, here);
        if (norm(goal - here) < 1e-3 * len[v]) continue;
        q_now.clear();
        for (const std::uint32_t e : n2e[v]) q_now.push_back(sj(e));
        for (const double f : {1.0, 0.75, 0.5, 0.25}) {
          // Part of the way is not on the input, but closer to it.
          m.nodes[v] = lerp(here, goal, f);
          if (fine_around(v)) {
            ++r.readvanced;
            if (f == 1.0) taken[v] = 0;  // on the input after all
            break;
          }
          m.nodes[v] = here;
        }
      }
    if (r.readvanced != readvanced_before) q_cur.clear();
  }
  // Polish: the nodes around the elements still below the target are optimised again; every
  // move raises the minimum around its node, so the mesh minimum never drops.
  const auto polish = [&] {
    ImproveOptions po;
    po.sweeps = opt.polish_sweeps;
    po.target = opt.polish_target;
    po.ascent_steps = 1;  // as good as 3 on the samples (femur better), in 3/4 of the time
    r.polish_moves =
        improve_nodes(m, movable, [&](std::size_t v, const Vec3& p) { return taken[v] ? m.nodes[v] : constrain(v, p); }, po, &q_cur)
            .moves;
  };
  CheckOptions co;
  co.max_examples = 1u << 20;
  // Mostly the fitted mesh passes the check: then it is polished and checked once. Else (or if
  // the polish broke it) the polish is undone and the check's rounds go first.
  bool settled = false;
  if (opt.polish_sweeps > 0) {
    const std::vector<Vec3> before = m.nodes;
    polish();
    settled = check_mesh(m, co).passed();
    if (!settled) {
      m.nodes = before;
      q_cur.clear();
      r.polish_moves = 0;
    }
  }
  // The check's geometric rules (a boundary node lying in another element's face where fitted
  // nodes crowd one flat input triangle): the moves of the elements named are taken back. Mixing
  // unfitted and fitted nodes can put an element below its floor again, so the floor is restored
  // after each round (by taking back only).
  for (int round = 0; round < 6 && !settled; ++round) {
    const CheckReport cr = check_mesh(m, co);
    if (cr.passed()) break;
    std::vector<std::size_t> back;
    for (const CheckIssue& is : cr.issues) {
      for (std::int64_t e : {is.element, is.other_element}) {
        if (e < 0) continue;
        const auto nodes = m.element(m.ref(static_cast<std::size_t>(e)));
        for (auto n : nodes) back.push_back(static_cast<std::size_t>(n));
      }
      if (is.node >= 0) back.push_back(static_cast<std::size_t>(is.node));
    }
    for (std::size_t v : back) {
      m.nodes[v] = orig[v];
      if (kind[v]) taken[v] = 1;
    }
    q_cur.clear();
    ++r.check_rounds;
    take_back_below_floor(4);
  }
  // Polished again now that the floor and the check hold; a polish that breaks the check is
  // undone as a whole.
  if (opt.polish_sweeps > 0 && !settled) {
    const std::vector<Vec3> before = m.nodes;
    polish();
    if (!check_mesh(m, co).passed()) {
      m.nodes = before;
      r.polish_undone = true;
      q_cur.clear();
    }
  }
  for (std::size_t v = 0; v < nn; ++v) r.taken_back += taken[v];
  {
    // Each node's distance alone, on every core; the largest of the chunks' largest.
    constexpr std::size_t kChunk = 4096;
    std::vector<double> far(num_chunks(nn, kChunk), 0.0);
    parallel_chunks(nn, kChunk, [&](std::size_t c, std::size_t lo, std::size_t hi) {
      for (std::size_t v = lo; v < hi; ++v)
        if (kind[v]) far[c] = std::max(far[c], norm(search.closest(m.nodes[v], tri_hint[v]).point - m.nodes[v]));
    });
    for (const double f : far) r.max_distance_after = std::max(r.max_distance_after, f);
  }
  if (q_cur.empty()) q_cur = element_min_scaled_jacobians(m);
  r.min_sj_after = q_cur.empty() ? 0 : *std::min_element(q_cur.begin(), q_cur.end());
  if (report) *report = r;
}

}  // namespace hc
