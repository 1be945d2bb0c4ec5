#include "visible_faces.h"

#include <algorithm>
#include <limits>

#include "mesh/element_tables.h"
#include "util/error.h"

namespace hc {

namespace {
// A face's node set without its smallest node (that one is the bucket).
struct Entry {
  std::array<std::int32_t, 3> rest;
  FaceUse use;
};

template <class F>
void for_each_face_key(const Mesh& m, F&& f) {
  std::uint32_t gid = 0;
  for (const auto& blk : m.blocks) {
    const auto& faces = element_table(blk.type).faces;
    const std::size_t n = blk.size();
    for (std::size_t i = 0; i < n; ++i, ++gid) {
      const auto nodes = blk.element(i);
      for (std::size_t lf = 0; lf < faces.size(); ++lf) {
        std::array<std::int32_t, 4> k{-1, -1, -1, std::numeric_limits<std::int32_t>::max()};
        for (int c = 0; c < faces[lf].size; ++c) k[c] = nodes[faces[lf].v[c]];
        // Triangles pad with INT_MAX so that the smallest node stays first after sorting.
        for (int a = 1; a < 4; ++a)
          for (int b = a; b > 0 && k[b - 1] > k[b]; --b) std::swap(k[b - 1], k[b]);
        f(k, FaceUse{gid, static_cast<std::uint8_t>(lf)});
      }
    }
  }
}
}  // namespace

FaceTable build_face_table(const Mesh& m) {
  std::size_t total = 0;
  for (const auto& b : m.blocks) total += b.size() * element_table(b.type).faces.size();
  if (m.num_elements() >= std::numeric_limits<std::uint32_t>::max() || total >= std::numeric_limits<std::uint32_t>::max())
    throw Error(ErrorKind::BadInput, "mesh too large for the viewer (over 4 billion element faces)");
  const std::size_t nn = m.nodes.size();
  std::vector<std::uint32_t> start(nn + 1, 0);
  for_each_face_key(m, [&](const std::array<std::int32_t, 4>& k, FaceUse) {
    if (k[0] < 0 || std::size_t(k[0]) >= nn)
      throw Error(ErrorKind::BadInput, "element refers to a node that does not exist");
    ++start[k[0] + 1];
  });
  for (std::size_t i = 0; i < nn; ++i) start[i + 1] += start[i];
  std::vector<Entry> entries(total);
  {
    std::vector<std::uint32_t> fill(start.begin(), start.end() - 1);
    for_each_face_key(m, [&](const std::array<std::int32_t, 4>& k, FaceUse u) {
      entries[fill[k[0]]++] = Entry{{k[1], k[2], k[3]}, u};
    });
  }
  FaceTable t;
  t.uses.reserve(total);
  t.group_begin.reserve(total / 2 + 2);
  for (std::size_t v = 0; v < nn; ++v) {
    const auto b = entries.begin() + start[v], e = entries.begin() + start[v + 1];
    // Buckets hold the few faces around one node: an insertion sort is fastest here. Ties keep
    // element order, so the table is deterministic.
    for (auto i = b; i != e; ++i)
      for (auto j = i; j != b && (j - 1)->rest > j->rest; --j) std::swap(*(j - 1), *j);
    for (auto i = b; i != e; ++i) {
      if (i == b || (i - 1)->rest != i->rest) t.group_begin.push_back(static_cast<std::uint32_t>(t.uses.size()));
      t.uses.push_back(i->use);
    }
  }
  t.group_begin.push_back(static_cast<std::uint32_t>(t.uses.size()));
  return t;
}

std::vector<FaceUse> visible_faces(const FaceTable& t, std::span<const std::uint8_t> keep) {
  std::vector<FaceUse> out;
  const std::size_t ng = t.num_groups();
  for (std::size_t g = 0; g < ng; ++g) {
    int kept = 0;
    FaceUse last{};
    for (std::uint32_t i = t.group_begin[g]; i < t.group_begin[g + 1]; ++i)
      if (keep[t.uses[i].elem]) {
        ++kept;
        last = t.uses[i];
      }
    if (kept == 1) out.push_back(last);
  }
  return out;
}

}  // namespace hc
