// Closest-point and box queries on a set of triangles that may be long and thin (CAD STL
// files span a whole cylinder or face with a few slivers). A bounding-volume tree over such
// triangles is slow: their boxes overlap almost everywhere, so a query opens most of them (on
// pillow_block_prt2, 87 of 1,032 triangles projected per closest-point query). Here the tree
// holds small pieces of the triangles (longest-edge bisection down to a given length) and
// every piece answers for its whole triangle: a query opens the few pieces near it and projects
// onto their triangles, so the answers are those for the triangles themselves.
#pragma once

#include <cstdint>
#include <memory>
#include <vector>

#include "mesh/mesh.h"

namespace hc {

class TriangleSearch {
 public:
  // piece_length: the longest edge of a piece (about the spacing of the queries; > 0).
  TriangleSearch(const Surface& s, double piece_length);
  ~TriangleSearch();
  TriangleSearch(const TriangleSearch&) = delete;
  TriangleSearch& operator=(const TriangleSearch&) = delete;

  struct Hit {
    Vec3 point;
    std::uint32_t triangle;
  };
  // The closest point of the triangles to p: the projection onto the triangle whose distance
  // compares smallest (exact comparisons; any one of them on exact ties). hint, when >= 0, is
  // a triangle near p (e.g. the answer for a nearby query): the search may start there.
  Hit closest(const Vec3& p, std::int64_t hint = -1) const;
  // Triangles with a piece whose bounding box meets the box [lo, hi], ascending, each once:
  // every triangle meeting the box is among them.
  void near(const Vec3& lo, const Vec3& hi, std::vector<std::uint32_t>& out) const;
  std::size_t triangles() const;
  std::size_t pieces() const;

  struct Impl;  // defined in the .cpp (keeps CGAL out of this header)

 private:
  std::unique_ptr<Impl> impl_;
};

}  // namespace hc
