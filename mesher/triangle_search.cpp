#include "mesher/triangle_search.h"

#include <CGAL/AABB_traits.h>
#include <CGAL/AABB_tree.h>
#include <CGAL/AABB_triangle_primitive.h>
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>

#include <algorithm>
#include <cmath>

#include "util/error.h"

namespace hc {

namespace {
using K = CGAL::Exact_predicates_inexact_constructions_kernel;
using Point = K::Point_3;
using Triangle = K::Triangle_3;
using Tree = CGAL::AABB_tree<CGAL::AABB_traits<K, CGAL::AABB_triangle_primitive<K, std::vector<Triangle>::const_iterator>>>;
using Node = CGAL::AABB_node<Tree::AABB_traits>;

Point kp(const Vec3& p) { return {p.x, p.y, p.z}; }

// Pieces of t no longer than len, by halving the longest edge (a sliver of length L and any
// width becomes about 2 L / len pieces, a well-shaped triangle about (L / len)^2).
void bisect(const Point& a, const Point& b, const Point& c, double len2, int depth, std::vector<Triangle>& out) {
  const double ab = CGAL::squared_distance(a, b), bc = CGAL::squared_distance(b, c), ca = CGAL::squared_distance(c, a);
  if (std::max({ab, bc, ca}) <= len2 || depth == 0) {
    out.emplace_back(a, b, c);
    return;
  }
  if (ab >= bc && ab >= ca) {
    const Point m = CGAL::midpoint(a, b);
    bisect(a, m, c, len2, depth - 1, out), bisect(m, b, c, len2, depth - 1, out);
  } else if (bc >= ca) {
    const Point m = CGAL::midpoint(b, c);
    bisect(a, b, m, len2, depth - 1, out), bisect(a, m, c, len2, depth - 1, out);
  } else {
    const Point m = CGAL::midpoint(c, a);
    bisect(a, b, m, len2, depth - 1, out), bisect(m, b, c, len2, depth - 1, out);
  }
}

}  // namespace

struct TriangleSearch::Impl {
  std::vector<Triangle> tris;    // the input triangles
  std::vector<Triangle> pieces;  // the tree's primitives
  std::vector<std::uint32_t> owner;
  std::vector<CGAL::Bbox_3> piece_box;
  Tree tree;
  double eps = 0;  // box slack: the pieces' midpoints are rounded, so they cover their triangle only up to this

  std::size_t index(const Tree::Primitive& p) const { return static_cast<std::size_t>(p.id() - pieces.cbegin()); }

  // Distance from q to a box, less the slack (0 inside).
  double box_distance(const Point& q, const CGAL::Bbox_3& b) const {
    double d2 = 0;
    for (int k = 0; k < 3; ++k) {
      const double x = q[k], d = std::max({b.min(k) - x, x - b.max(k), 0.0});
      d2 += d * d;
    }
    return std::max(std::sqrt(d2) - eps, 0.0);
  }
};

namespace {

class ClosestTraits {
 public:
  ClosestTraits(const TriangleSearch::Impl& s, const Point& q, std::uint32_t start) : s_(s), tri_(start) {
    best_ = K().construct_projected_point_3_object()(s.tris[start], q);
    d_ = std::sqrt(CGAL::squared_distance(q, best_));
  }
  bool go_further() const { return true; }
  void intersection(const Point& q, const Tree::Primitive& p) {
    const std::size_t i = s_.index(p);
    const std::uint32_t t = s_.owner[i];
    if (t == tri_ || !opens(s_.box_distance(q, s_.piece_box[i]))) return;
    const Point c = K().construct_projected_point_3_object()(s_.tris[t], q);
    if (K().compare_distance_3_object()(q, c, best_) == CGAL::SMALLER)
      best_ = c, tri_ = t, d_ = std::sqrt(CGAL::squared_distance(q, c));
  }
  bool do_intersect(const Point& q, const Node& n) const { return opens(s_.box_distance(q, n.bbox())); }
  const Point& point() const { return best_; }
  std::uint32_t triangle() const { return tri_; }

 private:
  // The relative slack covers the rounding of d_: a box is opened whenever it might hold a
  // point the exact comparison finds nearer.
  bool opens(double box_d) const { return box_d <= d_ * (1 + 1e-9); }
  const TriangleSearch::Impl& s_;
  Point best_;
  std::uint32_t tri_;
  double d_ = 0;
};

class NearTraits {
 public:
  NearTraits(const TriangleSearch::Impl& s, const CGAL::Bbox_3& box, std::vector<std::uint32_t>& out)
      : s_(s), box_(box.xmin() - s.eps, box.ymin() - s.eps, box.zmin() - s.eps, box.xmax() + s.eps, box.ymax() + s.eps,
                    box.zmax() + s.eps),
        out_(out) {}
  bool go_further() const { return true; }
  void intersection(const Point&, const Tree::Primitive& p) {
    const std::size_t i = s_.index(p);
    if (CGAL::do_overlap(box_, s_.piece_box[i])) out_.push_back(s_.owner[i]);
  }
  bool do_intersect(const Point&, const Node& n) const { return CGAL::do_overlap(box_, n.bbox()); }

 private:
  const TriangleSearch::Impl& s_;
  CGAL::Bbox_3 box_;
  std::vector<std::uint32_t>& out_;
};

}  // namespace

TriangleSearch::TriangleSearch(const Surface& s, double piece_length) : impl_(std::make_unique<Impl>()) {
  if (s.triangles.empty()) throw Error(ErrorKind::Internal, "TriangleSearch needs triangles");
  if (!(piece_length > 0)) throw Error(ErrorKind::Internal, "TriangleSearch needs a positive piece length");
  Impl& m = *impl_;
  double extent = 0;
  for (const Vec3& p : s.vertices) extent = std::max({extent, std::abs(p.x), std::abs(p.y), std::abs(p.z)});
  m.eps = 1e-12 * (extent + piece_length);
  // About 4 A / len^2 + 2 L / len pieces for triangles of area A and longest edge L: the length
  // is raised where that would pass a few hundred thousand (a tiny length asked for a large
  // surface), which only makes the queries slower.
  {
    double area = 0, longest = 0;
    for (const auto& t : s.triangles) {
      const Vec3 &a = s.vertices[static_cast<std::size_t>(t[0])], &b = s.vertices[static_cast<std::size_t>(t[1])],
                 &c = s.vertices[static_cast<std::size_t>(t[2])];
      area += 0.5 * norm(cross(b - a, c - a));
      longest += std::max({norm(b - a), norm(c - b), norm(a - c)});
    }
    constexpr double kMaxPieces = 3e5;
    const double estimate = 4 * area / (piece_length * piece_length) + 2 * longest / piece_length;
    if (estimate > kMaxPieces) piece_length *= std::sqrt(estimate / kMaxPieces);
  }
  m.tris.reserve(s.triangles.size());
  for (const auto& t : s.triangles) {
    const Point a = kp(s.vertices[static_cast<std::size_t>(t[0])]), b = kp(s.vertices[static_cast<std::size_t>(t[1])]),
                c = kp(s.vertices[static_cast<std::size_t>(t[2])]);
    const std::size_t first = m.pieces.size();
    // 24 halvings: 2^12 along each side at most, whatever the ratio to piece_length.
    bisect(a, b, c, piece_length * piece_length, 24, m.pieces);
    m.owner.resize(m.pieces.size(), static_cast<std::uint32_t>(m.tris.size()));
    for (std::size_t i = first; i < m.pieces.size(); ++i) m.piece_box.push_back(m.pieces[i].bbox());
    m.tris.emplace_back(a, b, c);
  }
  m.tree.insert(m.pieces.cbegin(), m.pieces.cend());
  m.tree.build();
  m.tree.accelerate_distance_queries();
}

TriangleSearch::~TriangleSearch() = default;

TriangleSearch::Hit TriangleSearch::closest(const Vec3& p, std::int64_t hint) const {
  const Impl& m = *impl_;
  const Point q = kp(p);
  // The hint's triangle or that of the nearest piece corner, whichever projects nearer.
  std::uint32_t start = m.owner[m.index(m.tree.best_hint(q).second)];
  if (hint >= 0 && static_cast<std::uint32_t>(hint) != start && static_cast<std::size_t>(hint) < m.tris.size()) {
    const Point a = K().construct_projected_point_3_object()(m.tris[static_cast<std::size_t>(hint)], q);
    const Point b = K().construct_projected_point_3_object()(m.tris[start], q);
    if (K().compare_distance_3_object()(q, a, b) != CGAL::LARGER) start = static_cast<std::uint32_t>(hint);
  }
  ClosestTraits t(m, q, start);
  m.tree.traversal(q, t);
  const Point& c = t.point();
  return {{c.x(), c.y(), c.z()}, t.triangle()};
}

void TriangleSearch::near(const Vec3& lo, const Vec3& hi, std::vector<std::uint32_t>& out) const {
  out.clear();
  NearTraits t(*impl_, CGAL::Bbox_3(lo.x, lo.y, lo.z, hi.x, hi.y, hi.z), out);
  impl_->tree.traversal(kp(lo), t);
  std::sort(out.begin(), out.end());
  out.erase(std::unique(out.begin(), out.end()), out.end());
}

std::size_t TriangleSearch::triangles() const { return impl_->tris.size(); }
std::size_t TriangleSearch::pieces() const { return impl_->pieces.size(); }

}  // namespace hc
