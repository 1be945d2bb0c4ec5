#include "recombine_hexes.h"

#include <algorithm>

#include "flat_hash.h"
#include "mesh/topology.h"
#include "util/parallel_chunks.h"

namespace hc {

namespace {

struct Quad {
  std::array<std::int32_t, 4> v;  // cyclic; v[0]-v[2] is the mesh diagonal
};

double corner_sj(const std::span<const Vec3> x, std::int32_t o, std::int32_t a, std::int32_t b, std::int32_t c) {
  const Vec3 p = x[static_cast<std::size_t>(o)];
  const Vec3 u = x[static_cast<std::size_t>(a)] - p, v = x[static_cast<std::size_t>(b)] - p,
             w = x[static_cast<std::size_t>(c)] - p;
  const double l = norm(u) * norm(v) * norm(w);
  return l > 0 ? triple(u, v, w) / l : -1.0;
}

// CSR of ids grouped by a 64-bit key.
struct Grouped {
  std::vector<std::uint64_t> keys;
  std::vector<std::uint32_t> begin;
  std::vector<std::int32_t> ids;
};

Grouped group_by_key(std::vector<std::pair<std::uint64_t, std::int32_t>>& kv) {
  std::sort(kv.begin(), kv.end());
  Grouped g;
  g.ids.reserve(kv.size());
  for (std::size_t i = 0; i < kv.size(); ++i) {
    if (i == 0 || kv[i].first != kv[i - 1].first) {
      g.keys.push_back(kv[i].first);
      g.begin.push_back(static_cast<std::uint32_t>(i));
    }
    g.ids.push_back(kv[i].second);
  }
  g.begin.push_back(static_cast<std::uint32_t>(kv.size()));
  return g;
}

}  // namespace

std::vector<Candidate> find_hex_candidates(const TetAdjacency& adj, const ShapeLimits& lim) {
  const auto& x = adj.xyz;
  // 1. Edges -> triangles.
  std::vector<std::pair<std::uint64_t, std::int32_t>> kv;
  kv.reserve(adj.tri_nodes.size() * 3);
  for (std::size_t t = 0; t < adj.tri_nodes.size(); ++t) {
    const auto& n = adj.tri_nodes[t];
    for (int i = 0; i < 3; ++i)
      kv.emplace_back(edge_key(n[static_cast<std::size_t>(i)], n[static_cast<std::size_t>((i + 1) % 3)]),
                      static_cast<std::int32_t>(t));
  }
  const Grouped edge_tris = group_by_key(kv);

  // 2. Candidate quads: two triangles around one edge, well shaped.
  std::vector<Quad> quads;
  for (std::size_t g = 0; g + 1 < edge_tris.begin.size(); ++g) {
    const auto a = static_cast<std::int32_t>(edge_tris.keys[g] >> 32), c = static_cast<std::int32_t>(edge_tris.keys[g] & 0xffffffffu);
    const std::uint32_t b0 = edge_tris.begin[g], b1 = edge_tris.begin[g + 1];
    for (std::uint32_t i = b0; i < b1; ++i)
      for (std::uint32_t j = i + 1; j < b1; ++j) {
        auto third = [&](std::int32_t tri) {
          for (std::int32_t n : adj.tri_nodes[static_cast<std::size_t>(tri)])
            if (n != a && n != c) return n;
          return -1;
        };
        const std::int32_t b = third(edge_tris.ids[i]), d = third(edge_tris.ids[j]);
        if (quad_shape_ok(x[static_cast<std::size_t>(a)], x[static_cast<std::size_t>(b)], x[static_cast<std::size_t>(c)],
                          x[static_cast<std::size_t>(d)], lim))
          quads.push_back({{a, b, c, d}});  // the test is the same for either direction
      }
  }
  // 3. Quads by edge (edge ids are the triangle-edge groups) and by node set.
  const std::size_t nedges = edge_tris.keys.size();
  std::vector<std::array<std::int32_t, 4>> quad_edges(quads.size());
  std::vector<std::uint32_t> eq_begin(nedges + 1, 0);
  for (std::size_t q = 0; q < quads.size(); ++q)
    for (int i = 0; i < 4; ++i) {
      const std::uint64_t k = edge_key(quads[q].v[static_cast<std::size_t>(i)], quads[q].v[static_cast<std::size_t>((i + 1) % 4)]);
      const auto e = static_cast<std::int32_t>(std::lower_bound(edge_tris.keys.begin(), edge_tris.keys.end(), k) - edge_tris.keys.begin());
      quad_edges[q][static_cast<std::size_t>(i)] = e;
      ++eq_begin[static_cast<std::size_t>(e) + 1];
    }
  for (std::size_t e = 0; e < nedges; ++e) eq_begin[e + 1] += eq_begin[e];
  std::vector<std::int32_t> eq_ids(eq_begin.back());
  {
    std::vector<std::uint32_t> fill(eq_begin.begin(), eq_begin.end() - 1);
    for (std::size_t q = 0; q < quads.size(); ++q)
      for (std::int32_t e : quad_edges[q]) eq_ids[fill[static_cast<std::size_t>(e)]++] = static_cast<std::int32_t>(q);
  }
  const auto quads_on = [&](std::int32_t e) {
    return std::span<const std::int32_t>(eq_ids.data() + eq_begin[static_cast<std::size_t>(e)],
                                         eq_begin[static_cast<std::size_t>(e) + 1] - eq_begin[static_cast<std::size_t>(e)]);
  };
  FlatIndex<4> quad_head(quads.size());
  std::vector<std::int32_t> quad_next(quads.size(), -1);
  for (std::size_t q = 0; q < quads.size(); ++q) {
    std::int32_t& h = quad_head.get(sorted_key<4>(quads[q].v.begin()), -1);
    quad_next[q] = h;
    h = static_cast<std::int32_t>(q);
  }
  // Is p0-p1-p2-p3 (as a cycle, either direction) a candidate quad with an index above `after`?
  const auto has_quad = [&](std::int32_t p0, std::int32_t p1, std::int32_t p2, std::int32_t p3, std::int32_t after) {
    const std::int32_t p[4] = {p0, p1, p2, p3};
    const std::int32_t* h = quad_head.find(sorted_key<4>(p));
    for (std::int32_t q = h ? *h : -1; q > after; q = quad_next[static_cast<std::size_t>(q)]) {
      const auto& v = quads[static_cast<std::size_t>(q)].v;
      int i = 0;
      while (v[static_cast<std::size_t>(i)] != p0) ++i;
      if (v[static_cast<std::size_t>((i + 2) % 4)] != p2) continue;
      if (v[static_cast<std::size_t>((i + 1) % 4)] == p1 || v[static_cast<std::size_t>((i + 3) % 4)] == p1) return true;
    }
    return false;
  };
  // For quad q holding edge x-y: the node next to x and the node next to y, off that edge.
  const auto across = [&](std::int32_t q, std::int32_t nx, std::int32_t ny, std::int32_t& ox, std::int32_t& oy) {
    const auto& v = quads[static_cast<std::size_t>(q)].v;
    int i = 0;
    while (v[static_cast<std::size_t>(i)] != nx) ++i;
    if (v[static_cast<std::size_t>((i + 1) % 4)] == ny) {
      ox = v[static_cast<std::size_t>((i + 3) % 4)];
      oy = v[static_cast<std::size_t>((i + 2) % 4)];
    } else {
      ox = v[static_cast<std::size_t>((i + 1) % 4)];
      oy = v[static_cast<std::size_t>((i + 2) % 4)];
    }
  };

  // 4. Cube graphs: a bottom quad, three side quads around it, then the last side and the top.
  //    A hex is found from its face of lowest quad index only: the other faces come later.
  //    On every core, in chunks of quads: each chunk lists the hexes it finds first (node set,
  //    then their candidates), and the chunks are merged in order keeping a hex's first finding
  //    only, so the candidates are those of one sweep over the quads in order.
  struct Found {
    NodeKey<8> key;
    std::uint32_t first, count;  // its candidates in the chunk's list
  };
  struct Part {
    std::vector<Found> found;
    std::vector<Candidate> cands;
  };
  constexpr std::size_t kQuads = 4096;
  std::vector<Part> parts(num_chunks(quads.size(), kQuads));
  const double m = lim.min_scaled_jacobian;
  parallel_chunks(quads.size(), kQuads, [&](std::size_t chunk, std::size_t q_lo, std::size_t q_hi) {
    Part& part = parts[chunk];
    FlatIndex<8> seen((q_hi - q_lo) / 4 + 16);
    const auto keep = [&](const Candidate& c) {  // a candidate of the hex found last
      part.cands.push_back(c);
      ++part.found.back().count;
    };
    std::int32_t v[8];
    const auto used = [&](std::int32_t n, int upto) {
      for (int i = 0; i < upto; ++i)
        if (v[i] == n) return true;
      return false;
    };
    for (std::size_t q = q_lo; q < q_hi; ++q)
      for (int orient = 0; orient < 2; ++orient) {
        const auto qi = static_cast<std::int32_t>(q);
        const auto& qv = quads[q].v;
        v[0] = qv[0];
        v[1] = orient ? qv[3] : qv[1];
        v[2] = qv[2];
        v[3] = orient ? qv[1] : qv[3];
        const auto& qe = quad_edges[q];  // edges (v0,v1), (v1,v2), (v2,v3) of this orientation
        const std::int32_t e01 = orient ? qe[3] : qe[0], e12 = orient ? qe[2] : qe[1], e23 = orient ? qe[1] : qe[2];
        for (std::int32_t s1 : quads_on(e01)) {
          if (s1 <= qi) continue;
          across(s1, v[0], v[1], v[4], v[5]);
          if (used(v[4], 4) || used(v[5], 4)) continue;
          if (corner_sj(x, v[0], v[1], v[3], v[4]) < m || corner_sj(x, v[1], v[2], v[0], v[5]) < m) continue;
          for (std::int32_t s2 : quads_on(e12)) {
            std::int32_t a, b;
            if (s2 <= qi) continue;
            across(s2, v[1], v[2], a, b);
            if (a != v[5] || used(b, 6)) continue;
            v[6] = b;
            if (corner_sj(x, v[2], v[3], v[1], v[6]) < m) continue;
            for (std::int32_t s3 : quads_on(e23)) {
              if (s3 <= qi) continue;
              across(s3, v[2], v[3], a, b);
              if (a != v[6] || used(b, 7)) continue;
              v[7] = b;
              if (corner_sj(x, v[3], v[0], v[2], v[7]) < m) continue;
              if (!has_quad(v[3], v[0], v[4], v[7], qi) || !has_quad(v[4], v[5], v[6], v[7], qi)) continue;
              bool fresh = false;
              const NodeKey<8> key = sorted_key<8>(v);
              seen.get(key, 0, &fresh);
              if (!fresh) continue;
              part.found.push_back({key, static_cast<std::uint32_t>(part.cands.size()), 0});
              Candidate c;
              c.type = ElemType::Hex8;
              std::copy(v, v + 8, c.v.begin());
              // The tets with all four nodes among the eight, each taken once (from its first node here).
              bool ok = true;
              for (int k = 0; k < 8 && ok; ++k)
                for (std::int32_t t : adj.tets_of(v[k])) {
                  int first = 8;
                  for (std::int32_t n : adj.tets[static_cast<std::size_t>(t)]) {
                    int p = 0;
                    while (p < 8 && v[p] != n) ++p;
                    first = p == 8 ? -1 : (first < 0 ? -1 : std::min(first, p));
                    if (first < 0) break;
                  }
                  if (first != k) continue;
                  if (c.ntets == c.tets.size()) {
                    ok = false;
                    break;
                  }
                  c.tets[c.ntets++] = t;
                }
              if (!ok) continue;
              if (bind_candidate(c, adj, lim)) keep(c);
              // A flat tet on a face (all four nodes on it) may lie inside the hex or outside, which
              // changes the face's diagonal: offer the hex without them too.
              const auto on_one_face = [&](std::int32_t t) {
                static constexpr int faces[6][4] = {{0, 1, 2, 3}, {4, 5, 6, 7}, {0, 1, 5, 4}, {1, 2, 6, 5}, {2, 3, 7, 6}, {3, 0, 4, 7}};
                for (const auto& f : faces) {
                  int in = 0;
                  for (std::int32_t n : adj.tets[static_cast<std::size_t>(t)])
                    for (int l : f) in += v[l] == n;
                  if (in == 4) return true;
                }
                return false;
              };
              const auto end = std::remove_if(c.tets.begin(), c.tets.begin() + c.ntets, on_one_face);
              const auto kept = static_cast<std::uint8_t>(end - c.tets.begin());
              if (kept == c.ntets) continue;
              c.ntets = kept;
              if (bind_candidate(c, adj, lim)) keep(c);
            }
          }
        }
      }
  });
  std::vector<Candidate> out;
  FlatIndex<8> seen(quads.size() / 4 + 16);
  for (const Part& part : parts)
    for (const Found& f : part.found) {
      bool fresh = false;
      seen.get(f.key, 0, &fresh);
      if (fresh) out.insert(out.end(), part.cands.begin() + f.first, part.cands.begin() + f.first + f.count);
    }
  return out;
}

}  // namespace hc
