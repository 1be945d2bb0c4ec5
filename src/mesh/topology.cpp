#include "mesh/topology.h"

#include <algorithm>
#include <atomic>

#include "mesh/element_tables.h"
#include "util/error.h"
#include "util/parallel_chunks.h"

namespace hc {

FaceKey face_key(const ElementFace& f) {
  FaceKey k{f.nodes[0], f.nodes[1], f.nodes[2], f.size == 4 ? f.nodes[3] : -1};
  // Insertion sort of 3 or 4 ids (std::sort here trips a GCC 12 false -Warray-bounds).
  for (int i = 1; i < f.size; ++i)
    for (int j = i; j > 0 && k[j - 1] > k[j]; --j) std::swap(k[j - 1], k[j]);
  return k;
}

ElementFace element_face(const Mesh& m, ElemRef e, std::uint8_t local) {
  const LocalFace& lf = element_table(m.type(e)).faces[local];
  const auto nodes = m.element(e);
  ElementFace ef;
  ef.elem = e;
  ef.local = local;
  ef.size = lf.size;
  ef.nodes = {-1, -1, -1, -1};
  for (int k = 0; k < ef.size; ++k) ef.nodes[static_cast<std::size_t>(k)] = nodes[lf.v[static_cast<std::size_t>(k)]];
  return ef;
}

std::vector<ElementFace> element_faces(const Mesh& m) {
  std::vector<ElementFace> out;
  std::size_t total = 0;
  for (const auto& b : m.blocks) total += b.size() * element_table(b.type).faces.size();
  out.reserve(total);
  for_each_element(m, [&](ElemRef r, std::span<const std::int32_t>, ElemType t) {
    for (std::size_t f = 0; f < element_table(t).faces.size(); ++f) out.push_back(element_face(m, r, static_cast<std::uint8_t>(f)));
  });
  return out;
}

namespace {

// A face's key and where it comes from: block << 56 | element << 8 | local face, which grows
// with the position in element order.
struct FaceRec {
  FaceKey key;
  std::uint64_t src;
};

// Every element face, sorted by (key, position). On a million elements memory traffic, not
// comparisons, is the cost: the records are filed straight into buckets by their smallest node,
// so each bucket's few faces lie together when they are sorted by the rest of the key. Filing
// runs on every core in any order: every bucket is then sorted by a total order.
std::vector<FaceRec> sorted_faces(const Mesh& m) {
  std::int32_t max_node = -1;
  for (const auto& blk : m.blocks)
    for (const std::int32_t v : blk.conn) {
      if (v < 0) throw Error(ErrorKind::Internal, "group_faces: negative node id");
      max_node = std::max(max_node, v);
    }
  struct Task {
    std::uint32_t block;
    std::size_t begin, end;
  };
  std::vector<Task> tasks;
  for (std::uint32_t b = 0; b < m.blocks.size(); ++b)
    for (std::size_t lo = 0, n = m.blocks[b].size(); lo < n; lo += 8192) tasks.push_back({b, lo, std::min(n, lo + 8192)});
  const auto for_each_face = [&](auto&& f) {
    parallel_chunks(tasks.size(), 1, [&](std::size_t ti, std::size_t, std::size_t) {
      const Task& t = tasks[ti];
      const std::size_t nf = element_table(m.blocks[t.block].type).faces.size();
      for (std::size_t i = t.begin; i < t.end; ++i)
        for (std::size_t lf = 0; lf < nf; ++lf) {
          const ElementFace ef = element_face(m, {t.block, static_cast<std::uint32_t>(i)}, static_cast<std::uint8_t>(lf));
          f(FaceRec{face_key(ef), std::uint64_t{t.block} << 56 | std::uint64_t{i} << 8 | lf});
        }
    });
  };
  const auto bump = [](std::uint32_t& c) { return std::atomic_ref<std::uint32_t>(c).fetch_add(1, std::memory_order_relaxed); };
  std::vector<std::uint32_t> start(static_cast<std::size_t>(max_node) + 2, 0);
  for_each_face([&](const FaceRec& r) { bump(start[static_cast<std::size_t>(r.key[0]) + 1]); });
  for (std::size_t i = 1; i < start.size(); ++i) start[i] += start[i - 1];
  std::vector<FaceRec> sorted(start.back());
  {
    std::vector<std::uint32_t> fill(start.begin(), start.end() - 1);
    for_each_face([&](const FaceRec& r) { sorted[bump(fill[static_cast<std::size_t>(r.key[0])])] = r; });
  }
  // Each bucket alone (on every core: the order within a bucket is total).
  parallel_chunks(start.size() - 1, 4096, [&](std::size_t, std::size_t lo, std::size_t hi) {
    for (std::size_t b = lo; b < hi; ++b)
      std::sort(sorted.begin() + start[b], sorted.begin() + start[b + 1], [](const FaceRec& x, const FaceRec& y) {
        // x.key[0] == y.key[0] inside a bucket
        if (x.key[1] != y.key[1]) return x.key[1] < y.key[1];
        if (x.key[2] != y.key[2]) return x.key[2] < y.key[2];
        if (x.key[3] != y.key[3]) return x.key[3] < y.key[3];
        return x.src < y.src;
      });
  });
  return sorted;
}

ElementFace face_of(const Mesh& m, std::uint64_t s) {
  return element_face(m, ElemRef{static_cast<std::uint32_t>(s >> 56), static_cast<std::uint32_t>((s >> 8) & 0xFFFFFFFFFFFFull)},
                      static_cast<std::uint8_t>(s & 0xFF));
}

}  // namespace

FaceGroups group_faces(const Mesh& m) {
  const std::vector<FaceRec> recs = sorted_faces(m);
  FaceGroups g;
  g.faces.resize(recs.size());
  parallel_chunks(recs.size(), 16384, [&](std::size_t, std::size_t lo, std::size_t hi) {
    for (std::size_t i = lo; i < hi; ++i) g.faces[i] = face_of(m, recs[i].src);
  });
  for (std::size_t i = 0; i < recs.size(); ++i)
    if (i == 0 || recs[i].key != recs[i - 1].key) g.group_begin.push_back(static_cast<std::uint32_t>(i));
  g.group_begin.push_back(static_cast<std::uint32_t>(recs.size()));
  return g;
}

std::vector<ElementFace> boundary_faces(const Mesh& m) {
  const std::vector<FaceRec> recs = sorted_faces(m);
  // The faces no other face shares, per chunk on every core, merged in order.
  constexpr std::size_t kChunk = 65536;
  std::vector<std::vector<ElementFace>> parts(num_chunks(recs.size(), kChunk));
  parallel_chunks(recs.size(), kChunk, [&](std::size_t c, std::size_t lo, std::size_t hi) {
    for (std::size_t i = lo; i < hi; ++i)
      if ((i == 0 || recs[i].key != recs[i - 1].key) && (i + 1 == recs.size() || recs[i].key != recs[i + 1].key))
        parts[c].push_back(face_of(m, recs[i].src));
  });
  std::vector<ElementFace> out;
  for (const auto& p : parts) out.insert(out.end(), p.begin(), p.end());
  return out;
}

std::vector<std::array<std::int32_t, 2>> unique_edges(const Mesh& m) {
  // Bucketed by the smaller end (a counting sort), then each bucket's other ends sorted and
  // deduplicated: the same order as sorting all pairs, without sorting them all.
  std::size_t n = 0;
  for (const auto& b : m.blocks) n += b.size() * element_table(b.type).edges.size();
  std::vector<std::array<std::int32_t, 2>> all;
  all.reserve(n);
  std::int32_t max_node = -1;
  for_each_element(m, [&](ElemRef, std::span<const std::int32_t> nodes, ElemType t) {
    for (const auto& e : element_table(t).edges) {
      std::int32_t a = nodes[e[0]], b = nodes[e[1]];
      if (a > b) std::swap(a, b);
      all.push_back({a, b});
      max_node = std::max(max_node, b);
    }
  });
  std::vector<std::uint32_t> start(static_cast<std::size_t>(max_node) + 2, 0);
  for (const auto& e : all) ++start[static_cast<std::size_t>(e[0]) + 1];
  for (std::size_t i = 1; i < start.size(); ++i) start[i] += start[i - 1];
  std::vector<std::int32_t> other(all.size());
  {
    std::vector<std::uint32_t> fill(start.begin(), start.end() - 1);
    for (const auto& e : all) other[fill[static_cast<std::size_t>(e[0])]++] = e[1];
  }
  parallel_chunks(start.size() - 1, 4096, [&](std::size_t, std::size_t lo, std::size_t hi) {
    for (std::size_t a = lo; a < hi; ++a) std::sort(other.begin() + start[a], other.begin() + start[a + 1]);
  });
  std::vector<std::array<std::int32_t, 2>> edges;
  edges.reserve(all.size() / 2);
  for (std::size_t a = 0; a + 1 < start.size(); ++a) {
    const auto b = other.begin() + start[a], e = other.begin() + start[a + 1];
    for (auto it = b; it != e; ++it)
      if (it == b || *it != *(it - 1)) edges.push_back({static_cast<std::int32_t>(a), *it});
  }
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
  {
    // Each list allocated once at its size instead of grown.
    std::vector<std::uint32_t> count(m.nodes.size(), 0);
    for_each_element(m, [&](ElemRef, std::span<const std::int32_t> nodes, ElemType t) {
      for (int i = 0, nc = corners_per_element(t); i < nc; ++i) ++count[static_cast<std::size_t>(nodes[i])];
    });
    for (std::size_t v = 0; v < out.size(); ++v) out[v].reserve(count[v]);
  }
  std::uint32_t gid = 0;
  for_each_element(m, [&](ElemRef, std::span<const std::int32_t> nodes, ElemType t) {
    const int nc = corners_per_element(t);
    for (int i = 0; i < nc; ++i) out[static_cast<std::size_t>(nodes[i])].push_back(gid);
    ++gid;
  });
  return out;
}

}  // namespace hc
