#include "mesh/topology.h"

#include <algorithm>

#include "mesh/element_tables.h"
#include "util/error.h"

namespace hc {

FaceKey face_key(const ElementFace& f) {
  FaceKey k{f.nodes[0], f.nodes[1], f.nodes[2], f.size == 4 ? f.nodes[3] : -1};
  // Insertion sort of 3 or 4 ids (std::sort here trips a GCC 12 false -Warray-bounds).
  for (int i = 1; i < f.size; ++i)
    for (int j = i; j > 0 && k[j - 1] > k[j]; --j) std::swap(k[j - 1], k[j]);
  return k;
}

std::vector<ElementFace> element_faces(const Mesh& m) {
  std::vector<ElementFace> out;
  std::size_t total = 0;
  for (const auto& b : m.blocks) total += b.size() * element_table(b.type).faces.size();
  out.reserve(total);
  for_each_element(m, [&](ElemRef r, std::span<const std::int32_t> nodes, ElemType t) {
    const auto& faces = element_table(t).faces;
    for (std::size_t f = 0; f < faces.size(); ++f) {
      ElementFace ef;
      ef.elem = r;
      ef.local = static_cast<std::uint8_t>(f);
      ef.size = faces[f].size;
      ef.nodes = {-1, -1, -1, -1};
      for (int i = 0; i < ef.size; ++i) ef.nodes[i] = nodes[faces[f].v[i]];
      out.push_back(ef);
    }
  });
  return out;
}

FaceGroups group_faces(const Mesh& m) {
  // Keys and a compact source (block, element, local face) first, the ElementFaces only once
  // in sorted order: on a million elements memory traffic, not comparisons, is the cost.
  std::size_t n = 0;
  for (const auto& b : m.blocks) n += b.size() * element_table(b.type).faces.size();
  std::vector<FaceKey> keys;
  std::vector<std::uint64_t> src;  // block << 56 | element << 8 | local
  keys.reserve(n);
  src.reserve(n);
  std::int32_t max_node = -1;
  for_each_element(m, [&](ElemRef r, std::span<const std::int32_t> nodes, ElemType t) {
    const auto& faces = element_table(t).faces;
    for (std::size_t f = 0; f < faces.size(); ++f) {
      ElementFace ef;
      ef.size = faces[f].size;
      ef.nodes = {-1, -1, -1, -1};
      for (int i = 0; i < ef.size; ++i) ef.nodes[i] = nodes[faces[f].v[i]];
      keys.push_back(face_key(ef));
      if (keys.back()[0] < 0) throw Error(ErrorKind::Internal, "group_faces: negative node id");
      max_node = std::max(max_node, keys.back()[0]);
      src.push_back(std::uint64_t{r.block} << 56 | std::uint64_t{r.index} << 8 | f);
    }
  });
  // Lexicographic order of (key, position) in linear time: a stable counting sort on the
  // smallest node key[0], then the few faces of each bucket sorted by their whole key.
  std::vector<std::uint32_t> start(static_cast<std::size_t>(max_node) + 2, 0);
  for (const auto& k : keys) ++start[static_cast<std::size_t>(k[0]) + 1];
  for (std::size_t i = 1; i < start.size(); ++i) start[i] += start[i - 1];
  std::vector<std::uint32_t> order(n);
  {
    std::vector<std::uint32_t> fill(start.begin(), start.end() - 1);
    for (std::size_t i = 0; i < n; ++i) order[fill[static_cast<std::size_t>(keys[i][0])]++] = static_cast<std::uint32_t>(i);
  }
  auto same = [&](std::uint32_t a, std::uint32_t c) {
    return keys[a][1] == keys[c][1] && keys[a][2] == keys[c][2] && keys[a][3] == keys[c][3];
  };
  for (std::size_t b = 0; b + 1 < start.size(); ++b)
    std::sort(order.begin() + start[b], order.begin() + start[b + 1], [&](std::uint32_t a, std::uint32_t c) {
      const FaceKey &x = keys[a], &y = keys[c];  // x[0] == y[0] inside a bucket
      if (x[1] != y[1]) return x[1] < y[1];
      if (x[2] != y[2]) return x[2] < y[2];
      if (x[3] != y[3]) return x[3] < y[3];
      return a < c;
    });
  FaceGroups g;
  g.faces.reserve(n);
  for (std::size_t i = 0; i < n; ++i) {
    const std::uint64_t s = src[order[i]];
    ElementFace ef;
    ef.elem = ElemRef{static_cast<std::uint32_t>(s >> 56), static_cast<std::uint32_t>((s >> 8) & 0xFFFFFFFFFFFFull)};
    ef.local = static_cast<std::uint8_t>(s & 0xFF);
    const LocalFace& lf = element_table(m.type(ef.elem)).faces[ef.local];
    const auto nodes = m.element(ef.elem);
    ef.size = lf.size;
    ef.nodes = {-1, -1, -1, -1};
    for (int k = 0; k < ef.size; ++k) ef.nodes[k] = nodes[lf.v[k]];
    g.faces.push_back(ef);
    if (i == 0 || keys[order[i]][0] != keys[order[i - 1]][0] || !same(order[i], order[i - 1])) g.group_begin.push_back(static_cast<std::uint32_t>(i));
  }
  g.group_begin.push_back(static_cast<std::uint32_t>(n));
  return g;
}

std::vector<ElementFace> boundary_faces(const Mesh& m) {
  const FaceGroups g = group_faces(m);
  std::vector<ElementFace> out;
  for (std::size_t i = 0; i < g.num_groups(); ++i)
    if (g.group_begin[i + 1] - g.group_begin[i] == 1) out.push_back(g.faces[g.group_begin[i]]);
  return out;
}

std::vector<std::array<std::int32_t, 2>> unique_edges(const Mesh& m) {
  std::vector<std::array<std::int32_t, 2>> edges;
  for_each_element(m, [&](ElemRef, std::span<const std::int32_t> nodes, ElemType t) {
    for (const auto& e : element_table(t).edges) {
      std::int32_t a = nodes[e[0]], b = nodes[e[1]];
      if (a > b) std::swap(a, b);
      edges.push_back({a, b});
    }
  });
  std::sort(edges.begin(), edges.end());
  edges.erase(std::unique(edges.begin(), edges.end()), edges.end());
  return edges;
}

std::vector<std::vector<std::int64_t>> face_neighbours(const Mesh& m) {
  std::vector<std::vector<std::int64_t>> nb(m.num_elements());
  std::size_t gid = 0;
  for (const auto& b : m.blocks)
    for (std::size_t i = 0; i < b.size(); ++i) nb[gid++].assign(element_table(b.type).faces.size(), -1);
  const FaceGroups g = group_faces(m);
  for (std::size_t i = 0; i < g.num_groups(); ++i) {
    if (g.group_begin[i + 1] - g.group_begin[i] != 2) continue;
    const ElementFace& a = g.faces[g.group_begin[i]];
    const ElementFace& c = g.faces[g.group_begin[i] + 1];
    const auto ga = m.global_id(a.elem), gc = m.global_id(c.elem);
    nb[ga][a.local] = static_cast<std::int64_t>(gc);
    nb[gc][c.local] = static_cast<std::int64_t>(ga);
  }
  return nb;
}

std::vector<std::vector<std::uint32_t>> node_to_elements(const Mesh& m) {
  std::vector<std::vector<std::uint32_t>> out(m.nodes.size());
  std::uint32_t gid = 0;
  for_each_element(m, [&](ElemRef, std::span<const std::int32_t> nodes, ElemType t) {
    const int nc = corners_per_element(t);
    for (int i = 0; i < nc; ++i) out[static_cast<std::size_t>(nodes[i])].push_back(gid);
    ++gid;
  });
  return out;
}

}  // namespace hc
