#include "check/check_mesh.h"

#include <fmt/format.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <limits>
#include <nlohmann/json.hpp>

#include <cstdlib>

#include "mesh/element_tables.h"
#include "mesh/geometry.h"
#include "mesh/quadratic_jacobian.h"
#include "mesh/topology.h"
#include "mesh/validate_references.h"
#include "util/error.h"
#include "util/huge_pages.h"
#include "util/parallel_chunks.h"

namespace hc {

const char* to_string(CheckRule r) {
  switch (r) {
    case CheckRule::Pyramid: return "pyramid";
    case CheckRule::Inverted: return "inverted";
    case CheckRule::NonmanifoldFace: return "nonmanifold_face";
    case CheckRule::QuadTouchesTriangles: return "quad_touches_triangles";
    case CheckRule::QuadSharesThreeNodes: return "quad_shares_three_nodes";
    case CheckRule::HangingNode: return "hanging_node";
    case CheckRule::CoincidentNodes: return "coincident_nodes";
    case CheckRule::Orientation: return "orientation";
    case CheckRule::MidsideMismatch: return "midside_mismatch";
  }
  return "?";
}

bool CheckReport::conformal() const {
  for (CheckRule r : {CheckRule::NonmanifoldFace, CheckRule::QuadTouchesTriangles, CheckRule::QuadSharesThreeNodes,
                      CheckRule::HangingNode, CheckRule::CoincidentNodes, CheckRule::Orientation,
                      CheckRule::MidsideMismatch})
    if (count(r) > 0) return false;
  return true;
}

namespace {

constexpr std::uint32_t kNone = std::numeric_limits<std::uint32_t>::max();

// An offence before its description is written: only the kept examples get a detail string.
struct Raw {
  std::int64_t element = -1, other = -1, node = -1;
  std::uint32_t face = kNone, face2 = kNone;  // face groups involved
  std::int32_t a = -1, b = -1;                // corner, twin node or edge nodes, by rule
  double value = 0;
  std::uint8_t kind = 0;                      // rule-specific variant
};

bool raw_less(const Raw& x, const Raw& y) {
  if (x.element != y.element) return x.element < y.element;
  if (x.node != y.node) return x.node < y.node;
  return x.other < y.other;
}

// 2D helpers for the projected face tests.
struct P2 {
  double x, y;
};
double cross2(P2 o, P2 a, P2 b) { return (a.x - o.x) * (b.y - o.y) - (a.y - o.y) * (b.x - o.x); }
double polygon_area(const std::vector<P2>& p) {
  double a = 0;
  for (std::size_t i = 0, n = p.size(); i < n; ++i) a += p[i].x * p[(i + 1) % n].y - p[(i + 1) % n].x * p[i].y;
  return 0.5 * a;
}
// Sutherland-Hodgman: poly clipped by the counter-clockwise convex polygon clip.
std::vector<P2> clip_convex(std::vector<P2> poly, const std::vector<P2>& clip) {
  for (std::size_t i = 0, n = clip.size(); i < n && !poly.empty(); ++i) {
    const P2 a = clip[i], b = clip[(i + 1) % n];
    std::vector<P2> out;
    for (std::size_t j = 0, m = poly.size(); j < m; ++j) {
      const P2 p = poly[j], q = poly[(j + 1) % m];
      const double sp = cross2(a, b, p), sq = cross2(a, b, q);
      if (sp >= 0) out.push_back(p);
      if ((sp >= 0) != (sq >= 0)) {
        const double t = sp / (sp - sq);
        out.push_back({p.x + t * (q.x - p.x), p.y + t * (q.y - p.y)});
      }
    }
    poly = std::move(out);
  }
  return poly;
}
double dist_to_segment2(P2 p, P2 a, P2 b) {
  const double dx = b.x - a.x, dy = b.y - a.y, l2 = dx * dx + dy * dy;
  double t = l2 > 0 ? ((p.x - a.x) * dx + (p.y - a.y) * dy) / l2 : 0;
  t = std::clamp(t, 0.0, 1.0);
  return std::hypot(p.x - a.x - t * dx, p.y - a.y - t * dy);
}
bool inside_polygon(P2 p, const P2* v, int n) {
  bool in = false;
  for (int i = 0, j = n - 1; i < n; j = i++)
    if ((v[i].y > p.y) != (v[j].y > p.y) && p.x < (v[j].x - v[i].x) * (p.y - v[i].y) / (v[j].y - v[i].y) + v[i].x)
      in = !in;
  return in;
}

// An unmatched face (used by one element) with what the geometric tests need.
struct UFace {
  std::array<std::int32_t, 4> n{};
  std::uint8_t size = 0;
  std::uint32_t group = 0;
  std::int64_t elem = -1;
  ElemRef ref;
  Vec3 lo, hi;
  double len = 0;   // mean edge length
  double tol = 0;   // relative tolerance x len
  Vec3 c, normal;   // centroid and unit normal (quads: from the diagonals)
  Vec3 u, v;        // in-plane basis
  double dev = 0;   // largest corner distance from the mean plane (warp)
  P2 proj(const Vec3& p) const { return {dot(p - c, u), dot(p - c, v)}; }
  bool has(std::int32_t x) const {
    for (int i = 0; i < size; ++i)
      if (n[i] == x) return true;
    return false;
  }
};

// Uniform hash grid over the unmatched faces: (cell key, face) pairs sorted by key.
class FaceGrid {
 public:
  FaceGrid(const std::vector<UFace>& faces) {
    BoundingBox box;
    double sum = 0, biggest = 0;
    for (const auto& f : faces) {
      box.add(f.lo - Vec3{f.tol, f.tol, f.tol});
      box.add(f.hi + Vec3{f.tol, f.tol, f.tol});
      const double e = std::max({f.hi.x - f.lo.x, f.hi.y - f.lo.y, f.hi.z - f.lo.z});
      sum += e;
      biggest = std::max(biggest, e);
    }
    if (box.empty) return;
    origin_ = box.min;
    const Vec3 ext = box.max - box.min;
    const double emax = std::max({ext.x, ext.y, ext.z});
    // Cells about the mean face size, but never so small that the biggest face spans more
    // than ~32 cells per axis (strongly graded meshes).
    h_ = std::max(sum / static_cast<double>(faces.size()), biggest / 32.0);
    h_ = std::max(h_, emax / double(kAxis - 2));
    if (!(h_ > 0)) h_ = 1.0;
    for (std::uint32_t i = 0; i < faces.size(); ++i) {
      const auto& f = faces[i];
      const auto a = cell(f.lo - Vec3{f.tol, f.tol, f.tol}), b = cell(f.hi + Vec3{f.tol, f.tol, f.tol});
      for (std::uint64_t x = a[0]; x <= b[0]; ++x)
        for (std::uint64_t y = a[1]; y <= b[1]; ++y)
          for (std::uint64_t z = a[2]; z <= b[2]; ++z) cells_.push_back({key(x, y, z), i});
    }
    std::sort(cells_.begin(), cells_.end());
  }
  // Faces whose inflated bounding box overlaps the cell of p.
  std::span<const std::pair<std::uint64_t, std::uint32_t>> at(const Vec3& p) const {
    const auto c = cell(p);
    return range(key(c[0], c[1], c[2]));
  }
  // Faces overlapping the box [lo, hi], each once, ascending.
  void in_box(const Vec3& lo, const Vec3& hi, std::vector<std::uint32_t>& out) const {
    out.clear();
    const auto a = cell(lo), b = cell(hi);
    for (std::uint64_t x = a[0]; x <= b[0]; ++x)
      for (std::uint64_t y = a[1]; y <= b[1]; ++y)
        for (std::uint64_t z = a[2]; z <= b[2]; ++z)
          for (const auto& e : range(key(x, y, z))) out.push_back(e.second);
    std::sort(out.begin(), out.end());
    out.erase(std::unique(out.begin(), out.end()), out.end());
  }

 private:
  static constexpr std::uint64_t kAxis = 1u << 21;
  std::array<std::uint64_t, 3> cell(const Vec3& p) const {
    std::array<std::uint64_t, 3> c{};
    for (int k = 0; k < 3; ++k) {
      const double t = std::floor((p[k] - origin_[k]) / h_);
      c[k] = static_cast<std::uint64_t>(std::clamp(t, 0.0, double(kAxis - 1)));
    }
    return c;
  }
  static std::uint64_t key(std::uint64_t x, std::uint64_t y, std::uint64_t z) { return (x << 42) | (y << 21) | z; }
  std::span<const std::pair<std::uint64_t, std::uint32_t>> range(std::uint64_t k) const {
    auto lo = std::lower_bound(cells_.begin(), cells_.end(), std::pair<std::uint64_t, std::uint32_t>{k, 0});
    auto hi = lo;
    while (hi != cells_.end() && hi->first == k) ++hi;
    return {cells_.data() + (lo - cells_.begin()), static_cast<std::size_t>(hi - lo)};
  }
  Vec3 origin_{};
  double h_ = 1.0;
  std::vector<std::pair<std::uint64_t, std::uint32_t>> cells_;
};

UFace make_uface(const ElementFace& ef, std::uint32_t group, std::int64_t elem, const Mesh& m, double rel) {
  UFace f;
  f.n = ef.nodes;
  f.size = ef.size;
  f.group = group;
  f.elem = elem;
  f.ref = ef.elem;
  const auto& X = m.nodes;
  auto P = [&](int i) -> const Vec3& { return X[static_cast<std::size_t>(f.n[i])]; };
  f.lo = f.hi = P(0);
  for (int i = 0; i < f.size; ++i) {
    f.lo = vmin(f.lo, P(i));
    f.hi = vmax(f.hi, P(i));
    f.c += P(i) / double(f.size);
    f.len += norm(P((i + 1) % f.size) - P(i)) / double(f.size);
  }
  f.tol = rel * f.len;
  const Vec3 nn = f.size == 4 ? cross(P(2) - P(0), P(3) - P(1)) : cross(P(1) - P(0), P(2) - P(0));
  f.normal = normalized(nn);
  // In-plane basis: edge 0-1 made orthogonal to the normal (an axis if that edge is degenerate).
  Vec3 e = P(1) - P(0);
  e -= f.normal * dot(e, f.normal);
  if (norm2(e) == 0) e = std::fabs(f.normal.x) < 0.9 ? Vec3{1, 0, 0} : Vec3{0, 1, 0};
  e -= f.normal * dot(e, f.normal);
  f.u = normalized(e);
  f.v = cross(f.normal, f.u);
  for (int i = 0; i < f.size; ++i) f.dev = std::max(f.dev, std::fabs(dot(P(i) - f.c, f.normal)));
  return f;
}

// Where a node lies relative to one unmatched face of an element it does not belong to.
struct NodeHit {
  std::uint32_t face = kNone;  // index into the unmatched faces
  std::uint8_t kind = 0;       // 0 edge, 1 face interior
  std::int32_t e0 = -1, e1 = -1;
};

struct NodeResult {
  NodeHit hang;
  std::int32_t twin = -1;
  double twin_dist = 0;
};

NodeResult test_node(std::int32_t p, const Vec3& x, const std::vector<UFace>& uf, const FaceGrid& grid,
                     const Mesh& m) {
  NodeResult r;
  std::int64_t best_elem = std::numeric_limits<std::int64_t>::max();
  for (const auto& [cellkey, fi] : grid.at(x)) {
    (void)cellkey;
    const UFace& f = uf[fi];
    if (f.has(p)) continue;
    if (x.x < f.lo.x - f.tol || x.y < f.lo.y - f.tol || x.z < f.lo.z - f.tol || x.x > f.hi.x + f.tol ||
        x.y > f.hi.y + f.tol || x.z > f.hi.z + f.tol)
      continue;
    const auto own = m.element(f.ref);
    if (std::find(own.begin(), own.end(), p) != own.end()) continue;  // its own element: not hanging
    auto P = [&](int i) -> const Vec3& { return m.nodes[static_cast<std::size_t>(f.n[i])]; };
    for (int i = 0; i < f.size; ++i) {
      const double d = norm(x - P(i));
      if (d <= f.tol && (r.twin < 0 || f.n[i] < r.twin)) r.twin = f.n[i], r.twin_dist = d;
    }
    if (f.elem >= best_elem) continue;  // keep the lowest element id as the hanging example
    NodeHit hit;
    for (int i = 0; i < f.size && hit.face == kNone; ++i) {
      const Vec3 &a = P(i), &b = P((i + 1) % f.size);
      const Vec3 e = b - a;
      const double l = norm(e);
      if (!(l > 0)) continue;
      const double tol = f.len > 0 ? l * (f.tol / f.len) : 0;  // relative to this edge's length
      const double s = dot(x - a, e) / l;  // distance along the edge from a
      if (s <= tol || s >= l - tol) continue;
      if (norm(x - (a + e * (s / l))) <= tol) hit = {fi, 0, f.n[i], f.n[(i + 1) % f.size]};
    }
    if (hit.face == kNone && std::fabs(dot(x - f.c, f.normal)) <= f.tol + f.dev) {
      P2 v[4];
      for (int i = 0; i < f.size; ++i) v[i] = f.proj(P(i));
      const P2 q = f.proj(x);
      bool clear = inside_polygon(q, v, f.size);
      for (int i = 0; i < f.size && clear; ++i)
        if (dist_to_segment2(q, v[i], v[(i + 1) % f.size]) <= f.tol) clear = false;
      if (clear) hit = {fi, 1, -1, -1};
    }
    if (hit.face != kNone) r.hang = hit, best_elem = f.elem;
  }
  return r;
}

// Overlap area of a triangle lying in the plane of a quad, 0 unless coplanar.
double coplanar_overlap(const UFace& tri, const UFace& quad, const Mesh& m) {
  auto X = [&](std::int32_t i) -> const Vec3& { return m.nodes[static_cast<std::size_t>(i)]; };
  if (std::fabs(dot(tri.normal, quad.normal)) < 0.9) return 0;
  for (int i = 0; i < 3; ++i)
    if (std::fabs(dot(X(tri.n[i]) - quad.c, quad.normal)) > quad.tol + quad.dev) return 0;
  std::vector<P2> t = {quad.proj(X(tri.n[0])), quad.proj(X(tri.n[1])), quad.proj(X(tri.n[2]))};
  if (polygon_area(t) < 0) std::swap(t[1], t[2]);
  P2 q[4];
  for (int i = 0; i < 4; ++i) q[i] = quad.proj(X(quad.n[i]));
  // Split the projected quad along a diagonal that lies inside it (both halves counter-clockwise
  // after orienting the quad), so that a non-convex quad is handled too.
  if (polygon_area({q[0], q[1], q[2], q[3]}) < 0) std::swap(q[1], q[3]);
  int k = 0;
  if (!(cross2(q[0], q[1], q[2]) > 0 && cross2(q[0], q[2], q[3]) > 0)) k = 1;
  const P2 a = q[k], b = q[k + 1], c = q[k + 2], d = q[(k + 3) % 4];
  if (!(cross2(a, b, c) > 0 && cross2(a, c, d) > 0)) return 0;  // degenerate quad
  return polygon_area(clip_convex(t, {a, b, c})) + polygon_area(clip_convex(t, {a, c, d}));
}

// How a face with distinct nodes winds relative to its sorted key k: for a triangle, whether it
// reads (k0 k1 k2) or (k0 k2 k1); for a quad, which node lies opposite k0 (2 bits) and which way
// round it goes (bit 0). Two faces on the same key are oppositely wound exactly when their codes
// differ in bit 0 only. 7: repeated nodes, no code.
std::uint32_t winding_code(const ElementFace& f, const FaceKey& k) {
  for (int i = 1; i < f.size; ++i)
    if (k[i] == k[i - 1]) return 7;
  int p = 0;
  while (f.nodes[p] != k[0]) ++p;
  const int s = f.size;
  const std::int32_t x = f.nodes[(p + 1) % s], y = f.nodes[(p + 2) % s], z = f.nodes[(p + s - 1) % s];
  if (s == 3) return x < y ? 0u : 1u;
  const std::uint32_t opp = y == k[1] ? 0u : y == k[2] ? 1u : 2u;
  return opp << 1 | (x < z ? 0u : 1u);
}

// Allocator for the big scratch arrays: 2 MB aligned, elements left uninitialised, and marked for transparent huge pages, so
// that first touching a few hundred MB costs a few hundred page faults instead of ~10^5.
template <class T>
struct HugeAlloc {
  using value_type = T;
  HugeAlloc() = default;
  template <class U>
  HugeAlloc(const HugeAlloc<U>&) {}
  T* allocate(std::size_t n) {
    constexpr std::size_t kHuge = std::size_t{2} << 20;
    const std::size_t bytes = n * sizeof(T);
    if (bytes < 4 * kHuge) return static_cast<T*>(::operator new(bytes));
    void* p = std::aligned_alloc(kHuge, (bytes + kHuge - 1) / kHuge * kHuge);
    if (!p) throw std::bad_alloc();
    advise_huge_pages(p, bytes);
    return static_cast<T*>(p);
  }
  void deallocate(T* p, std::size_t n) {
    if (n * sizeof(T) < 4 * (std::size_t{2} << 20)) ::operator delete(p);
    else std::free(p);
  }
  // Default-initialised elements: the arrays are filled right after, zeroing them first is waste.
  template <class U>
  void construct(U* p) noexcept {
    ::new (static_cast<void*>(p)) U;
  }
  template <class U, class... A>
  void construct(U* p, A&&... a) {
    ::new (static_cast<void*>(p)) U(std::forward<A>(a)...);
  }
  friend bool operator==(const HugeAlloc&, const HugeAlloc&) { return true; }
};
template <class T>
using BigVector = std::vector<T, HugeAlloc<T>>;

struct Task {
  std::uint32_t block;
  std::size_t begin, end, global_offset;
};

}  // namespace

CheckReport check_mesh(const Mesh& m, const CheckOptions& opt) {
  CheckReport rep;
  rep.nodes = m.nodes.size();
  rep.elements = m.num_elements();
  std::array<std::vector<Raw>, kNumCheckRules> raws;
  auto& R = raws;
  auto rule = [](CheckRule r) { return static_cast<int>(r); };

  validate_references(m);
  std::vector<std::uint32_t> block_offset(m.blocks.size(), 0);
  {
    std::vector<char> used(m.nodes.size(), 0);
    std::size_t gid = 0;
    for (std::uint32_t b = 0; b < m.blocks.size(); ++b) {
      block_offset[b] = static_cast<std::uint32_t>(gid);
      for (const std::int32_t v : m.blocks[b].conn) used[static_cast<std::size_t>(v)] = 1;
      gid += m.blocks[b].size();
    }
    rep.unused_nodes = static_cast<std::size_t>(std::count(used.begin(), used.end(), 0));
  }
  auto gid_of = [&](ElemRef r) { return static_cast<std::int64_t>(block_offset[r.block]) + r.index; };

  // Per element: pyramids and inverted corners, in fixed chunks merged in order.
  {
    constexpr std::size_t kChunk = 16384;
    std::vector<Task> tasks;
    for (std::uint32_t b = 0; b < m.blocks.size(); ++b)
      for (std::size_t s = 0, n = m.blocks[b].size(); s < n; s += kChunk)
        tasks.push_back({b, s, std::min(n, s + kChunk), block_offset[b] + s});
    std::vector<std::array<std::vector<Raw>, 2>> out(tasks.size());
    parallel_chunks(tasks.size(), 1, [&](std::size_t ti, std::size_t, std::size_t) {
      const Task& t = tasks[ti];
      const auto& blk = m.blocks[t.block];
      const int nct = static_cast<int>(element_table(blk.type).corner_triples.size());
      for (std::size_t i = t.begin; i < t.end; ++i) {
        const auto id = static_cast<std::int64_t>(t.global_offset + (i - t.begin));
        const auto nodes = blk.element(i);
        if (linear_type(blk.type) == ElemType::Pyramid5) out[ti][0].push_back(Raw{id});
        int worst = 0;
        double jmin = std::numeric_limits<double>::infinity();
        for (int c = 0; c < nct; ++c) {
          const double j = corner_jacobian(blk.type, nodes, m.nodes, c);
          if (j < jmin) jmin = j, worst = c;
        }
        if (!(jmin > 0)) {
          Raw r{id};
          r.a = worst;
          r.value = corner_scaled_jacobian(blk.type, nodes, m.nodes, worst);
          out[ti][1].push_back(r);
        } else {
          // Positive corners, folded between them (what a solver meets at its Gauss points): the
          // corner element's map exactly, a curved quadratic one at its nodes and Gauss points.
          const ElemType lt = linear_type(blk.type);
          double ratio = 1;
          if (folds_inside(blk.type, nodes, m.nodes)) {
            double jmax = 0;
            for (int c = 0; c < nct; ++c) jmax = std::max(jmax, corner_jacobian(blk.type, nodes, m.nodes, c));
            ratio = min_interior_jacobian(blk.type, nodes, m.nodes) / jmax;  // again, only for the rare folded one
          }
          if (ratio > 0 && lt != blk.type) ratio = std::min(ratio, jacobian_ratio(blk.type, nodes, m.nodes));
          if (!(ratio > 0)) {
            Raw r{id};
            r.kind = 1;
            r.value = ratio;
            out[ti][1].push_back(r);
          }
        }
      }
    });
    for (auto& o : out) {
      R[rule(CheckRule::Pyramid)].insert(R[rule(CheckRule::Pyramid)].end(), o[0].begin(), o[0].end());
      R[rule(CheckRule::Inverted)].insert(R[rule(CheckRule::Inverted)].end(), o[1].begin(), o[1].end());
    }
  }

  // Faces by node set, in one sweep over the nodes in ascending order. Each face is filed under
  // its smallest node as (its other three nodes sorted, element id * 8 + local face): a sorted
  // bucket lists the groups of equal node sets in key order, and only 16 bytes per face move.
  if (rep.elements >= (std::size_t{1} << 29))
    throw Error(ErrorKind::BadInput, fmt::format("check: {} elements, more than the checker handles (2^29)", rep.elements));
  struct FaceEntry {
    std::int32_t k1, k2, k3;  // k3 = -1 for a triangle
    std::uint32_t src;        // global element id, local face (3 bits), winding code (3 bits if room)
  };
  // With fewer than 2^26 elements the source also carries the face's winding code, and most
  // interior faces are seen to be oppositely wound without reading their elements again.
  const int shift = rep.elements < (std::size_t{1} << 26) ? 6 : 3;
  auto elem_of = [shift](std::uint32_t src) { return static_cast<std::int64_t>(src >> shift); };
  auto local_of = [shift](std::uint32_t src) { return static_cast<std::uint8_t>((src >> (shift - 3)) & 7); };
  auto code_of = [shift](std::uint32_t src) { return shift > 3 ? src & 7 : 7u; };
  // (k1, k2, k3, src) ascending, as two unsigned 64-bit compares (node ids are >= 0, k3 >= -1).
  auto entry_less = [](const FaceEntry& x, const FaceEntry& y) {
    const auto hi = [](const FaceEntry& e) { return std::uint64_t(std::uint32_t(e.k1)) << 32 | std::uint32_t(e.k2); };
    const auto lo = [](const FaceEntry& e) { return std::uint64_t(std::uint32_t(e.k3 + 1)) << 32 | e.src; };
    return hi(x) != hi(y) ? hi(x) < hi(y) : lo(x) < lo(y);
  };
  // Visits every local face as (key sorted ascending, source); the winding code only when asked.
  // On every core, in element chunks: the callers only count and file faces into buckets, and
  // every bucket is sorted (by a total order) before it is read, so the visiting order is free.
  std::vector<Task> face_tasks;
  for (std::uint32_t b = 0; b < m.blocks.size(); ++b)
    for (std::size_t s = 0, n = m.blocks[b].size(); s < n; s += 16384)
      face_tasks.push_back({b, s, std::min(n, s + 16384), block_offset[b] + s});
  auto for_each_face = [&](bool with_code, auto&& f) {
    parallel_chunks(face_tasks.size(), 1, [&](std::size_t ti, std::size_t, std::size_t) {
      const Task& t = face_tasks[ti];
      const auto& blk = m.blocks[t.block];
      const auto& faces = element_table(blk.type).faces;
      for (std::size_t i = t.begin; i < t.end; ++i) {
        const auto gid = static_cast<std::uint32_t>(t.global_offset + (i - t.begin));
        for (std::size_t lf = 0; lf < faces.size(); ++lf) {
          const ElementFace ef = element_face(m, {t.block, static_cast<std::uint32_t>(i)}, static_cast<std::uint8_t>(lf));
          const FaceKey k = face_key(ef);
          f(k, gid << shift | static_cast<std::uint32_t>(lf) << (shift - 3) | (shift > 3 && with_code ? winding_code(ef, k) : 7u));
        }
      }
    });
  };
  const auto bump = [](std::uint32_t& c) { return std::atomic_ref<std::uint32_t>(c).fetch_add(1, std::memory_order_relaxed); };
  const std::size_t nn = m.nodes.size();
  // Bucket starts: faces by smallest node, and quads' upper triples (the three largest nodes) by
  // their smallest, the second node of the quad.
  BigVector<std::uint32_t> fstart(nn + 1, 0), ustart(nn + 1, 0);
  for_each_face(false, [&](const FaceKey& k, std::uint32_t) {
    bump(fstart[static_cast<std::size_t>(k[0]) + 1]);
    if (k[3] >= 0) bump(ustart[static_cast<std::size_t>(k[1]) + 1]);
  });
  for (std::size_t i = 1; i <= nn; ++i) fstart[i] += fstart[i - 1], ustart[i] += ustart[i - 1];
  BigVector<FaceEntry> fe(fstart[nn]);
  {
    BigVector<std::uint32_t> fill(fstart.begin(), fstart.end() - 1);
    for_each_face(true, [&](const FaceKey& k, std::uint32_t src) {
      fe[bump(fill[static_cast<std::size_t>(k[0])])] = {k[1], k[2], k[3], src};
    });
  }
  auto face_of = [&](std::uint32_t src) { return element_face(m, m.ref(static_cast<std::size_t>(elem_of(src))), local_of(src)); };

  // Node triples: a triangle face equal to three corners of a quad face, or two quads with three
  // corners in common. A triple is filed under its smallest node with (other two nodes, triangle
  // before quad, group); a quad gives three triples under its own smallest node and its upper
  // triple under its second node, whose bucket the sweep reaches later.
  struct Triple {
    std::int32_t b, c;  // second and third node
    std::uint32_t tag;  // quad << 31 | group
    bool same(const Triple& o) const { return b == o.b && c == o.c; }
  };
  auto tag_group = [](std::uint32_t tag) { return tag & 0x7FFFFFFFu; };
  BigVector<Triple> upper(ustart[nn]);
  BigVector<std::uint32_t> ufill(ustart.begin(), ustart.end() - 1);

  BigVector<std::uint32_t> first_src;  // per group: its first element face
  first_src.reserve(fe.size());  // groups <= faces; untouched capacity costs nothing
  std::vector<UFace> uf;
  std::vector<Triple> tri;
  std::vector<std::int64_t> ids;
  BigVector<std::uint32_t> touch_tri;  // per quad group: a triangle group touching it
  touch_tri.reserve(fe.size());
  // Only a triple that occurs twice in a bucket can break a rule, and that is rare: a small
  // hash table (stamped per bucket, never cleared) finds out before anything is sorted.
  constexpr std::size_t kTriplesHashed = 96, kSlots = 256;
  std::array<std::uint64_t, kSlots> slot_key{};
  std::array<std::uint32_t, kSlots> slot_stamp{};
  auto has_repeat = [&](std::size_t bucket) {
    const auto stamp = static_cast<std::uint32_t>(bucket + 1);
    for (const Triple& t : tri) {
      const std::uint64_t key = std::uint64_t(std::uint32_t(t.b)) << 32 | std::uint32_t(t.c);
      std::size_t h = static_cast<std::size_t>((key * 0x9E3779B97F4A7C15ull) >> 56);
      for (; slot_stamp[h] == stamp; h = (h + 1) % kSlots)
        if (slot_key[h] == key) return true;
      slot_stamp[h] = stamp;
      slot_key[h] = key;
    }
    return false;
  };
  // Every bucket sorted first, on every core (each alone).
  parallel_chunks(nn, 4096, [&](std::size_t, std::size_t b, std::size_t e) {
    for (std::size_t s = b; s < e; ++s) {
      const auto lo = fe.begin() + fstart[s], hi = fe.begin() + fstart[s + 1];
      if (hi - lo < 24) {  // insertion sort: buckets hold a dozen faces or so
        for (auto i = lo + 1; i < hi; ++i)
          for (auto j = i; j > lo && entry_less(*j, *(j - 1)); --j) std::swap(*j, *(j - 1));
      } else {
        std::sort(lo, hi, entry_less);
      }
    }
  });
  for (std::size_t s = 0; s < nn; ++s) {
    const auto lo = fe.begin() + fstart[s], hi = fe.begin() + fstart[s + 1];
    tri.clear();
    tri.insert(tri.end(), upper.begin() + ustart[s], upper.begin() + ufill[s]);
    for (auto a = lo; a != hi;) {
      auto b = a + 1;
      while (b != hi && b->k1 == a->k1 && b->k2 == a->k2 && b->k3 == a->k3) ++b;
      const auto gi = static_cast<std::uint32_t>(first_src.size());
      first_src.push_back(a->src);
      touch_tri.push_back(kNone);
      const std::size_t n = static_cast<std::size_t>(b - a);
      const bool quad = a->k3 >= 0;
      if (n == 1) {
        (quad ? rep.boundary_quads : rep.boundary_triangles)++;
        if (opt.boundary) opt.boundary->push_back(face_of(a->src));
        if (opt.geometric) uf.push_back(make_uface(face_of(a->src), gi, elem_of(a->src), m, opt.relative_tolerance));
      } else if (n == 2) {
        ++rep.interior_faces;
        const std::uint32_t ca = code_of(a->src), cb = code_of((a + 1)->src);
        bool opposite = ca != 7 && cb != 7 && (ca ^ cb) == 1;
        if (!opposite) {  // the full test: b, read backwards from a's first node, is a
          const ElementFace fa = face_of(a->src), fb = face_of((a + 1)->src);
          const int sz = fa.size;
          int k = 0;
          while (k < sz && fb.nodes[k] != fa.nodes[0]) ++k;
          opposite = k < sz && fb.size == fa.size;
          for (int j = 1; j < sz && opposite; ++j) opposite = fb.nodes[(k - j + sz) % sz] == fa.nodes[j];
        }
        if (!opposite) {
          Raw r{elem_of(a->src), elem_of((a + 1)->src)};  // sources ascending: element ids too
          r.face = gi;
          R[rule(CheckRule::Orientation)].push_back(r);
        }
      } else {
        ids.clear();
        for (auto j = a; j != b; ++j) ids.push_back(elem_of(j->src));
        Raw r{ids[0], ids[1]};  // ascending already
        r.face = gi;
        r.value = static_cast<double>(n);
        R[rule(CheckRule::NonmanifoldFace)].push_back(r);
      }
      if (quad) {
        const std::uint32_t q = gi | 0x80000000u;
        if (static_cast<std::size_t>(a->k1) == s)  // a repeated node: the upper triple is filed here
          tri.push_back({a->k2, a->k3, q});
        else
          upper[ufill[static_cast<std::size_t>(a->k1)]++] = {a->k2, a->k3, q};
        tri.push_back({a->k2, a->k3, q});
        tri.push_back({a->k1, a->k3, q});
        tri.push_back({a->k1, a->k2, q});
      } else {
        tri.push_back({a->k1, a->k2, gi});
      }
      a = b;
    }
    if (tri.size() < 2 || (tri.size() <= kTriplesHashed && !has_repeat(s))) continue;
    std::sort(tri.begin(), tri.end(), [](const Triple& x, const Triple& y) {
      return x.b != y.b ? x.b < y.b : x.c != y.c ? x.c < y.c : x.tag < y.tag;
    });
    for (auto a = tri.begin(); a != tri.end();) {
      auto t = a;
      while (t != tri.end() && t->same(*a)) ++t;
      const bool has_tri = (a->tag >> 31) == 0;
      for (auto i = has_tri ? a + 1 : a; i < t; ++i) {
        const std::uint32_t gi = tag_group(i->tag);
        if (has_tri && touch_tri[gi] == kNone) touch_tri[gi] = tag_group(a->tag);
        for (auto j = i + 1; j < t; ++j) {
          const std::uint32_t gj = tag_group(j->tag);
          const auto ea = elem_of(first_src[gi]), eb = elem_of(first_src[gj]);
          Raw r{std::min(ea, eb), std::max(ea, eb)};
          r.face = ea <= eb ? gi : gj;
          r.face2 = ea <= eb ? gj : gi;
          R[rule(CheckRule::QuadSharesThreeNodes)].push_back(r);
        }
      }
      a = t;
    }
  }
  const std::size_t ng = first_src.size();
  std::vector<std::uint8_t> touch_kind(ng, 0);  // 0 shares three nodes, 1 coplanar overlap
  fe = {};
  upper = {};

  if (opt.geometric && !uf.empty()) {
    const FaceGrid grid(uf);
    // Nodes of unmatched faces, each with one unmatched face that uses it.
    std::vector<std::pair<std::int32_t, std::uint32_t>> un;
    for (std::uint32_t i = 0; i < uf.size(); ++i)
      for (int k = 0; k < uf[i].size; ++k) un.push_back({uf[i].n[k], i});
    std::sort(un.begin(), un.end());
    un.erase(std::unique(un.begin(), un.end(), [](auto& x, auto& y) { return x.first == y.first; }), un.end());
    std::vector<NodeResult> res(un.size());
    parallel_chunks(un.size(), 4096, [&](std::size_t, std::size_t b, std::size_t e) {
      for (std::size_t i = b; i < e; ++i)
        res[i] = test_node(un[i].first, m.nodes[static_cast<std::size_t>(un[i].first)], uf, grid, m);
    });
    for (std::size_t i = 0; i < un.size(); ++i) {
      const NodeResult& nr = res[i];
      const std::int64_t user = uf[un[i].second].elem;
      if (nr.hang.face != kNone) {
        const UFace& f = uf[nr.hang.face];
        Raw r{f.elem, user, un[i].first};
        r.face = f.group;
        r.kind = nr.hang.kind;
        r.a = nr.hang.e0;
        r.b = nr.hang.e1;
        R[rule(CheckRule::HangingNode)].push_back(r);
      }
      if (nr.twin >= 0) {
        Raw r{user, -1, un[i].first};
        r.a = nr.twin;
        r.value = nr.twin_dist;
        R[rule(CheckRule::CoincidentNodes)].push_back(r);
      }
    }

    // Unmatched triangles lying in the plane of an unmatched quad and overlapping it.
    std::vector<std::uint32_t> tris;
    for (std::uint32_t i = 0; i < uf.size(); ++i)
      if (uf[i].size == 3) tris.push_back(i);
    std::vector<std::vector<std::pair<std::uint32_t, std::uint32_t>>> hits(num_chunks(tris.size(), 2048));
    parallel_chunks(tris.size(), 2048, [&](std::size_t c, std::size_t b, std::size_t e) {
      std::vector<std::uint32_t> cand;
      for (std::size_t i = b; i < e; ++i) {
        const UFace& t = uf[tris[i]];
        grid.in_box(t.lo, t.hi, cand);
        for (const std::uint32_t qi : cand) {
          const UFace& q = uf[qi];
          if (q.size != 4 || q.elem == t.elem) continue;
          int shared = 0;
          for (int k = 0; k < 3; ++k) shared += q.has(t.n[k]);
          if (shared == 3) continue;  // found by the three-node keys already
          if (t.hi.x < q.lo.x - q.tol || t.hi.y < q.lo.y - q.tol || t.hi.z < q.lo.z - q.tol ||
              t.lo.x > q.hi.x + q.tol || t.lo.y > q.hi.y + q.tol || t.lo.z > q.hi.z + q.tol)
            continue;
          const double area_t = 0.5 * norm(cross(m.nodes[t.n[1]] - m.nodes[t.n[0]], m.nodes[t.n[2]] - m.nodes[t.n[0]]));
          const double area_q = 0.5 * norm(cross(m.nodes[q.n[2]] - m.nodes[q.n[0]], m.nodes[q.n[3]] - m.nodes[q.n[1]]));
          // Overlaps thinner than the tolerance are roundoff along a shared edge, not contact.
          const double min_area = 4.0 * opt.relative_tolerance * std::min(area_t, area_q);
          if (coplanar_overlap(t, q, m) > min_area) hits[c].push_back({q.group, t.group});
        }
      }
    });
    for (const auto& h : hits)
      for (const auto& [qg, tg] : h)
        if (touch_tri[qg] == kNone) touch_tri[qg] = tg, touch_kind[qg] = 1;
  }

  for (std::size_t i = 0; i < ng; ++i) {
    if (touch_tri[i] == kNone) continue;
    Raw r{elem_of(first_src[i]), elem_of(first_src[touch_tri[i]])};
    r.face = static_cast<std::uint32_t>(i);
    r.face2 = touch_tri[i];
    r.kind = touch_kind[i];
    R[rule(CheckRule::QuadTouchesTriangles)].push_back(r);
  }

  // Quadratic meshes: every element on an edge must use the same mid-edge node (-1 = linear).
  if (std::any_of(m.blocks.begin(), m.blocks.end(), [](const ElementBlock& b) { return is_quadratic(b.type) && b.size(); })) {
    struct EdgeUse {
      std::int32_t a, b, mid;
      std::int64_t elem;
    };
    std::vector<EdgeUse> uses;
    for_each_element(m, [&](ElemRef r, std::span<const std::int32_t> nodes, ElemType t) {
      const auto& edges = element_table(t).edges;
      const int nc = corners_per_element(t);
      for (std::size_t k = 0; k < edges.size(); ++k) {
        std::int32_t a = nodes[edges[k][0]], b = nodes[edges[k][1]];
        if (a > b) std::swap(a, b);
        uses.push_back({a, b, is_quadratic(t) ? nodes[static_cast<std::size_t>(nc) + k] : -1, gid_of(r)});
      }
    });
    std::sort(uses.begin(), uses.end(), [](const EdgeUse& x, const EdgeUse& y) {
      if (x.a != y.a) return x.a < y.a;
      if (x.b != y.b) return x.b < y.b;
      return x.elem < y.elem;
    });
    for (std::size_t s = 0; s < uses.size();) {
      std::size_t t = s;
      while (t < uses.size() && uses[t].a == uses[s].a && uses[t].b == uses[s].b) ++t;
      for (std::size_t i = s + 1; i < t; ++i)
        if (uses[i].mid != uses[s].mid) {
          Raw r{uses[s].elem, uses[i].elem};
          r.a = uses[s].a;
          r.b = uses[s].b;
          r.face = static_cast<std::uint32_t>(uses[s].mid);
          r.face2 = static_cast<std::uint32_t>(uses[i].mid);
          R[rule(CheckRule::MidsideMismatch)].push_back(r);
          break;
        }
      s = t;
    }
  }

  // Counts, then the first examples of each rule with their descriptions.
  auto nodes_str = [](const ElementFace& f) {
    std::string s = "(";
    for (int i = 0; i < f.size; ++i) s += (i ? " " : "") + std::to_string(f.nodes[i]);
    return s + ")";
  };
  auto face_str = [&](std::uint32_t grp) {
    const ElementFace f = face_of(first_src[grp]);
    return fmt::format("{} face S{} {}", f.size == 4 ? "quad" : "triangle", f.local + 1, nodes_str(f));
  };
  for (int k = 0; k < kNumCheckRules; ++k) {
    auto& v = R[k];
    rep.counts[k] = v.size();
    const std::size_t keep = std::min(v.size(), opt.max_examples);
    std::partial_sort(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(keep), v.end(), raw_less);
    for (std::size_t i = 0; i < keep; ++i) {
      const Raw& r = v[i];
      CheckIssue is{static_cast<CheckRule>(k), r.element, r.other, r.node, {}};
      const ElemRef er = m.ref(static_cast<std::size_t>(r.element));
      const char* tname = to_string(m.type(er));
      switch (static_cast<CheckRule>(k)) {
        case CheckRule::Pyramid: is.detail = fmt::format("{} element", tname); break;
        case CheckRule::Inverted: {
          if (r.kind == 1) {
            is.detail = fmt::format("{} folds inside: det J reaches {:.3g} of its largest value although every corner "
                                    "is positive (a solver integrating at Gauss points rejects it)",
                                    tname, r.value);
            break;
          }
          const int corner = element_table(m.type(er)).corner_triples[static_cast<std::size_t>(r.a)].corner;
          is.detail = fmt::format("{} corner {} (node {}) has scaled Jacobian {:.4g}", tname, corner,
                                  m.element(er)[static_cast<std::size_t>(corner)], r.value);
          break;
        }
        case CheckRule::NonmanifoldFace:
          is.detail = fmt::format("{} is used by {} elements", face_str(r.face), static_cast<int>(r.value));
          break;
        case CheckRule::QuadTouchesTriangles:
          is.detail = r.kind == 0
                          ? fmt::format("{} of {} has three of its nodes in a triangle face of element {}",
                                        face_str(r.face), tname, r.other)
                          : fmt::format("{} of {} is overlapped by the coplanar triangle {} of element {}",
                                        face_str(r.face), tname, nodes_str(face_of(first_src[r.face2])), r.other);
          break;
        case CheckRule::QuadSharesThreeNodes:
          is.detail = fmt::format("{} shares exactly three nodes with {} of element {}", face_str(r.face),
                                  face_str(r.face2), r.other);
          break;
        case CheckRule::HangingNode:
          is.detail = r.kind == 0 ? fmt::format("node {} lies inside edge ({} {}) of {} element {}", r.node, r.a,
                                                r.b, tname, r.element)
                                  : fmt::format("node {} lies inside {} of {} element {}", r.node,
                                                face_str(r.face), tname, r.element);
          break;
        case CheckRule::CoincidentNodes:
          is.detail = fmt::format("node {} coincides with node {} (distance {:.3g})", r.node, r.a, r.value);
          break;
        case CheckRule::Orientation:
          is.detail = fmt::format("{} is wound the same way (or its nodes ordered differently) by elements {} and {}",
                                  face_str(r.face), r.element, r.other);
          break;
        case CheckRule::MidsideMismatch: {
          auto mid = [](std::uint32_t v) {
            return v == kNone ? std::string("no mid-edge node (linear)") : "mid-edge node " + std::to_string(v);
          };
          is.detail = fmt::format("edge ({} {}) has {} here but {} in element {}", r.a, r.b, mid(r.face),
                                  mid(r.face2), r.other);
          break;
        }
      }
      rep.issues.push_back(std::move(is));
    }
  }
  return rep;
}

std::string format_check_report(const CheckReport& r) {
  std::string s;
  s += fmt::format("{}: {} nodes, {} elements", r.passed() ? "PASSED" : "FAILED", r.nodes, r.elements);
  if (r.elements == 0) s += " (an empty mesh is no valid result)";
  s += "\n";
  s += fmt::format("conformal: {}   pyramid-free: {}   uninverted: {}\n", r.conformal() ? "yes" : "no",
                   r.count(CheckRule::Pyramid) ? "no" : "yes", r.count(CheckRule::Inverted) ? "no" : "yes");
  s += fmt::format("boundary faces: {} triangles, {} quads; interior faces: {}", r.boundary_triangles,
                   r.boundary_quads, r.interior_faces);
  if (r.unused_nodes) s += fmt::format("; unused nodes: {}", r.unused_nodes);
  s += "\n";
  for (int k = 0; k < kNumCheckRules; ++k)
    s += fmt::format("  {:<24} {}\n", to_string(static_cast<CheckRule>(k)), r.counts[k]);
  if (!r.issues.empty()) {
    s += "first offending elements (ids 0-based, in file order):\n";
    for (const auto& is : r.issues)
      s += fmt::format("  [{}] element {}: {}\n", to_string(is.rule), is.element, is.detail);
  }
  return s;
}

nlohmann::json check_to_json(const CheckReport& r) {
  nlohmann::json j;
  j["passed"] = r.passed();
  j["conformal"] = r.conformal();
  j["nodes"] = r.nodes;
  j["elements"] = r.elements;
  j["unused_nodes"] = r.unused_nodes;
  j["boundary_faces"] = {{"triangles", r.boundary_triangles}, {"quads", r.boundary_quads}};
  j["interior_faces"] = r.interior_faces;
  nlohmann::json c = nlohmann::json::object();
  for (int k = 0; k < kNumCheckRules; ++k) c[to_string(static_cast<CheckRule>(k))] = r.counts[k];
  j["counts"] = std::move(c);
  nlohmann::json issues = nlohmann::json::array();
  for (const auto& is : r.issues) {
    nlohmann::json o{{"rule", to_string(is.rule)}, {"element", is.element}, {"detail", is.detail}};
    if (is.other_element >= 0) o["other_element"] = is.other_element;
    if (is.node >= 0) o["node"] = is.node;
    issues.push_back(std::move(o));
  }
  j["issues"] = std::move(issues);
  return j;
}

}  // namespace hc
