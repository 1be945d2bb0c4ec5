#include "convert/assign_face_patterns.h"

#include <algorithm>
#include <limits>

#include "mesh/element_tables.h"

namespace hc::conv {

const char* to_string(Rule r) {
  switch (r) {
    case Rule::NonManifold: return "non-manifold face";
    case Rule::Overlap: return "overlapping contacts";
    case Rule::PrismQuadContact: return "prism quad not conformal (sec. 4.2)";
    case Rule::Fig18Diagonal: return "quads share three nodes but not the diagonal (sec. 4.1, Fig. 18)";
    case Rule::Inverted: return "inverted element";
    case Rule::Degenerate: return "degenerate element";
  }
  return "?";
}

const char* rule_text(Rule r) {
  switch (r) {
    case Rule::NonManifold: return "every face must be used by at most two elements";
    case Rule::Overlap:
      return "a quad face may meet one quad, or triangles / quad halves on one diagonal only";
    case Rule::PrismQuadContact:
      return "a prism quad face must be wholly shared with one quad face or wholly exposed";
    case Rule::Fig18Diagonal:
      return "two hex quads that share three nodes must share the diagonal between them";
    case Rule::Inverted: return "every corner Jacobian must be positive";
    case Rule::Degenerate: return "elements need distinct nodes and non-zero corner Jacobians";
  }
  return "?";
}

int cell_face(const Cell& c, int f, std::array<std::int32_t, 4>& out) {
  const LocalFace& lf = element_table(c.type).faces[static_cast<std::size_t>(f)];
  out = {-1, -1, -1, -1};
  for (int i = 0; i < lf.size; ++i) out[i] = c.n[lf.v[i]];
  return lf.size;
}

namespace {

template <std::size_t N>
std::array<std::int32_t, N> sorted_ids(const std::int32_t* v) {
  std::array<std::int32_t, N> k{};
  for (std::size_t i = 0; i < N; ++i) k[i] = v[i];
  for (std::size_t i = 1; i < N; ++i)
    for (std::size_t j = i; j > 0 && k[j - 1] > k[j]; --j) std::swap(k[j - 1], k[j]);
  return k;
}

struct FullEntry {
  std::array<std::int32_t, 4> key;  // sorted; triangles padded with INT_MAX
  std::uint32_t face;               // cell*6+local
  // Two 64-bit words compare faster than four ints one by one (ids are non-negative).
  std::uint64_t hi() const { return (std::uint64_t(std::uint32_t(key[0])) << 32) | std::uint32_t(key[1]); }
  std::uint64_t lo() const { return (std::uint64_t(std::uint32_t(key[2])) << 32) | std::uint32_t(key[3]); }
  bool operator<(const FullEntry& o) const {
    const auto a = hi(), b = o.hi();
    if (a != b) return a < b;
    const auto c = lo(), d = o.lo();
    return c != d ? c < d : face < o.face;
  }
};

struct TripleEntry {
  std::array<std::int32_t, 3> key;
  std::uint32_t face;
  std::int8_t omitted;  // local corner of the quad left out, -1 for a triangle face
  bool operator<(const TripleEntry& o) const {
    return key != o.key ? key < o.key : (face != o.face ? face < o.face : omitted < o.omitted);
  }
};

}  // namespace

FaceAnalysis assign_face_patterns(const WorkMesh& w, int /*threads*/) {
  FaceAnalysis fa;
  const std::size_t nf = w.cells.size() * 6;
  fa.across.assign(nf, -1);
  fa.diag.assign(nf, kNoEdge);
  fa.contact.assign(nf, -1);

  // Faces grouped by node set: a counting sort of the face ids on their smallest node, then each
  // short bucket sorted by the whole key (the order of a full sort, without materialising it).
  auto entry = [&](std::uint32_t face) {
    std::array<std::int32_t, 4> ids;
    const int s = cell_face(w.cells[face / 6], static_cast<int>(face % 6), ids);
    FullEntry e;
    if (s == 4) {
      e.key = sorted_ids<4>(ids.data());
    } else {
      const auto k = sorted_ids<3>(ids.data());
      // Padded with INT_MAX so that a triangle key never equals a quad key.
      e.key = {k[0], k[1], k[2], std::numeric_limits<std::int32_t>::max()};
    }
    e.face = face;
    return e;
  };
  auto smallest = [&](std::uint32_t face) {
    const Cell& cell = w.cells[face / 6];
    const LocalFace& lf = element_table(cell.type).faces[face % 6];
    std::int32_t m = cell.n[lf.v[0]];
    for (int i = 1; i < lf.size; ++i) m = std::min(m, cell.n[lf.v[i]]);
    return static_cast<std::size_t>(m);
  };
  std::vector<std::uint32_t> first(w.nodes.size() + 1, 0), by_node;
  for (std::size_t c = 0; c < w.cells.size(); ++c) {
    const auto n = element_table(w.cells[c].type).faces.size();
    for (std::size_t f = 0; f < n; ++f) ++first[smallest(static_cast<std::uint32_t>(c * 6 + f)) + 1];
  }
  for (std::size_t i = 0; i + 1 < first.size(); ++i) first[i + 1] += first[i];
  by_node.resize(first.back());
  {
    std::vector<std::uint32_t> fill(first.begin(), first.end() - 1);
    for (std::size_t c = 0; c < w.cells.size(); ++c) {
      const auto n = element_table(w.cells[c].type).faces.size();
      for (std::size_t f = 0; f < n; ++f) {
        const auto face = static_cast<std::uint32_t>(c * 6 + f);
        by_node[fill[smallest(face)]++] = face;
      }
    }
  }

  std::vector<std::uint32_t> unmatched;
  auto violation = [&](Rule r, std::vector<std::int32_t> cells) {
    std::sort(cells.begin(), cells.end());
    cells.erase(std::unique(cells.begin(), cells.end()), cells.end());
    fa.violations.push_back({r, std::move(cells)});
  };
  std::vector<FullEntry> full;
  for (std::size_t a = 0; a + 1 < first.size(); ++a) {
    full.clear();
    for (std::uint32_t k = first[a]; k < first[a + 1]; ++k) full.push_back(entry(by_node[k]));
    std::sort(full.begin(), full.end());
    for (std::size_t i = 0; i < full.size();) {
      std::size_t j = i + 1;
      while (j < full.size() && full[j].key == full[i].key) ++j;
      if (j - i == 1) {
        unmatched.push_back(full[i].face);
      } else if (j - i == 2) {
        fa.across[full[i].face] = static_cast<std::int32_t>(full[i + 1].face / 6);
        fa.across[full[i + 1].face] = static_cast<std::int32_t>(full[i].face / 6);
      } else {
        std::vector<std::int32_t> cells;
        for (std::size_t k = i; k < j; ++k) cells.push_back(static_cast<std::int32_t>(full[k].face / 6));
        violation(Rule::NonManifold, cells);
      }
      i = j;
    }
  }

  // Three-node contacts among the faces without a full match.
  std::vector<TripleEntry> tri;
  for (std::uint32_t face : unmatched) {
    const Cell& cell = w.cells[face / 6];
    std::array<std::int32_t, 4> ids;
    const int s = cell_face(cell, static_cast<int>(face % 6), ids);
    if (s == 3) {
      tri.push_back({sorted_ids<3>(ids.data()), face, -1});
    } else {
      for (int o = 0; o < 4; ++o) {
        std::int32_t t[3] = {ids[(o + 1) % 4], ids[(o + 2) % 4], ids[(o + 3) % 4]};
        tri.push_back({sorted_ids<3>(t), face, static_cast<std::int8_t>(o)});
      }
    }
  }
  std::sort(tri.begin(), tri.end());

  auto quad_diag = [&](std::uint32_t face, int omitted) {
    std::array<std::int32_t, 4> ids;
    cell_face(w.cells[face / 6], static_cast<int>(face % 6), ids);
    return make_edge(ids[(omitted + 1) % 4], ids[(omitted + 3) % 4]);
  };
  auto set_quad_diag = [&](std::uint32_t face, Edge d, std::int32_t other) {
    if (fa.diag[face] != kNoEdge && fa.diag[face] != d) {
      violation(Rule::Overlap, {static_cast<std::int32_t>(face / 6), other, fa.contact[face]});
      return;
    }
    fa.diag[face] = d;
    fa.contact[face] = other;
  };
  for (std::size_t i = 0; i < tri.size();) {
    std::size_t j = i + 1;
    while (j < tri.size() && tri[j].key == tri[i].key) ++j;
    const std::size_t n = j - i;
    if (n >= 2) {
      if (n > 2) {
        std::vector<std::int32_t> cells;
        for (std::size_t k = i; k < j; ++k) cells.push_back(static_cast<std::int32_t>(tri[k].face / 6));
        violation(Rule::Overlap, cells);
      } else {
        const TripleEntry& a = tri[i];
        const TripleEntry& b = tri[i + 1];
        const auto ca = static_cast<std::int32_t>(a.face / 6), cb = static_cast<std::int32_t>(b.face / 6);
        if (a.omitted >= 0 && b.omitted >= 0) {
          const Edge da = quad_diag(a.face, a.omitted), db = quad_diag(b.face, b.omitted);
          set_quad_diag(a.face, da, cb);
          set_quad_diag(b.face, db, ca);
          const bool prism = w.cells[ca].type == ElemType::Prism6 || w.cells[cb].type == ElemType::Prism6;
          if (prism) {
            std::vector<std::int32_t> cells;
            if (w.cells[ca].type == ElemType::Prism6) cells.push_back(ca);
            if (w.cells[cb].type == ElemType::Prism6) cells.push_back(cb);
            violation(Rule::PrismQuadContact, cells);
          } else if (da != db) {
            violation(Rule::Fig18Diagonal, {ca, cb});
          }
        } else if (a.omitted >= 0 || b.omitted >= 0) {
          const TripleEntry& q = a.omitted >= 0 ? a : b;
          const TripleEntry& t = a.omitted >= 0 ? b : a;
          const auto cq = static_cast<std::int32_t>(q.face / 6), ct = static_cast<std::int32_t>(t.face / 6);
          const Edge d = quad_diag(q.face, q.omitted);
          set_quad_diag(q.face, d, ct);
          fa.diag[t.face] = d;
          fa.contact[t.face] = cq;
          if (w.cells[cq].type == ElemType::Prism6) violation(Rule::PrismQuadContact, {cq});
        }
        // Two triangles with one key are a full match, handled above.
      }
    }
    i = j;
  }
  return fa;
}

}  // namespace hc::conv
