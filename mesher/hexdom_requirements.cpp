#include "hexdom_requirements.h"

#include <algorithm>
#include <array>
#include <numeric>

#include <fmt/format.h>

#include "flat_hash.h"
#include "mesh/element_tables.h"

namespace hc {

const char* to_string(RequirementRule r) {
  switch (r) {
    case RequirementRule::UnsupportedElement: return "unsupported element";
    case RequirementRule::NonManifoldFace: return "non-manifold face";
    case RequirementRule::QuadDiagonalMismatch: return "quad diagonal mismatch";
    case RequirementRule::PrismQuadNotConformal: return "prism quad not conformal";
    case RequirementRule::FaceInsideSharedQuad: return "face inside a shared quad";
    case RequirementRule::PrismChainConflict: return "prism chain conflict";
  }
  return "?";
}

namespace {

using Edge = std::array<std::int32_t, 2>;
Edge make_edge(std::int32_t a, std::int32_t b) { return {std::min(a, b), std::max(a, b)}; }

struct QuadRec {
  std::size_t elem;
  bool prism;
  std::array<std::int32_t, 4> n;
  std::int32_t partner = -1;
  Edge diag{-1, -1};
  bool diag_conflict = false;
  Edge any_diag{-1, -1};  // implied by any triangle on its triples, facing it or not
  bool any_conflict = false;
};
struct TriRec {
  std::size_t elem;
  std::array<std::int32_t, 3> n;
  std::int32_t prism = -1;  // prism ordinal when this is a prism cap
  std::int8_t cap = -1;
};
// Ends of prism chains.
enum class EndKind : std::uint8_t { Exposed, Tet, NonConf, Other };

// Is (b0, b1, b2) the reverse cyclic order of (a0, a1, a2)? (Both are the same node set.)
bool reversed3(const std::int32_t* a, const std::int32_t* b) {
  int j = 0;
  while (b[j] != a[0]) ++j;
  return b[(j + 2) % 3] == a[1];
}

}  // namespace

std::vector<RequirementViolation> find_requirement_violations(const Mesh& m) {
  std::vector<RequirementViolation> out;
  std::vector<QuadRec> quads;
  std::vector<TriRec> tris;
  std::vector<std::array<std::int32_t, 6>> prisms;
  std::vector<std::size_t> prism_elem;
  std::size_t gid = 0;
  for_each_element(m, [&](ElemRef, std::span<const std::int32_t> v, ElemType t) {
    const std::size_t id = gid++;
    if (t != ElemType::Tet4 && t != ElemType::Prism6 && t != ElemType::Hex8) {
      out.push_back({RequirementRule::UnsupportedElement, {id}, {},
                     fmt::format("element {} is a {}: only hex8, prism6 and tet4 are allowed", id, to_string(t))});
      return;
    }
    std::int32_t pid = -1;
    if (t == ElemType::Prism6) {
      pid = static_cast<std::int32_t>(prisms.size());
      prisms.push_back({v[0], v[1], v[2], v[3], v[4], v[5]});
      prism_elem.push_back(id);
    }
    const auto& faces = element_table(t).faces;
    for (std::size_t f = 0; f < faces.size(); ++f) {
      if (faces[f].size == 4) {
        quads.push_back({id, t == ElemType::Prism6, {v[faces[f].v[0]], v[faces[f].v[1]], v[faces[f].v[2]], v[faces[f].v[3]]}});
      } else {
        TriRec r{id, {v[faces[f].v[0]], v[faces[f].v[1]], v[faces[f].v[2]]}};
        if (pid >= 0) {
          r.prism = pid;
          r.cap = static_cast<std::int8_t>(f);  // prism faces 0 and 1 are the caps
        }
        tris.push_back(r);
      }
    }
  });
  const auto add = [&](RequirementRule r, std::vector<std::size_t> elems, std::vector<std::int32_t> nodes, std::string msg) {
    std::sort(elems.begin(), elems.end());
    elems.erase(std::unique(elems.begin(), elems.end()), elems.end());
    out.push_back({r, std::move(elems), std::move(nodes), std::move(msg)});
  };

  // 1. Quads with the same node set.
  {
    std::vector<std::pair<PackedKey, std::int32_t>> keys(quads.size());
    for (std::size_t i = 0; i < quads.size(); ++i) keys[i] = {pack_key(sorted_key<4>(quads[i].n.begin())), static_cast<std::int32_t>(i)};
    std::sort(keys.begin(), keys.end());
    for (std::size_t i = 0; i < keys.size();) {
      std::size_t j = i + 1;
      while (j < keys.size() && keys[j].first == keys[i].first) ++j;
      const auto k = sorted_key<4>(quads[static_cast<std::size_t>(keys[i].second)].n.begin());
      if (j - i == 2) {
        QuadRec& a = quads[static_cast<std::size_t>(keys[i].second)];
        QuadRec& b = quads[static_cast<std::size_t>(keys[i + 1].second)];
        int p = 0;
        while (b.n[static_cast<std::size_t>(p)] != a.n[0]) ++p;
        if (b.n[static_cast<std::size_t>((p + 3) % 4)] == a.n[1] && b.n[static_cast<std::size_t>((p + 1) % 4)] == a.n[3]) {
          a.partner = keys[i + 1].second;
          b.partner = keys[i].second;
        } else {
          add(RequirementRule::NonManifoldFace, {a.elem, b.elem}, {k.begin(), k.end()},
              fmt::format("elements {} and {} have quads on nodes {} without opposite windings", a.elem, b.elem, fmt::join(k, ",")));
        }
      } else if (j - i > 2) {
        std::vector<std::size_t> el;
        for (std::size_t l = i; l < j; ++l) el.push_back(quads[static_cast<std::size_t>(keys[l].second)].elem);
        add(RequirementRule::NonManifoldFace, el, {k.begin(), k.end()},
            fmt::format("{} quads on nodes {}", j - i, fmt::join(k, ",")));
      }
      i = j;
    }
  }

  // 2. Everything meeting through a node triple: triangles, and quads through the triple they
  //    keep when one corner is left out.
  struct TripleEntry {
    PackedKey key;
    std::int32_t idx;     // tri index, or quad index
    std::int8_t omitted;  // -1 for a triangle, else the quad corner left out
  };
  std::vector<TripleEntry> te;
  te.reserve(tris.size() + quads.size() * 4);
  for (std::size_t i = 0; i < tris.size(); ++i) te.push_back({pack_key(sorted_key<3>(tris[i].n.begin())), static_cast<std::int32_t>(i), -1});
  for (std::size_t i = 0; i < quads.size(); ++i)
    for (int k = 0; k < 4; ++k) {
      std::int32_t t[3];
      for (int l = 0; l < 3; ++l) t[l] = quads[i].n[static_cast<std::size_t>((k + 1 + l) % 4)];
      te.push_back({pack_key(sorted_key<3>(t)), static_cast<std::int32_t>(i), static_cast<std::int8_t>(k)});
    }
  std::sort(te.begin(), te.end(), [](const TripleEntry& a, const TripleEntry& b) {
    return a.key != b.key ? a.key < b.key : (a.omitted != b.omitted ? a.omitted < b.omitted : a.idx < b.idx);
  });
  std::vector<std::int32_t> link(tris.size(), -1);
  std::vector<EndKind> end_kind(tris.size(), EndKind::Exposed);
  std::vector<Edge> end_edge(tris.size(), Edge{-1, -1});
  const auto induced = [&](const QuadRec& q, int k, std::int32_t* t) {
    for (int l = 0; l < 3; ++l) t[l] = q.n[static_cast<std::size_t>((k + 1 + l) % 4)];
  };
  const auto implied = [&](const QuadRec& q, int k) {
    return make_edge(q.n[static_cast<std::size_t>((k + 1) % 4)], q.n[static_cast<std::size_t>((k + 3) % 4)]);
  };
  const auto add_diag = [&](QuadRec& q, Edge d) {
    if (q.diag[0] < 0) {
      q.diag = d;
    } else if (q.diag != d && !q.diag_conflict) {
      q.diag_conflict = true;
      add(RequirementRule::QuadDiagonalMismatch, {q.elem}, {q.n.begin(), q.n.end()},
          fmt::format("hex {} quad {} is met through both diagonals", q.elem, fmt::join(q.n, ",")));
    }
  };
  for (std::size_t i = 0; i < te.size();) {
    std::size_t j = i + 1;
    while (j < te.size() && te[j].key == te[i].key) ++j;
    std::size_t nt = i;
    while (nt < j && te[nt].omitted < 0) ++nt;  // [i, nt) triangles, [nt, j) quads
    const NodeKey<3> key{static_cast<std::int32_t>(te[i].key >> 64), static_cast<std::int32_t>(te[i].key >> 32),
                         static_cast<std::int32_t>(te[i].key)};
    const auto knodes = [&] { return std::vector<std::int32_t>(key.begin(), key.end()); };
    if (nt - i > 2) {
      std::vector<std::size_t> el;
      for (std::size_t l = i; l < nt; ++l) el.push_back(tris[static_cast<std::size_t>(te[l].idx)].elem);
      add(RequirementRule::NonManifoldFace, el, knodes(), fmt::format("{} triangles on nodes {}", nt - i, fmt::join(key, ",")));
    } else if (nt - i == 2) {
      TriRec& a = tris[static_cast<std::size_t>(te[i].idx)];
      TriRec& b = tris[static_cast<std::size_t>(te[i + 1].idx)];
      if (!reversed3(a.n.data(), b.n.data())) {
        add(RequirementRule::NonManifoldFace, {a.elem, b.elem}, knodes(),
            fmt::format("elements {} and {} have triangles on nodes {} with one winding", a.elem, b.elem, fmt::join(key, ",")));
      } else {
        for (auto [x, y] : {std::pair{&a, &b}, std::pair{&b, &a}})
          if (x->prism >= 0) {
            if (y->prism >= 0) link[static_cast<std::size_t>(x - tris.data())] = static_cast<std::int32_t>(y - tris.data());
            else end_kind[static_cast<std::size_t>(x - tris.data())] = EndKind::Tet;
          }
      }
    }
    for (std::size_t qi = nt; qi < j; ++qi) {
      QuadRec& q = quads[static_cast<std::size_t>(te[qi].idx)];
      const int k = te[qi].omitted;
      std::int32_t ind[3];
      induced(q, k, ind);
      for (std::size_t ti = i; ti < nt; ++ti) {
        TriRec& t = tris[static_cast<std::size_t>(te[ti].idx)];
        if (q.partner >= 0) {
          add(RequirementRule::FaceInsideSharedQuad, {q.elem, quads[static_cast<std::size_t>(q.partner)].elem, t.elem}, knodes(),
              fmt::format("element {} has a triangle inside the quad shared by {} and {}", t.elem, q.elem,
                          quads[static_cast<std::size_t>(q.partner)].elem));
          continue;
        }
        // The conversion reads contacts from node sets alone: a triangle on a triple of a hex quad
        // implies that diagonal even when it faces away (the far side of a flat tet left on the
        // quad), so the triangles there must imply one diagonal.
        if (!q.prism) {
          const Edge d = implied(q, k);
          if (q.any_diag[0] < 0) {
            q.any_diag = d;
          } else if (q.any_diag != d && !q.any_conflict) {
            q.any_conflict = true;
            add(RequirementRule::QuadDiagonalMismatch, {q.elem, t.elem}, {q.n.begin(), q.n.end()},
                fmt::format("hex {} quad {} has triangles on both diagonals (a flat tet on it)", q.elem, fmt::join(q.n, ",")));
          }
        }
        // Only a triangle not shared with another face can touch the quad: one shared with a face
        // of the same winding as the quad (e.g. the far side of a flat tet on it) is beyond that.
        if (nt - i != 1 || !reversed3(ind, t.n.data())) continue;
        if (q.prism) {
          add(RequirementRule::PrismQuadNotConformal, {q.elem, t.elem}, {q.n.begin(), q.n.end()},
              fmt::format("prism {} quad {} touches a triangle of element {}", q.elem, fmt::join(q.n, ","), t.elem));
          if (t.prism >= 0) end_kind[static_cast<std::size_t>(te[ti].idx)] = EndKind::Other;
          continue;
        }
        const Edge d = implied(q, k);
        add_diag(q, d);
        if (t.prism >= 0) {
          end_kind[static_cast<std::size_t>(te[ti].idx)] = EndKind::NonConf;
          end_edge[static_cast<std::size_t>(te[ti].idx)] = d;
        }
      }
      for (std::size_t qj = qi + 1; qj < j && nt == i; ++qj) {  // with a triangle on the triple, neither touches the other
        QuadRec& r = quads[static_cast<std::size_t>(te[qj].idx)];
        if (q.partner == te[qj].idx || r.elem == q.elem) continue;
        if (sorted_key<4>(q.n.begin()) == sorted_key<4>(r.n.begin())) continue;  // reported in step 1
        const int kr = te[qj].omitted;
        if (q.partner >= 0 || r.partner >= 0) {
          add(RequirementRule::FaceInsideSharedQuad, {q.elem, r.elem}, knodes(),
              fmt::format("elements {} and {} share three nodes with a wholly shared quad", q.elem, r.elem));
          continue;
        }
        if (q.prism || r.prism) {
          add(RequirementRule::PrismQuadNotConformal, {q.elem, r.elem}, knodes(),
              fmt::format("quads of elements {} and {} share three nodes {}, one is a prism's", q.elem, r.elem, fmt::join(key, ",")));
          continue;
        }
        std::int32_t indr[3];
        induced(r, kr, indr);
        if (!reversed3(ind, indr)) {
          add(RequirementRule::NonManifoldFace, {q.elem, r.elem}, knodes(),
              fmt::format("hex quads of {} and {} overlap on nodes {}", q.elem, r.elem, fmt::join(key, ",")));
          continue;
        }
        const Edge dq = implied(q, k), dr = implied(r, kr);
        if (dq != dr) {
          add(RequirementRule::QuadDiagonalMismatch, {q.elem, r.elem}, knodes(),
              fmt::format("hex quads of {} and {} share nodes {} but not the diagonal (Fig. 18)", q.elem, r.elem, fmt::join(key, ",")));
          continue;
        }
        add_diag(q, dq);
        add_diag(r, dr);
      }
    }
    i = j;
  }

  // 3. Prism chains.
  std::vector<std::array<std::int32_t, 2>> cap_tri(prisms.size(), {-1, -1});
  for (std::size_t i = 0; i < tris.size(); ++i)
    if (tris[i].prism >= 0) cap_tri[static_cast<std::size_t>(tris[i].prism)][static_cast<std::size_t>(tris[i].cap)] = static_cast<std::int32_t>(i);
  std::vector<char> seen(prisms.size(), 0);
  for (std::size_t p0 = 0; p0 < prisms.size(); ++p0) {
    if (seen[p0]) continue;
    int start = link[static_cast<std::size_t>(cap_tri[p0][0])] < 0 ? 0 : (link[static_cast<std::size_t>(cap_tri[p0][1])] < 0 ? 1 : -1);
    if (start < 0) continue;
    const std::int32_t t0 = cap_tri[p0][static_cast<std::size_t>(start)];
    Edge edge = end_kind[static_cast<std::size_t>(t0)] == EndKind::NonConf ? end_edge[static_cast<std::size_t>(t0)] : Edge{-1, -1};
    std::vector<std::size_t> chain;
    std::size_t p = p0;
    int cap = start;
    for (;;) {
      seen[p] = 1;
      chain.push_back(prism_elem[p]);
      if (edge[0] >= 0)
        for (auto& x : edge) {
          int l = 0;
          while (prisms[p][static_cast<std::size_t>(l)] != x) ++l;
          x = prisms[p][static_cast<std::size_t>(cap == 0 ? l + 3 : l - 3)];
        }
      edge = make_edge(edge[0], edge[1]);
      const std::int32_t out_tri = cap_tri[p][static_cast<std::size_t>(1 - cap)];
      const std::int32_t nx_tri = link[static_cast<std::size_t>(out_tri)];
      if (nx_tri < 0 || seen[static_cast<std::size_t>(tris[static_cast<std::size_t>(nx_tri)].prism)]) {
        if (edge[0] >= 0 && end_kind[static_cast<std::size_t>(out_tri)] == EndKind::NonConf &&
            end_edge[static_cast<std::size_t>(out_tri)] != edge)
          add(RequirementRule::PrismChainConflict, chain, {edge[0], edge[1]},
              fmt::format("prism chain of {} from element {} to {} has ends with conflicting diagonals", chain.size(),
                          chain.front(), chain.back()));
        break;
      }
      p = static_cast<std::size_t>(tris[static_cast<std::size_t>(nx_tri)].prism);
      cap = tris[static_cast<std::size_t>(nx_tri)].cap;
    }
  }
  return out;
}

}  // namespace hc
