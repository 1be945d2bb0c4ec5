#include "mesh/topology.h"

#include <algorithm>

#include "mesh/element_tables.h"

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
  FaceGroups g;
  g.faces = element_faces(m);
  std::vector<FaceKey> keys(g.faces.size());
  std::vector<std::uint32_t> order(g.faces.size());
  for (std::size_t i = 0; i < g.faces.size(); ++i) {
    keys[i] = face_key(g.faces[i]);
    order[i] = static_cast<std::uint32_t>(i);
  }
  // Ties broken by position so that the grouping is deterministic.
  std::sort(order.begin(), order.end(), [&](std::uint32_t a, std::uint32_t b) {
    return keys[a] != keys[b] ? keys[a] < keys[b] : a < b;
  });
  std::vector<ElementFace> sorted(g.faces.size());
  for (std::size_t i = 0; i < order.size(); ++i) sorted[i] = g.faces[order[i]];
  for (std::size_t i = 0; i < order.size(); ++i)
    if (i == 0 || keys[order[i]] != keys[order[i - 1]]) g.group_begin.push_back(static_cast<std::uint32_t>(i));
  g.group_begin.push_back(static_cast<std::uint32_t>(order.size()));
  g.faces = std::move(sorted);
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
