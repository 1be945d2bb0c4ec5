#include "mesher/flip_tets.h"

#include <algorithm>
#include <array>
#include <cstdint>
#include <cmath>
#include <limits>
#include <numbers>
#include <span>
#include <utility>
#include <vector>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "mesh/boundary_patches.h"
#include "mesh/element_tables.h"
#include "mesh/geometry.h"
#include "mesh/topology.h"
#include "mesher/collapse_edges.h"
#include "mesher/flat_hash.h"
#include "mesher/improve_nodes.h"
#include "mesher/optimise_patches.h"
#include "mesher/peel_slivers.h"
#include "mesher/split_edges.h"
#include "mesher/triangle_search.h"
#include "util/error.h"

namespace hc {

nlohmann::json FlipReport::to_json() const {
  return {{"candidates", candidates},   {"flips23", flips23},       {"edge_removals", edge_removals},
          {"boundary_edge_removals", boundary_edge_removals},
          {"collapses", collapses},     {"boundary_collapses", boundary_collapses},
          {"prisms_hexes_changed", prisms_hexes_changed},
          {"joint_patches", joint_patches}, {"joint_improved", joint_improved}, {"boundary_slides", boundary_slides},
          {"splits", splits}, {"boundary_splits", boundary_splits}, {"peeled", peeled},
          {"tets_before", tets_before}, {"tets_after", tets_after}, {"min_sj_before", min_before},
          {"min_sj_after", min_after}, {"rounds", rounds}};
}

namespace {

using Tet = std::array<std::int32_t, 4>;
constexpr double kInf = std::numeric_limits<double>::infinity();

// A face by its sorted node ids.
NodeKey<3> face_key3(std::int32_t a, std::int32_t b, std::int32_t c) {
  const std::array<std::int32_t, 3> f{a, b, c};
  return sorted_key<3>(f.begin());
}

// The face of a tet opposite its local node k (any winding: only its key is used).
std::array<std::int32_t, 3> face_opposite(const Tet& t, int k) {
  std::array<std::int32_t, 3> f{};
  for (int i = 0, j = 0; i < 4; ++i)
    if (i != k) f[static_cast<std::size_t>(j++)] = t[static_cast<std::size_t>(i)];
  return f;
}

// The tets of one block with the faces they share; tets are replaced, never moved, so ids stay.
class TetFlipper {
 public:
  // tets: about how many tets there will be (each face is shared by about two). others: the
  // mesh's other blocks, for boundary edge removal (done when opt.input_search is given).
  TetFlipper(const std::vector<Vec3>& xyz, const FlipOptions& opt, std::size_t tets, std::vector<const ElementBlock*> others)
      : xyz_(xyz), opt_(opt), faces_(2 * tets + 16), others_(std::move(others)),
        boundary_(opt.input_search && opt.boundary_max_turn_deg > 0) {}
  TetFlipper(const TetFlipper&) = delete;

  std::vector<Tet> tets;
  std::vector<std::int32_t> region;
  std::vector<char> alive;
  std::vector<double> q;
  std::size_t flips23 = 0, edge_removals = 0, boundary_edge_removals = 0;

  double quality(const Tet& t) const { return min_scaled_jacobian(ElemType::Tet4, std::span<const std::int32_t>(t), xyz_); }

  void add(const Tet& t, std::int32_t reg) {
    const auto id = static_cast<std::int32_t>(tets.size());
    tets.push_back(t);
    region.push_back(reg);
    alive.push_back(1);
    q.push_back(quality(t));
    for (int k = 0; k < 4; ++k) {
      const auto f = face_opposite(t, k);
      bool inserted = false;
      const std::int32_t at = faces_.get(face_key3(f[0], f[1], f[2]), static_cast<std::int32_t>(slots_.size()), &inserted);
      if (inserted) slots_.push_back({-1, -1});
      auto& slots = slots_[static_cast<std::size_t>(at)];
      if (slots[0] < 0) slots[0] = id;
      else if (slots[1] < 0) slots[1] = id;
      else
        throw Error(ErrorKind::Internal,
                    fmt::format("flip tets: the face ({}, {}, {}) is used by more than two tets", f[0], f[1], f[2]), {},
                    "the mesh must be conformal and manifold; run hexconform check on it");
    }
  }

  // Applies one pass over the tets below the target, worst first; returns the flips made. After
  // the first pass only tets with a node that a flip of the pass before touched are tried: the
  // others were tried already, with the same neighbours. progress(i, n): i of n tets tried.
  std::size_t pass(const std::function<void(std::size_t, std::size_t)>& progress = {}) {
    const bool first = touched_.empty();
    std::vector<char> touched = std::move(touched_);
    touched_.assign(xyz_.size(), 0);
    std::vector<std::int32_t> order;
    for (std::size_t i = 0; i < tets.size(); ++i) {
      if (!alive[i] || q[i] >= opt_.target) continue;
      if (first || std::any_of(tets[i].begin(), tets[i].end(), [&](std::int32_t v) { return touched[static_cast<std::size_t>(v)]; }))
        order.push_back(static_cast<std::int32_t>(i));
    }
    std::stable_sort(order.begin(), order.end(), [&](std::int32_t a, std::int32_t b) { return q[a] < q[b]; });
    std::size_t done = 0;
    for (std::size_t i = 0; i < order.size(); ++i) {
      if (alive[order[i]] && improve(order[i])) ++done;
      if (progress && i % 1024 == 0) progress(i, order.size());
    }
    return done;
  }

 private:
  // The other tet on the face, or -1 (a boundary face or one shared with another element).
  std::int32_t across(std::int32_t a, std::int32_t b, std::int32_t c, std::int32_t from) const {
    const std::int32_t* at = faces_.find(face_key3(a, b, c));
    if (!at) return -1;
    const auto& s = slots_[static_cast<std::size_t>(*at)];
    return s[0] == from ? s[1] : (s[1] == from ? s[0] : -1);
  }

  void remove(std::int32_t id) {
    alive[id] = 0;
    const Tet& t = tets[id];
    for (int k = 0; k < 4; ++k) {
      const auto f = face_opposite(t, k);
      auto& s = slots_[static_cast<std::size_t>(*faces_.find(face_key3(f[0], f[1], f[2])))];
      if (s[0] == id) s[0] = s[1];
      s[1] = -1;  // a face with no tet left keeps its (empty) slots
    }
  }

  // What boundary edge removal asks of the elements around a node, indexed when one first gets
  // that far: the other blocks' elements and this block's tets at each node (tets made since
  // are scanned). A node-to-element index: hashing every element's edges cost a third of the
  // stage on pillow_block_prt2.
  void index() {
    if (indexed_) return;
    indexed_ = true;
    const std::size_t nn = xyz_.size();
    other_start_.assign(nn + 1, 0);
    tet_start_.assign(nn + 1, 0);
    const auto count = [&](std::span<const std::int32_t> nodes, std::vector<std::uint32_t>& start) {
      for (const std::int32_t v : nodes) ++start[static_cast<std::size_t>(v) + 1];
    };
    for (const ElementBlock* o : others_)
      for (std::size_t i = 0; i < o->size(); ++i) count(o->element(i), other_start_);
    indexed_tets_ = tets.size();
    for (std::size_t i = 0; i < indexed_tets_; ++i)
      if (alive[i]) count(tets[i], tet_start_);
    for (std::size_t v = 0; v < nn; ++v) other_start_[v + 1] += other_start_[v], tet_start_[v + 1] += tet_start_[v];
    other_at_.resize(other_start_.back());
    tet_at_.resize(tet_start_.back());
    std::vector<std::uint32_t> fill(other_start_.begin(), other_start_.end() - 1);
    for (std::uint32_t b = 0; b < others_.size(); ++b)
      for (std::size_t i = 0; i < others_[b]->size(); ++i)
        for (const std::int32_t v : others_[b]->element(i)) other_at_[fill[static_cast<std::size_t>(v)]++] = {b, static_cast<std::uint32_t>(i)};
    fill.assign(tet_start_.begin(), tet_start_.end() - 1);
    for (std::size_t i = 0; i < indexed_tets_; ++i)
      if (alive[i])
        for (const std::int32_t v : tets[i]) tet_at_[fill[static_cast<std::size_t>(v)]++] = static_cast<std::int32_t>(i);
  }
  // Whether an element of another block has the triangle (a, b, c) as a face.
  bool held(std::int32_t a, std::int32_t b, std::int32_t c) const {
    const NodeKey<3> k = face_key3(a, b, c);
    for (auto i = other_start_[static_cast<std::size_t>(a)]; i < other_start_[static_cast<std::size_t>(a) + 1]; ++i) {
      const ElementBlock& o = *others_[other_at_[i].first];
      const auto e = o.element(other_at_[i].second);
      for (const LocalFace& f : element_table(o.type).faces)
        if (f.size == 3 && face_key3(e[f.v[0]], e[f.v[1]], e[f.v[2]]) == k) return true;
    }
    return false;
  }
  // Whether (a, b) is an edge of any element.
  bool is_edge(std::int32_t a, std::int32_t b) const {
    const auto ua = static_cast<std::size_t>(a);
    for (auto i = other_start_[ua]; i < other_start_[ua + 1]; ++i) {
      const ElementBlock& o = *others_[other_at_[i].first];
      const auto e = o.element(other_at_[i].second);
      for (const auto& ed : element_table(o.type).edges)
        if ((e[ed[0]] == a && e[ed[1]] == b) || (e[ed[0]] == b && e[ed[1]] == a)) return true;
    }
    const auto has = [&](std::int32_t t) {  // any two nodes of a tet are an edge of it
      return alive[t] && std::find(tets[t].begin(), tets[t].end(), a) != tets[t].end() &&
             std::find(tets[t].begin(), tets[t].end(), b) != tets[t].end();
    };
    for (auto i = tet_start_[ua]; i < tet_start_[ua + 1]; ++i)
      if (has(tet_at_[i])) return true;
    for (std::size_t t = indexed_tets_; t < tets.size(); ++t)
      if (has(static_cast<std::int32_t>(t))) return true;
    return false;
  }

  struct Candidate {
    double gain = 0, new_min = -kInf;
    std::vector<std::int32_t> old;
    std::vector<Tet> made;
    bool boundary = false;
  };

  // The best flip that removes tet t, applied; false when none raises the local minimum.
  bool improve(std::int32_t t) {
    Candidate best;
    const Tet tt = tets[t];
    for (int k = 0; k < 4; ++k) try_face_flip(t, k, best);
    static constexpr int kEdges[6][2] = {{0, 1}, {0, 2}, {0, 3}, {1, 2}, {1, 3}, {2, 3}};
    for (const auto& e : kEdges) {
      const std::int32_t p = tt[static_cast<std::size_t>(e[0])], s = tt[static_cast<std::size_t>(e[1])];
      bool closed = false;
      if (!ring_around(t, p, s, ring_, ring_tets_, closed)) continue;
      if (closed) try_edge_removal(p, s, ring_, ring_tets_, best);
      else if (boundary_) try_boundary_edge_removal(p, s, ring_, ring_tets_, best);
    }
    if (best.old.empty() || best.gain < opt_.min_gain) return false;
    const std::int32_t reg = region[best.old.front()];
    for (const std::int32_t o : best.old) remove(o);
    for (const Tet& n : best.made) {
      add(n, reg);
      for (const std::int32_t v : n) touched_[static_cast<std::size_t>(v)] = 1;
    }
    (best.boundary ? boundary_edge_removals : best.old.size() == 2 ? flips23 : edge_removals)++;
    return true;
  }

  // 2-3 flip of the face opposite local node k: the two tets on it become the three around the
  // segment between their apexes. Replacing one face node of tet t by the other apex keeps t's
  // orientation exactly when the segment crosses the face, so a positive result is a valid flip.
  void try_face_flip(std::int32_t t, int k, Candidate& best) const {
    const Tet& a = tets[t];
    const auto f = face_opposite(a, k);
    const std::int32_t u = across(f[0], f[1], f[2], t);
    if (u < 0 || region[u] != region[t]) return;
    const Tet& b = tets[u];
    std::int32_t apex = -1;
    for (const std::int32_t v : b)
      if (v != f[0] && v != f[1] && v != f[2]) apex = v;
    const double old_min = std::min(q[t], q[u]);
    Candidate c;
    c.new_min = kInf;
    for (int i = 0; i < 4 && c.new_min > old_min; ++i) {
      if (i == k) continue;
      Tet n = a;
      n[static_cast<std::size_t>(i)] = apex;
      c.new_min = std::min(c.new_min, quality(n));
      c.made.push_back(n);
    }
    c.gain = c.new_min - old_min;
    if (c.made.size() == 3 && c.new_min > 0 && c.gain > best.gain) {
      c.old = {t, u};
      best = std::move(c);
    }
  }

  // The ring of tets around edge (p, s) of tet t, all of t's region: nodes r_0, r_1, ... and
  // tets (p, s, r_i, r_i+1). closed: the tets go all the way round (an inner edge with only tets
  // around it: as many tets as nodes); else the ring runs between two faces (p, s, r_0) and
  // (p, s, r_n) that have one tet each (one tet fewer than nodes). false when another region
  // is met or the ring would have more than max_ring nodes.
  bool ring_around(std::int32_t t, std::int32_t p, std::int32_t s, std::vector<std::int32_t>& ring,
                   std::vector<std::int32_t>& ring_tets, bool& closed) const {
    std::int32_t r0 = -1, r1 = -1;
    for (const std::int32_t v : tets[t])
      if (v != p && v != s) (r0 < 0 ? r0 : r1) = v;
    ring.assign({r0, r1});
    ring_tets.assign({t});
    // The ring node of tet u other than p, s and `from`.
    const auto apex = [&](std::int32_t u, std::int32_t from) {
      std::int32_t w = -1;
      for (const std::int32_t v : tets[u])
        if (v != p && v != s && v != from) w = v;
      return w;
    };
    closed = true;
    for (std::int32_t cur = t;;) {  // on from r1: round to r0, or to a face of one tet
      const std::int32_t next = across(p, s, ring.back(), cur);
      if (next < 0) break;
      if (region[next] != region[t]) return false;
      if (next == t) return true;
      const std::int32_t w = apex(next, ring.back());
      if (w < 0) return false;
      ring_tets.push_back(next);
      if (w == r0) return true;
      if (static_cast<int>(ring.size()) >= opt_.max_ring) return false;
      ring.push_back(w);
      cur = next;
    }
    closed = false;
    for (std::int32_t cur = t;;) {  // back from r0 to the other face of one tet
      const std::int32_t next = across(p, s, ring.front(), cur);
      if (next < 0) return true;
      if (region[next] != region[t]) return false;
      const std::int32_t w = apex(next, ring.front());
      if (w < 0 || static_cast<int>(ring.size()) >= opt_.max_ring) return false;
      ring.insert(ring.begin(), w);
      ring_tets.insert(ring_tets.begin(), next);
      cur = next;
    }
  }

  // Edge removal: a closed ring (ring_around) replaced by the best triangulation of the ring
  // polygon, each triangle joined to p and to s.
  void try_edge_removal(std::int32_t p, std::int32_t s, const std::vector<std::int32_t>& ring,
                        const std::vector<std::int32_t>& ring_tets, Candidate& best) const {
    const int n = static_cast<int>(ring.size());
    if (n < 3 || static_cast<int>(ring_tets.size()) != n) return;
    double old_min = kInf;
    for (const std::int32_t r : ring_tets) old_min = std::min(old_min, q[r]);
    triangulate_ring(p, s, ring, ring_tets, old_min, false, best);
  }

  // Boundary edge removal: an open ring (ring_around) whose end faces (p, s, r0) and (p, s, rn)
  // are on the boundary. The two faces are a quad nearly flat on the boundary (within
  // FlipOptions::boundary_max_turn_deg); removing the edge swaps the quad's diagonal to (r0, rn),
  // so the boundary keeps its nodes and stays on the input (the new diagonal's middle checked
  // against it). The ring polygon r0..rn is triangulated as for an inner edge; its side (rn, r0)
  // gives the two new boundary faces.
  void try_boundary_edge_removal(std::int32_t p, std::int32_t s, const std::vector<std::int32_t>& ring,
                                 const std::vector<std::int32_t>& ring_tets, Candidate& best) {
    const int n = static_cast<int>(ring.size());
    // Two ring nodes (one tet alone around the edge, with two boundary faces) would remove it
    // without a replacement: the peel of the tets stage, which gained nothing here.
    if (n < 3) return;
    const std::int32_t a = ring.front(), b = ring.back();
    // The quad (p, a, s, b): its two faces' outward normals (away from the ring's next node).
    const auto outward = [&](std::int32_t r, std::int32_t inner) {
      const Vec3& x = xyz_[static_cast<std::size_t>(p)];
      Vec3 nrm = cross(xyz_[static_cast<std::size_t>(s)] - x, xyz_[static_cast<std::size_t>(r)] - x);
      if (dot(nrm, xyz_[static_cast<std::size_t>(inner)] - x) > 0) nrm = nrm * -1.0;
      return normalized(nrm);
    };
    if (dot(outward(a, ring[1]), outward(b, ring[static_cast<std::size_t>(n - 2)])) < turn_cos_) return;
    double old_min = kInf;
    for (const std::int32_t r : ring_tets) old_min = std::min(old_min, q[r]);
    Candidate c;
    c.gain = best.gain;
    triangulate_ring(p, s, ring, ring_tets, old_min, true, c);
    if (c.old.empty()) return;  // no better than best
    // The new diagonal stays on the input as closely as the old one (or within 2% of its length).
    const Vec3 mid_new = (xyz_[static_cast<std::size_t>(a)] + xyz_[static_cast<std::size_t>(b)]) * 0.5;
    const Vec3 mid_old = (xyz_[static_cast<std::size_t>(p)] + xyz_[static_cast<std::size_t>(s)]) * 0.5;
    const double d_new = norm(opt_.input_search->closest(mid_new).point - mid_new);
    const double d_old = norm(opt_.input_search->closest(mid_old).point - mid_old);
    if (d_new > std::max(d_old, 0.02 * norm(xyz_[static_cast<std::size_t>(a)] - xyz_[static_cast<std::size_t>(b)]))) return;
    index();
    if (held(p, s, a) || held(p, s, b) || is_edge(a, b)) return;
    best = std::move(c);
  }

  // The best triangulation of the ring polygon around edge (p, s), each triangle joined to p
  // and s, as best when it raises the worst of ring_tets (old_min) more than best does.
  void triangulate_ring(std::int32_t p, std::int32_t s, const std::vector<std::int32_t>& ring,
                        const std::vector<std::int32_t>& ring_tets, double old_min, bool boundary, Candidate& best) const {
    const int n = static_cast<int>(ring.size());
    const std::int32_t r0 = ring[0], r1 = ring[1];
    // The old tets are (p, s, r_i, r_i+1) with one orientation; it decides which apex goes with
    // which winding of the ring triangles.
    const Vec3& xp = xyz_[static_cast<std::size_t>(p)];
    const double side = triple(xyz_[static_cast<std::size_t>(s)] - xp, xyz_[static_cast<std::size_t>(r0)] - xp,
                               xyz_[static_cast<std::size_t>(r1)] - xp);
    if (side == 0) return;
    const std::int32_t up = side > 0 ? s : p, down = side > 0 ? p : s;
    auto pair_of = [&](int i, int j, int k) {
      const std::int32_t a = ring[static_cast<std::size_t>(i)], b = ring[static_cast<std::size_t>(j)],
                         c = ring[static_cast<std::size_t>(k)];
      return std::array<Tet, 2>{Tet{a, b, c, up}, Tet{b, a, c, down}};
    };
    // Best triangulation of the ring polygon for the worst of its tets (dynamic programming
    // over sub-polygons i..j).
    constexpr int kMax = 16;
    double tri[kMax][kMax][kMax];
    double val[kMax][kMax];
    int pick[kMax][kMax];
    // A triangle no better than this can be in no triangulation worth taking: its value is not
    // needed, so its second tet is skipped.
    const double useless = old_min + std::max(opt_.min_gain, best.gain);
    for (int i = 0; i < n; ++i)
      for (int j = i + 1; j < n; ++j)
        for (int k = j + 1; k < n; ++k) {
          const auto pr = pair_of(i, j, k);
          const double q0 = quality(pr[0]);
          tri[i][j][k] = q0 <= useless ? -kInf : std::min(q0, quality(pr[1]));
        }
    for (int len = 1; len < n; ++len)
      for (int i = 0; i + len < n; ++i) {
        const int j = i + len;
        val[i][j] = len == 1 ? kInf : -kInf;
        pick[i][j] = -1;
        for (int k = i + 1; k < j; ++k) {
          const double v = std::min({tri[i][k][j], val[i][k], val[k][j]});
          if (v > val[i][j]) val[i][j] = v, pick[i][j] = k;
        }
      }
    const double gain = val[0][n - 1] - old_min;
    if (!(val[0][n - 1] > 0 && gain > best.gain && gain >= opt_.min_gain)) return;
    Candidate c;
    c.gain = gain;
    c.new_min = val[0][n - 1];
    c.old = ring_tets;
    c.boundary = boundary;
    std::vector<std::pair<int, int>> stack{{0, n - 1}};
    while (!stack.empty()) {
      const auto [i, j] = stack.back();
      stack.pop_back();
      if (j - i < 2) continue;
      const int k = pick[i][j];
      for (const Tet& nt : pair_of(i, k, j)) c.made.push_back(nt);
      stack.push_back({i, k});
      stack.push_back({k, j});
    }
    best = std::move(c);
  }

  const std::vector<Vec3>& xyz_;
  const FlipOptions& opt_;
  FlatIndex<3> faces_;  // face -> its index in slots_
  // Boundary edge removal: the other blocks, whether to do it, and what index() builds.
  std::vector<const ElementBlock*> others_;
  bool boundary_;
  bool indexed_ = false;
  std::vector<std::uint32_t> other_start_, tet_start_;  // per node, into other_at_ and tet_at_
  std::vector<std::pair<std::uint32_t, std::uint32_t>> other_at_;  // (index into others_, element)
  std::vector<std::int32_t> tet_at_;
  std::size_t indexed_tets_ = 0;  // tets made after index() are scanned
  const double turn_cos_ = std::cos(opt_.boundary_max_turn_deg * std::numbers::pi / 180);
  std::vector<std::int32_t> ring_, ring_tets_;  // ring_around's, reused: it runs for every poor tet's edges
  std::vector<std::array<std::int32_t, 2>> slots_;  // the (up to) two tets on each face, -1 for none
  std::vector<char> touched_;  // per node: used by a tet a flip of this pass made
};

// The boundary nodes where the boundary is smooth (every face within max_turn_deg of their mean
// normal) optimised on the input surface, projected onto it after each trial move: the elements
// with three or four nodes on the surface can only be mended so. Nodes on sharp edges and
// corners stay, so the features stay where they are. A trial whose closest input point is on a
// triangle turned more than max_turn_deg from the node's normal is not taken: near a step or
// in a narrow gap that point is on another sheet of the surface (coupling.stl: a wall's node
// slid onto the step in front of it, into a boundary face there). Returns the moves taken.
std::size_t slide_boundary_nodes(Mesh& m, const std::vector<ElementFace>& faces, const std::vector<char>& interior,
                                 const Surface& surface, const TriangleSearch& input, double max_turn_deg, ImproveOptions io,
                                 std::vector<double>& q) {
  const auto corner = [&](const ElementFace& f, int k) { return static_cast<std::size_t>(f.nodes[static_cast<std::size_t>(k)]); };
  std::vector<Vec3> normal(faces.size()), normal_sum(m.nodes.size());
  for (std::size_t i = 0; i < faces.size(); ++i) {
    normal[i] = normalized(face_normal(faces[i], m.nodes));
    for (int k = 0; k < faces[i].size; ++k) normal_sum[corner(faces[i], k)] += normal[i];
  }
  std::vector<char> slides(m.nodes.size(), 0);
  for (std::size_t v = 0; v < m.nodes.size(); ++v) slides[v] = !interior[v];
  const double min_cos = std::cos(max_turn_deg * std::numbers::pi / 180);
  for (std::size_t i = 0; i < faces.size(); ++i)
    for (int k = 0; k < faces[i].size; ++k)
      if (dot(normal[i], normalized(normal_sum[corner(faces[i], k)])) < min_cos) slides[corner(faces[i], k)] = 0;
  io.sweeps = 2;
  const auto on_input = [&](std::size_t v, const Vec3& p) {
    const TriangleSearch::Hit hit = input.closest(p);
    if (dot(triangle_normal(surface, hit.triangle), normalized(normal_sum[v])) < min_cos) return m.nodes[v];  // stays
    return hit.point;
  };
  return improve_nodes(m, slides, on_input, io, &q).moves;
}

}  // namespace

void flip_tets(Mesh& m, const FlipOptions& opt, FlipReport* report) {
  if (opt.max_ring > 16) throw Error(ErrorKind::Internal, "flip tets: max_ring above 16");
  FlipReport rep;
  rep.min_before = rep.min_after = 1;
  for (ElementBlock& blk : m.blocks) {
    if (blk.type != ElemType::Tet4) continue;
    const std::size_t n0 = blk.size();
    std::vector<const ElementBlock*> others;
    for (const ElementBlock& other : m.blocks)
      if (&other != &blk) others.push_back(&other);
    TetFlipper fl(m.nodes, opt, n0, std::move(others));
    for (std::size_t i = 0; i < n0; ++i) {
      const auto e = blk.element(i);
      fl.add(Tet{e[0], e[1], e[2], e[3]}, blk.region.empty() ? -1 : blk.region[i]);
    }
    for (const double v : fl.q) {
      rep.min_before = std::min(rep.min_before, v);
      if (v < opt.target) ++rep.candidates;
    }
    // The first pass takes most of the time: it alone reports progress.
    const auto first_pass = [&](std::size_t i, std::size_t n) {
      if (opt.progress && n > 0) opt.progress(static_cast<double>(i) / static_cast<double>(n));
    };
    for (int p = 0; p < opt.passes; ++p)
      if (fl.pass(p == 0 ? first_pass : std::function<void(std::size_t, std::size_t)>{}) == 0) break;
    rep.flips23 += fl.flips23;
    rep.edge_removals += fl.edge_removals;
    rep.boundary_edge_removals += fl.boundary_edge_removals;
    rep.tets_before += n0;
    ElementBlock out;
    out.type = ElemType::Tet4;
    for (std::size_t i = 0; i < fl.tets.size(); ++i) {
      if (!fl.alive[i]) continue;
      out.add(std::span<const std::int32_t>(fl.tets[i]), fl.region[i]);  // -1: the block has no regions
      rep.min_after = std::min(rep.min_after, fl.q[i]);
    }
    rep.tets_after += out.size();
    blk = std::move(out);
  }
  if (report) *report = rep;
}

namespace {

// One round of flip_and_smooth_tets; its progress runs from 0 to 1.
FlipReport flip_and_smooth_round(Mesh& m, const FlipOptions& opt) {
  // Flips, optimisation and flips again take about 40, 50 and 10% of the time.
  const auto phase = [&](double from, double to) {
    FlipOptions o = opt;
    o.progress = {};
    if (opt.progress) o.progress = [&opt, from, to](double f) { opt.progress(from + (to - from) * f); };
    return o;
  };
  FlipReport first, second;
  flip_tets(m, phase(0, 0.4), &first);
  if (opt.progress) opt.progress(0.4);
  CollapseReport cr;
  std::vector<double> q;  // per element, from the contraction to the optimisation
  if (opt.collapse) {
    CollapseOptions co;
    co.target = opt.target;
    co.max_boundary_move = opt.max_boundary_move;
    co.feature_angle_deg = opt.feature_angle_deg;
    co.input = opt.input;
    co.input_search = opt.input_search;
    collapse_edges(m, co, &cr, &q);
  }
  SplitReport sr;
  if (opt.split) {
    SplitOptions so;
    so.target = opt.joint_target > 0 ? opt.joint_target : opt.target;
    so.feature_angle_deg = opt.feature_angle_deg;
    so.surface = opt.input;
    so.input = opt.input_search;
    split_edges(m, so, &sr);
    if (sr.splits) q.clear();
  }
  std::vector<char> movable(m.nodes.size(), 1);
  const std::vector<ElementFace> faces = boundary_faces(m);  // the topology stays until the flips below
  for (const ElementFace& f : faces)
    for (int i = 0; i < f.size; ++i) movable[static_cast<std::size_t>(f.nodes[static_cast<std::size_t>(i)])] = 0;
  ImproveOptions io;
  io.target = opt.target;
  io.sweeps = opt.improve_sweeps;
  io.keep_type_minima = true;
  io.min_edge_ratio = 0.5;
  improve_nodes(m, movable, [](std::size_t, const Vec3& p) { return p; }, io, &q);
  PatchStats ps;
  if (opt.joint_target > 0) {
    OptimisePatchOptions po;
    po.target = opt.joint_target;
    ps = optimise_patches(m, movable, po, &q);
  }
  // After the joint moves, so that no type's worst falls below what they reached.
  const std::size_t slid =
      opt.slide_boundary && opt.input && opt.input_search
          ? slide_boundary_nodes(m, faces, movable, *opt.input, *opt.input_search, opt.slide_max_turn_deg, io, q)
          : 0;
  if (opt.progress) opt.progress(0.9);
  flip_tets(m, phase(0.9, 1), &second);
  PeelReport peel;
  if (opt.peel_below > 0) {
    peel_boundary_slivers(m, opt.peel_below, opt.peel_max_turn_deg, &peel);
    if (peel.peeled) {
      second.min_after = type_minima(m)[static_cast<std::size_t>(ElemType::Tet4)];
      second.tets_after = m.num_elements(ElemType::Tet4);
    }
  }
  if (opt.progress) opt.progress(1);
  FlipReport r = first;
  r.flips23 += second.flips23;
  r.edge_removals += second.edge_removals;
  r.boundary_edge_removals += second.boundary_edge_removals;
  r.collapses = cr.collapses;
  r.boundary_collapses = cr.boundary_collapses;
  r.prisms_hexes_changed = cr.prisms_hexes_changed;
  r.boundary_slides = slid;
  r.splits = sr.splits;
  r.boundary_splits = sr.boundary_splits;
  r.peeled = peel.peeled;
  r.joint_patches = ps.patches;
  r.joint_improved = ps.improved;
  r.tets_after = second.tets_after;
  r.min_after = second.min_after;
  return r;
}

}  // namespace

FlipReport flip_and_smooth_tets(Mesh& m, const FlipOptions& opt) {
  const double below = opt.joint_target > 0 ? opt.joint_target : opt.target;
  std::array<double, kNumElemTypes> worst = type_minima(m);
  FlipReport total;
  for (int round = 0; round < std::max(1, opt.rounds); ++round) {
    FlipOptions o = opt;
    if (opt.progress) {  // the first round takes 80% of the bar (most meshes need no other), the others share the rest
      const int rounds = std::max(1, opt.rounds);
      const double from = round == 0 ? 0 : 0.8 + 0.2 * (round - 1) / std::max(1, rounds - 1);
      const double to = round == 0 ? 0.8 : 0.8 + 0.2 * round / std::max(1, rounds - 1);
      o.progress = [&opt, from, to](double f) { opt.progress(from + (to - from) * f); };
    }
    const FlipReport r = flip_and_smooth_round(m, o);
    if (round == 0) {
      total = r;
    } else {
      total.flips23 += r.flips23;
      total.edge_removals += r.edge_removals;
      total.boundary_edge_removals += r.boundary_edge_removals;
      total.collapses += r.collapses;
      total.boundary_collapses += r.boundary_collapses;
      total.prisms_hexes_changed += r.prisms_hexes_changed;
      total.joint_patches += r.joint_patches;
      total.joint_improved += r.joint_improved;
      total.boundary_slides += r.boundary_slides;
      total.splits += r.splits;
      total.boundary_splits += r.boundary_splits;
      total.peeled += r.peeled;
      total.tets_after = r.tets_after;
      total.min_after = r.min_after;
    }
    total.rounds = round + 1;
    // Another round only while some type's worst is below the joint target and the round just
    // done raised such a worst: each operation keeps every type's worst, so rounds never harm.
    const std::array<double, kNumElemTypes> now = type_minima(m);
    bool below_target = false, raised = false;
    for (std::size_t t = 0; t < now.size(); ++t) {
      if (now[t] >= below) continue;
      below_target = true;
      raised = raised || now[t] >= worst[t] + opt.min_gain;
    }
    worst = now;
    if (!below_target || !raised) break;
  }
  if (opt.progress) opt.progress(1);
  return total;
}

}  // namespace hc
