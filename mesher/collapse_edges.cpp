#include "mesher/collapse_edges.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <memory>
#include <numbers>
#include <span>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "mesh/boundary_patches.h"
#include "mesh/element_tables.h"
#include "mesh/geometry.h"
#include "mesh/surface_projector.h"
#include "mesher/improve_nodes.h"
#include "mesher/triangle_search.h"
#include "util/error.h"

namespace hc {

nlohmann::json CollapseReport::to_json() const {
  return {{"candidates", candidates},
          {"collapses", collapses},
          {"boundary_collapses", boundary_collapses},
          {"elements_removed", elements_removed},
          {"prisms_hexes_changed", prisms_hexes_changed},
          {"min_tet_sj_before", min_tet_before},
          {"min_tet_sj_after", min_tet_after}};
}

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
// A boundary face turned by more than this (cosine of 30 degrees) folds the boundary.
constexpr double kMinFaceTurnCosine = 0.866;

struct Elem {
  ElemType type = ElemType::Tet4;
  std::uint8_t n = 0;
  std::array<std::int32_t, 8> v{};
  std::int32_t region = -1;
  std::uint32_t block = 0;
  bool alive = true;
  double q = 0;
  std::span<const std::int32_t> nodes() const { return {v.data(), n}; }
  bool has(std::int32_t x) const { return std::find(v.begin(), v.begin() + n, x) != v.begin() + n; }
};

// One face of one element around the node being removed, before and after the contraction.
struct StarFace {
  std::array<std::int32_t, 4> key{};    // sorted node ids after the contraction, -1 padded
  std::array<std::int32_t, 4> nodes{};  // winding of the element, before the contraction
  std::uint8_t size = 0;
  std::int32_t elem = -1;
  bool from_removed = false;  // held the removed node
};

std::array<std::int32_t, 4> sorted_face(std::array<std::int32_t, 4> f, int size) {
  if (size == 3) f[3] = std::numeric_limits<std::int32_t>::max();
  std::sort(f.begin(), f.end());
  if (size == 3) f[3] = -1;
  return f;
}

// A face of the star as the mesh's own face type, for boundary_patches.h's measures.
ElementFace as_face(const std::array<std::int32_t, 4>& f, int size) {
  ElementFace e;
  e.size = static_cast<std::uint8_t>(size);
  e.nodes = f;
  return e;
}

double distance_to_face(const Vec3& p, const std::array<std::int32_t, 4>& f, int size, const std::vector<Vec3>& x) {
  const auto q = [&](int i) { return x[static_cast<std::size_t>(f[static_cast<std::size_t>(i)])]; };
  double d = norm(closest_point_on_triangle(p, q(0), q(1), q(2)) - p);
  if (size == 4) d = std::min(d, norm(closest_point_on_triangle(p, q(0), q(2), q(3)) - p));
  return d;
}

// The farthest of a face's centre and edge midpoints from the input.
double face_deviation(const std::array<std::int32_t, 4>& f, int size, const std::vector<Vec3>& x, const TriangleSearch& input) {
  const auto q = [&](int i) { return x[static_cast<std::size_t>(f[static_cast<std::size_t>(i % size)])]; };
  const Vec3 c = face_centroid(as_face(f, size), x);
  double d = norm(input.closest(c).point - c);
  for (int i = 0; i < size; ++i) {
    const Vec3 mid = (q(i) + q(i + 1)) * 0.5;
    d = std::max(d, norm(input.closest(mid).point - mid));
  }
  return d;
}

// What merging one node into another would give.
struct Trial {
  double gain = -kInf;     // the raise of the worst scaled Jacobian of the changed elements
  bool boundary = false;   // the removed node is on the boundary
};

class Collapser {
 public:
  Collapser(const Mesh& m, const CollapseOptions& opt) : x_(m.nodes), opt_(opt) {
    star_.resize(x_.size());
    type_floor_.fill(kInf);
    const std::vector<double> q = element_min_scaled_jacobians(m);
    el.reserve(q.size());
    for (std::uint32_t b = 0; b < m.blocks.size(); ++b) {
      const ElementBlock& blk = m.blocks[b];
      if (blk.type == ElemType::Pyramid5 || is_quadratic(blk.type))
        throw Error(ErrorKind::Internal, "collapse edges: linear tets, prisms and hexes only");
      for (std::size_t i = 0; i < blk.size(); ++i) {
        Elem e;
        e.type = blk.type;
        e.n = static_cast<std::uint8_t>(corners_per_element(blk.type));
        const auto nodes = blk.element(i);
        std::copy(nodes.begin(), nodes.end(), e.v.begin());
        e.region = blk.region.empty() ? -1 : blk.region[i];
        e.block = b;
        e.q = q[el.size()];
        auto& fl = type_floor_[static_cast<std::size_t>(e.type)];
        fl = std::min(fl, e.q);
        for (const std::int32_t v : e.nodes()) star_[static_cast<std::size_t>(v)].push_back(static_cast<std::int32_t>(el.size()));
        el.push_back(e);
      }
    }
    removed_node.assign(x_.size(), 0);
    cos_sharp_ = std::cos(opt.feature_angle_deg * std::numbers::pi / 180);
  }

  std::vector<Elem> el;
  std::vector<char> removed_node;
  std::size_t collapses = 0, boundary_collapses = 0, elements_removed = 0, prisms_hexes_changed = 0;

  std::size_t pass() {
    const bool first = touched_.empty();
    std::vector<char> touched = std::move(touched_);
    touched_.assign(x_.size(), 0);
    std::vector<std::int32_t> order;
    for (std::size_t i = 0; i < el.size(); ++i) {
      const Elem& e = el[i];
      if (!e.alive || e.type != ElemType::Tet4 || e.q >= opt_.target) continue;
      if (first || std::any_of(e.v.begin(), e.v.begin() + 4, [&](std::int32_t v) { return touched[static_cast<std::size_t>(v)]; }))
        order.push_back(static_cast<std::int32_t>(i));
    }
    std::stable_sort(order.begin(), order.end(), [&](std::int32_t a, std::int32_t b) { return el[a].q < el[b].q; });
    std::size_t done = 0;
    for (const std::int32_t t : order) {
      if (!el[t].alive || el[t].q >= opt_.target) continue;
      Trial best;
      best.gain = opt_.min_gain;
      std::int32_t best_a = -1, best_b = -1;
      const Elem tet = el[t];
      for (const auto& ed : tables::kTetEdges) {
        const std::int32_t u = tet.v[ed[0]], w = tet.v[ed[1]];
        for (const auto& [a, b] : {std::pair{u, w}, std::pair{w, u}}) {
          const Trial tr = trial(a, b, best.gain);
          if (tr.gain > best.gain) best = tr, best_a = a, best_b = b;
        }
      }
      if (best_a < 0) continue;
      apply(best_a, best_b, best.boundary);
      ++done;
    }
    return done;
  }

 private:
  // Node a merged into node b; the gain is -inf when the contraction is not allowed or raises
  // the worst scaled Jacobian of the changed elements by no more than `needed`.
  Trial trial(std::int32_t a, std::int32_t b, double needed) const {
    const auto& sa = star_[static_cast<std::size_t>(a)];
    std::vector<std::int32_t> ring, rest;
    double old_min = kInf;
    const std::int32_t region = el[sa.front()].region;
    for (const std::int32_t e : sa) {
      const Elem& E = el[e];
      if (E.region != region) return {};  // a sits on a region interface: it stays
      old_min = std::min(old_min, E.q);
      if (!E.has(b)) rest.push_back(e);
      else if (E.type == ElemType::Tet4) ring.push_back(e);
      else return {};
    }
    if (ring.empty()) return {};

    // The new elements: cheapest test first.
    const Vec3 xa = x_[static_cast<std::size_t>(a)];
    double new_min = kInf;
    for (const std::int32_t e : rest) {
      Elem E = el[e];
      std::replace(E.v.begin(), E.v.begin() + E.n, a, b);
      const double qn = min_scaled_jacobian(E.type, E.nodes(), x_);
      if (qn <= old_min + needed || qn <= 0) return {};
      if (qn < std::min(el[e].q, type_floor_[static_cast<std::size_t>(E.type)])) return {};
      if (E.type != ElemType::Tet4 && folds_inside(E.type, E.nodes(), x_)) return {};
      new_min = std::min(new_min, qn);
    }
    if (rest.empty()) return {};

    // Faces around a (before) and around b (after), to find the boundary at a and what merges.
    std::vector<StarFace> faces;
    const auto collect = [&](std::int32_t e, std::int32_t holds, bool from_removed) {
      const Elem& E = el[e];
      for (const LocalFace& lf : element_table(E.type).faces) {
        StarFace f;
        f.size = lf.size;
        f.elem = e;
        f.from_removed = from_removed;
        bool held = false;
        for (int i = 0; i < lf.size; ++i) {
          f.nodes[static_cast<std::size_t>(i)] = E.v[lf.v[static_cast<std::size_t>(i)]];
          held = held || f.nodes[static_cast<std::size_t>(i)] == holds;
        }
        if (!held) continue;
        auto k = f.nodes;
        if (from_removed) std::replace(k.begin(), k.begin() + f.size, a, b);
        f.key = sorted_face(k, f.size);
        faces.push_back(f);
      }
    };
    // Boundary faces at a: the faces holding a that only one element of a's star has.
    for (const std::int32_t e : sa) collect(e, a, true);
    std::vector<StarFace> at_a = faces;
    faces.clear();
    // Grouped by key: a -> b maps the faces holding a one to one, so equal keys are equal faces.
    std::sort(at_a.begin(), at_a.end(), [](const StarFace& p, const StarFace& q) { return p.key < q.key; });
    std::vector<StarFace> bnd;
    for (std::size_t i = 0; i < at_a.size();) {
      std::size_t j = i + 1;
      while (j < at_a.size() && at_a[j].key == at_a[i].key) ++j;
      if (j - i > 2) return {};
      if (j - i == 1) bnd.push_back(at_a[i]);
      i = j;
    }
    if (!bnd.empty()) {
      if (opt_.max_boundary_move <= 0) return {};
      // The boundary edges at a: each must have two boundary faces; sharp ones make a a feature
      // node (two of them) or a corner (any other number).
      std::vector<std::pair<std::int32_t, Vec3>> edge_faces;  // neighbour, face normal
      for (const StarFace& f : bnd) {
        const int i = static_cast<int>(std::find(f.nodes.begin(), f.nodes.begin() + f.size, a) - f.nodes.begin());
        const Vec3 n = normalized(face_normal(as_face(f.nodes, f.size), x_));
        edge_faces.push_back({f.nodes[static_cast<std::size_t>((i + 1) % f.size)], n});
        edge_faces.push_back({f.nodes[static_cast<std::size_t>((i + f.size - 1) % f.size)], n});
      }
      std::sort(edge_faces.begin(), edge_faces.end(), [](const auto& p, const auto& q) { return p.first < q.first; });
      int sharp = 0;
      bool b_on_boundary = false, b_sharp = false;
      for (std::size_t i = 0; i < edge_faces.size(); i += 2) {
        if (i + 1 >= edge_faces.size() || edge_faces[i + 1].first != edge_faces[i].first ||
            (i + 2 < edge_faces.size() && edge_faces[i + 2].first == edge_faces[i].first))
          return {};  // a non-manifold boundary at a
        const bool is_sharp = dot(edge_faces[i].second, edge_faces[i + 1].second) < cos_sharp_;
        sharp += is_sharp;
        if (edge_faces[i].first == b) b_on_boundary = true, b_sharp = is_sharp;
      }
      if (!b_on_boundary) return {};         // a boundary node leaves only along the boundary
      if (sharp != 0 && (sharp != 2 || !b_sharp)) return {};  // corners stay; features slide along
    }

    // The link condition on edges: a node joined to both a and b must be joined to them through
    // a tet of the ring, or the contraction would merge two edges that bound nothing.
    const auto neighbours = [&](std::int32_t v) {
      std::vector<std::int32_t> out;
      for (const std::int32_t e : star_[static_cast<std::size_t>(v)]) {
        const Elem& E = el[e];
        for (const auto& ed : element_table(E.type).edges) {
          const std::int32_t p = E.v[ed[0]], q = E.v[ed[1]];
          if (p == v) out.push_back(q);
          else if (q == v) out.push_back(p);
        }
      }
      std::sort(out.begin(), out.end());
      out.erase(std::unique(out.begin(), out.end()), out.end());
      return out;
    };
    const auto na = neighbours(a), nb = neighbours(b);
    std::vector<std::int32_t> common;
    std::set_intersection(na.begin(), na.end(), nb.begin(), nb.end(), std::back_inserter(common));
    for (const std::int32_t c : common) {
      if (!std::any_of(ring.begin(), ring.end(), [&](std::int32_t e) { return el[e].has(c); })) return {};
    }

    // Faces holding b afterwards: at most two elements on each, two old faces merging only where
    // a tet of the ring stood between them, and no quad merging with anything new.
    for (const std::int32_t e : rest) collect(e, a, true);
    for (const std::int32_t e : star_[static_cast<std::size_t>(b)])
      if (!el[e].has(a)) collect(e, b, false);
    std::sort(faces.begin(), faces.end(), [](const StarFace& p, const StarFace& q) { return p.key < q.key; });
    double boundary_distance = kInf;
    for (std::size_t i = 0; i < faces.size();) {
      std::size_t j = i + 1;
      while (j < faces.size() && faces[j].key == faces[i].key) ++j;
      if (j - i > 2) return {};
      if (j - i == 2 && faces[i].from_removed != faces[i + 1].from_removed) {
        const StarFace& fa = faces[i].from_removed ? faces[i] : faces[i + 1];
        if (fa.size != 3) return {};
        const bool between = std::any_of(ring.begin(), ring.end(), [&](std::int32_t e) {
          return el[e].has(fa.nodes[0]) && el[e].has(fa.nodes[1]) && el[e].has(fa.nodes[2]);
        });
        if (!between) return {};
      }
      if (j - i == 1 && !bnd.empty()) {
        const StarFace& f = faces[i];
        auto now = f.nodes;
        std::replace(now.begin(), now.begin() + f.size, a, b);
        boundary_distance = std::min(boundary_distance, distance_to_face(xa, now, f.size, x_));
        // A boundary face of a that stays must not turn over.
        const bool was_boundary = f.from_removed && std::any_of(bnd.begin(), bnd.end(), [&](const StarFace& g) {
          return g.elem == f.elem && sorted_face(g.nodes, g.size) == sorted_face(f.nodes, f.size);
        });
        if (was_boundary) {
          const Vec3 n0 = normalized(face_normal(as_face(f.nodes, f.size), x_)), n1 = normalized(face_normal(as_face(now, f.size), x_));
          if (dot(n0, n1) < kMinFaceTurnCosine) return {};
        }
      }
      i = j;
    }
    if (!bnd.empty() && !(boundary_distance <= opt_.max_boundary_move)) return {};
    if (!bnd.empty() && opt_.input) {
      // Built when first needed (most meshes have no boundary contraction that gets this far);
      // pieces about 4 H long, as the fit's.
      if (!opt_.input_search && !input_) input_ = std::make_unique<TriangleSearch>(*opt_.input, 40 * opt_.max_boundary_move);
      const TriangleSearch& input = opt_.input_search ? *opt_.input_search : *input_;
      double after = 0;
      for (std::size_t i = 0; i < faces.size();) {
        std::size_t j = i + 1;
        while (j < faces.size() && faces[j].key == faces[i].key) ++j;
        if (j - i == 1 && faces[i].from_removed) {
          auto now = faces[i].nodes;
          std::replace(now.begin(), now.begin() + faces[i].size, a, b);
          after = std::max(after, face_deviation(now, faces[i].size, x_, input));
        }
        i = j;
      }
      if (after > opt_.max_boundary_move) return {};
    }
    return {new_min - old_min, !bnd.empty()};
  }

  void apply(std::int32_t a, std::int32_t b, bool on_boundary) {
    auto& sa = star_[static_cast<std::size_t>(a)];
    for (const std::int32_t e : std::vector<std::int32_t>(sa)) {
      Elem& E = el[e];
      if (E.has(b)) {
        E.alive = false;
        ++elements_removed;
        for (const std::int32_t v : E.nodes()) {
          auto& s = star_[static_cast<std::size_t>(v)];
          s.erase(std::remove(s.begin(), s.end(), e), s.end());
        }
      } else {
        std::replace(E.v.begin(), E.v.begin() + E.n, a, b);
        E.q = min_scaled_jacobian(E.type, E.nodes(), x_);
        prisms_hexes_changed += E.type != ElemType::Tet4;
        star_[static_cast<std::size_t>(b)].push_back(e);
        for (const std::int32_t v : E.nodes()) touched_[static_cast<std::size_t>(v)] = 1;
      }
    }
    sa.clear();
    removed_node[static_cast<std::size_t>(a)] = 1;
    ++collapses;
    boundary_collapses += on_boundary;
  }

  const std::vector<Vec3>& x_;
  const CollapseOptions& opt_;
  mutable std::unique_ptr<TriangleSearch> input_;  // over opt_.input, when not given
  std::vector<std::vector<std::int32_t>> star_;
  std::array<double, kNumElemTypes> type_floor_{};
  std::vector<char> touched_;
  double cos_sharp_ = 0.5;
};

}  // namespace

void collapse_edges(Mesh& m, const CollapseOptions& opt, CollapseReport* report, std::vector<double>* q) {
  CollapseReport rep;
  Collapser c(m, opt);
  for (const Elem& e : c.el)
    if (e.type == ElemType::Tet4) {
      rep.min_tet_before = std::min(rep.min_tet_before, e.q);
      rep.candidates += e.q < opt.target;
    }
  for (int p = 0; p < opt.passes; ++p)
    if (c.pass() == 0) break;
  rep.collapses = c.collapses;
  rep.boundary_collapses = c.boundary_collapses;
  rep.elements_removed = c.elements_removed;
  rep.prisms_hexes_changed = c.prisms_hexes_changed;

  std::vector<std::int32_t> new_id(m.nodes.size(), -1);
  std::vector<Vec3> nodes;
  for (std::size_t v = 0; v < m.nodes.size(); ++v)
    if (!c.removed_node[v]) {
      new_id[v] = static_cast<std::int32_t>(nodes.size());
      nodes.push_back(m.nodes[v]);
    }
  if (q) q->clear();
  std::vector<ElementBlock> blocks(m.blocks.size());
  for (std::size_t b = 0; b < m.blocks.size(); ++b) blocks[b].type = m.blocks[b].type;
  for (Elem& e : c.el) {
    if (!e.alive) continue;
    if (e.type == ElemType::Tet4) rep.min_tet_after = std::min(rep.min_tet_after, e.q);
    for (int i = 0; i < e.n; ++i) e.v[static_cast<std::size_t>(i)] = new_id[static_cast<std::size_t>(e.v[static_cast<std::size_t>(i)])];
    const bool regions = !m.blocks[e.block].region.empty();
    blocks[e.block].add(e.nodes(), regions ? e.region : -1);
  }
  // Global ids run block after block, each block in its elements' order: as c.el, by block.
  if (q)
    for (std::uint32_t b = 0; b < blocks.size(); ++b)
      for (const Elem& e : c.el)
        if (e.alive && e.block == b) q->push_back(e.q);
  m.nodes = std::move(nodes);
  m.blocks = std::move(blocks);
  if (report) *report = rep;
}

}  // namespace hc
