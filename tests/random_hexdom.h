// A seeded random generator of non-conformal hex-dominant meshes for the conversion tests.
//
// A structured block of nx x ny x nz hexes (optionally jittered; boundary nodes move only along
// the boundary so that the box stays a box) where random hexes are replaced by two prisms (either
// diagonal, any axis), five or six tets, or a whole prism column. Every triangulated grid face is
// split along one diagonal by both of its sides (two triangles overlapping two others is not a
// hex-dominant mesh at all); a prism quad meeting triangles (sec. 4.2) is left in on purpose.
// Gadgets on the top face add what a grid cannot have: a prism chain standing on a cell's top face
// (half exposed) up to a parallelogram-based hex, whose diagonal agrees or conflicts with the
// carried fan edge (Fig. 15); a hex sharing three nodes and the diagonal with a cell's top face,
// the gap filled by a tet (Fig. 17); a sheared hex across two cells sharing three nodes but not
// the diagonal (Fig. 18). Defects: an element turned inside out (legalisable) or with two corners
// swapped (mixed Jacobians, not legalisable).
#pragma once

#include <array>
#include <cstdint>
#include <random>
#include <string>
#include <vector>

#include "mesh/mesh.h"

namespace hc::gen {

struct HexDomOptions {
  int nx = 4, ny = 4, nz = 4;
  double jitter = 0.0;          // fraction of the cell size
  double p_replace = 0.3;       // chance that a hex is replaced
  double p_column = 0.1;        // chance per (i,j) of a full prism column (z axis)
  int chains = 0;               // twisted prism-chain gadgets on the top face
  int chain_length = 0;         // prisms per chain gadget, 0 = random 1..3
  int chain_edge = -1;          // top hex diagonal on triangle edge 0..2 (2 agrees), -1 = random
  bool three_share = false;     // Fig. 17 gadget
  bool fig18 = false;           // Fig. 18 gadget
  bool flip_one = false;        // an element inside out
  bool break_one = false;       // an element with mixed Jacobians
  bool pyramids = false;        // some replaced cells become a centre node + 6 pyramids
  std::uint64_t seed = 1;
};

struct HexDomInfo {
  int hexes = 0, prism_pairs = 0, tets5 = 0, tets6 = 0, columns = 0, pyramid_cells = 0;
  int chains_consistent = 0, chains_conflicting = 0;
  bool prism_quad_contact = false;  // some prism lateral quad meets triangles
  bool fig18 = false, three_share = false, flipped = false;
  bool unlegalisable = false;       // an element with mixed-sign Jacobians
};

inline Mesh random_hexdom(const HexDomOptions& o, HexDomInfo* info_out = nullptr) {
  HexDomInfo info;
  std::mt19937_64 rng(o.seed);
  auto uni = [&](double a, double b) { return std::uniform_real_distribution<double>(a, b)(rng); };
  auto coin = [&](double p) { return uni(0, 1) < p; };
  const int nx = o.nx, ny = o.ny, nz = o.nz;
  Mesh m;
  auto nid = [&](int i, int j, int k) { return static_cast<std::int32_t>((k * (ny + 1) + j) * (nx + 1) + i); };
  for (int k = 0; k <= nz; ++k)
    for (int j = 0; j <= ny; ++j)
      for (int i = 0; i <= nx; ++i) {
        Vec3 p{double(i), double(j), double(k)};
        if (o.jitter > 0) {
          if (i > 0 && i < nx) p.x += uni(-o.jitter, o.jitter);
          if (j > 0 && j < ny) p.y += uni(-o.jitter, o.jitter);
          if (k > 0 && k < nz) p.z += uni(-o.jitter, o.jitter);
        }
        m.nodes.push_back(p);
      }
  auto add_node = [&](Vec3 p) {
    m.nodes.push_back(p);
    return static_cast<std::int32_t>(m.nodes.size() - 1);
  };
  // Cell corners in hex order.
  auto corners = [&](int i, int j, int k) {
    return std::array<std::int32_t, 8>{nid(i, j, k),         nid(i + 1, j, k),         nid(i + 1, j + 1, k),
                                       nid(i, j + 1, k),     nid(i, j, k + 1),         nid(i + 1, j, k + 1),
                                       nid(i + 1, j + 1, k + 1), nid(i, j + 1, k + 1)};
  };
  // Kinds: 0 hex, 1 two prisms, 2 five tets, 3 six tets, 4 pyramids.
  const int ncell = nx * ny * nz;
  std::vector<int> kind(static_cast<std::size_t>(ncell), 0);
  std::vector<int> axis(static_cast<std::size_t>(ncell), 2), diag(static_cast<std::size_t>(ncell), 0);
  auto cid = [&](int i, int j, int k) { return static_cast<std::size_t>((k * ny + j) * nx + i); };

  // Face diagonals demanded by a replacement, per cell face (hex face order); -1 quad face, else
  // which diagonal: 0 = the one through the face's first corner (kHexFaces order), 1 the other.
  static constexpr std::uint8_t F[6][4] = {{0, 3, 2, 1}, {4, 5, 6, 7}, {0, 1, 5, 4}, {1, 2, 6, 5}, {2, 3, 7, 6}, {3, 0, 4, 7}};
  auto face_diag_of = [&](std::size_t c, int f, std::array<std::int32_t, 2>& d) -> bool {
    // Returns false for a quad face; else d = the diagonal's global node pair (sorted).
    const int kd = kind[c];
    const int i = static_cast<int>(c % static_cast<std::size_t>(nx));
    const int j = static_cast<int>((c / static_cast<std::size_t>(nx)) % static_cast<std::size_t>(ny));
    const int k = static_cast<int>(c / static_cast<std::size_t>(nx * ny));
    const auto n = corners(i, j, k);
    auto set = [&](int a, int b) {
      d = {std::min(n[a], n[b]), std::max(n[a], n[b])};
      return true;
    };
    if (kd == 0 || kd == 4) return false;
    if (kd == 1) {
      // Axis faces: 0/1 for z, 2/4 for y, 3/5 for x.
      const int ax = axis[c];
      const bool on_axis = (ax == 2 && f <= 1) || (ax == 1 && (f == 2 || f == 4)) || (ax == 0 && (f == 3 || f == 5));
      if (!on_axis) return false;
      // The split plane's trace on the face: diagonal `diag` of the face in a fixed frame.
      if (ax == 2) return diag[c] == 0 ? set(f == 0 ? 0 : 4, f == 0 ? 2 : 6) : set(f == 0 ? 1 : 5, f == 0 ? 3 : 7);
      if (ax == 1) return diag[c] == 0 ? set(f == 2 ? 0 : 3, f == 2 ? 5 : 6) : set(f == 2 ? 1 : 2, f == 2 ? 4 : 7);
      return diag[c] == 0 ? set(f == 5 ? 0 : 1, f == 5 ? 7 : 6) : set(f == 5 ? 3 : 2, f == 5 ? 4 : 5);
    }
    if (kd == 3) {  // six tets around diagonal 0-6: every face diagonal touches 0 or 6
      static constexpr std::uint8_t D[6][2] = {{0, 2}, {4, 6}, {0, 5}, {1, 6}, {3, 6}, {0, 7}};
      return set(D[f][0], D[f][1]);
    }
    // five tets, parity by diag[c]: central tet (1,3,4,6) or (0,2,5,7)
    static constexpr std::uint8_t D0[6][2] = {{1, 3}, {4, 6}, {1, 4}, {1, 6}, {3, 6}, {3, 4}};
    static constexpr std::uint8_t D1[6][2] = {{0, 2}, {5, 7}, {0, 5}, {2, 5}, {2, 7}, {0, 7}};
    return diag[c] == 0 ? set(D0[f][0], D0[f][1]) : set(D1[f][0], D1[f][1]);
  };
  auto neighbour = [&](std::size_t c, int f) -> long {
    const int i = static_cast<int>(c % static_cast<std::size_t>(nx));
    const int j = static_cast<int>((c / static_cast<std::size_t>(nx)) % static_cast<std::size_t>(ny));
    const int k = static_cast<int>(c / static_cast<std::size_t>(nx * ny));
    static constexpr int dd[6][3] = {{0, 0, -1}, {0, 0, 1}, {0, -1, 0}, {1, 0, 0}, {0, 1, 0}, {-1, 0, 0}};
    const int a = i + dd[f][0], b = j + dd[f][1], e = k + dd[f][2];
    if (a < 0 || b < 0 || e < 0 || a >= nx || b >= ny || e >= nz) return -1;
    return static_cast<long>(cid(a, b, e));
  };
  auto compatible = [&](std::size_t c) {
    for (int f = 0; f < 6; ++f) {
      const long nb = neighbour(c, f);
      if (nb < 0 || kind[static_cast<std::size_t>(nb)] == 0) continue;
      // Pyramid bases take whatever diagonal their neighbour imposes.
      if (kind[c] == 4 || kind[static_cast<std::size_t>(nb)] == 4) continue;
      std::array<std::int32_t, 2> a{}, b{};
      const bool ta = face_diag_of(c, f, a);
      static constexpr int opp[6] = {1, 0, 4, 5, 2, 3};  // the neighbour's local face
      const bool tb2 = face_diag_of(static_cast<std::size_t>(nb), opp[f], b);
      if (ta && tb2 && a != b) return false;
    }
    return true;
  };

  // Prism columns first, then random replacements in random order.
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i)
      if (coin(o.p_column)) {
        const int d = coin(0.5) ? 1 : 0;
        bool ok = true;
        for (int k = 0; k < nz; ++k) ok = ok && kind[cid(i, j, k)] == 0;
        if (!ok) continue;
        for (int k = 0; k < nz; ++k) {
          kind[cid(i, j, k)] = 1;
          axis[cid(i, j, k)] = 2;
          diag[cid(i, j, k)] = d;
        }
        bool compat = true;
        for (int k = 0; k < nz; ++k) compat = compat && compatible(cid(i, j, k));
        if (!compat) {
          for (int k = 0; k < nz; ++k) kind[cid(i, j, k)] = 0;
        } else {
          ++info.columns;
        }
      }
  std::vector<std::size_t> order(static_cast<std::size_t>(ncell));
  for (std::size_t c = 0; c < order.size(); ++c) order[c] = c;
  std::shuffle(order.begin(), order.end(), rng);
  for (std::size_t c : order) {
    if (kind[c] != 0 || !coin(o.p_replace)) continue;
    for (int attempt = 0; attempt < 4; ++attempt) {
      const double r = uni(0, 1);
      kind[c] = o.pyramids && r < 0.15 ? 4 : (r < 0.55 ? 1 : (r < 0.8 ? 3 : 2));
      axis[c] = static_cast<int>(rng() % 3);
      diag[c] = static_cast<int>(rng() % 2);
      if (compatible(c)) break;
      kind[c] = 0;
    }
  }

  m.blocks.reserve(4);  // the references below must survive the pyramid block's creation
  auto& hex = m.block(ElemType::Hex8);
  auto& pri = m.block(ElemType::Prism6);
  auto& tet = m.block(ElemType::Tet4);
  for (int k = 0; k < nz; ++k)
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i < nx; ++i) {
        const std::size_t c = cid(i, j, k);
        const auto n = corners(i, j, k);
        switch (kind[c]) {
          case 0:
            hex.add(std::span<const std::int32_t>(n.data(), 8));
            ++info.hexes;
            break;
          case 1: {
            // Reorder so that the axis is "z": p[0..3] bottom (ccw seen from top), p[4..7] top.
            std::array<std::int32_t, 8> p = n;
            if (axis[c] == 0) p = {n[0], n[3], n[7], n[4], n[1], n[2], n[6], n[5]};
            if (axis[c] == 1) p = {n[0], n[4], n[5], n[1], n[3], n[7], n[6], n[2]};
            if (diag[c] == 0) {
              pri.add({p[0], p[1], p[2], p[4], p[5], p[6]});
              pri.add({p[0], p[2], p[3], p[4], p[6], p[7]});
            } else {
              pri.add({p[0], p[1], p[3], p[4], p[5], p[7]});
              pri.add({p[1], p[2], p[3], p[5], p[6], p[7]});
            }
            ++info.prism_pairs;
            break;
          }
          case 3: {
            // Kuhn: paths 0 -> 6 through one x, y, z step each.
            static constexpr std::uint8_t K[6][4] = {{0, 1, 2, 6}, {0, 2, 3, 6}, {0, 3, 7, 6},
                                                     {0, 7, 4, 6}, {0, 4, 5, 6}, {0, 5, 1, 6}};
            for (const auto& t : K) tet.add({n[t[0]], n[t[1]], n[t[2]], n[t[3]]});
            ++info.tets6;
            break;
          }
          case 2: {
            if (diag[c] == 0) {
              tet.add({n[1], n[3], n[4], n[6]});  // centre
              tet.add({n[0], n[1], n[3], n[4]});
              tet.add({n[2], n[3], n[1], n[6]});
              tet.add({n[5], n[4], n[6], n[1]});
              tet.add({n[7], n[6], n[4], n[3]});
            } else {
              tet.add({n[0], n[2], n[7], n[5]});
              tet.add({n[1], n[2], n[0], n[5]});
              tet.add({n[3], n[0], n[2], n[7]});
              tet.add({n[4], n[7], n[5], n[0]});
              tet.add({n[6], n[5], n[7], n[2]});
            }
            ++info.tets5;
            break;
          }
          case 4: {
            Vec3 ctr{};
            for (auto v : n) ctr += m.nodes[static_cast<std::size_t>(v)];
            const auto cn = add_node(ctr / 8.0);
            auto& pyr = m.block(ElemType::Pyramid5);
            for (const auto& f : F) pyr.add({n[f[0]], n[f[3]], n[f[2]], n[f[1]], cn});
            ++info.pyramid_cells;
            break;
          }
        }
      }
  // Will a prism lateral quad meet triangles? (a quad face of kind 1 next to a triangulated face)
  for (std::size_t c = 0; c < static_cast<std::size_t>(ncell); ++c) {
    if (kind[c] != 1) continue;
    static constexpr int opp[6] = {1, 0, 4, 5, 2, 3};
    for (int f = 0; f < 6; ++f) {
      const long nb = neighbour(c, f);
      if (nb < 0) continue;
      std::array<std::int32_t, 2> a{}, b{};
      const bool tri_across = kind[static_cast<std::size_t>(nb)] == 4 || face_diag_of(static_cast<std::size_t>(nb), opp[f], b);
      if (!face_diag_of(c, f, a) && tri_across) info.prism_quad_contact = true;
    }
  }

  // Gadgets on the top face (z = nz): cells along the top, chosen at random without overlap.
  std::vector<char> used_top(static_cast<std::size_t>(nx * ny), 0);
  auto take_top = [&](int w) -> long {
    for (int attempt = 0; attempt < 20; ++attempt) {
      const int i = static_cast<int>(rng() % static_cast<unsigned>(std::max(1, nx - w + 1)));
      const int j = static_cast<int>(rng() % static_cast<unsigned>(ny));
      bool free = true;
      for (int a = i; a < i + w && a < nx; ++a) free = free && !used_top[static_cast<std::size_t>(j * nx + a)] &&
                                                     kind[cid(a, j, nz - 1)] == 0;
      if (!free || i + w > nx) continue;
      // Parallelogram bases reach one cell beyond their own: keep two cells between gadgets.
      for (int b = std::max(0, j - 2); b <= std::min(ny - 1, j + 2); ++b)
        for (int a = std::max(0, i - 2); a <= std::min(nx - 1, i + w + 1); ++a) used_top[static_cast<std::size_t>(b * nx + a)] = 1;
      return j * nx + i;
    }
    return -1;
  };
  const double h = 1.0;
  for (int g = 0; g < o.chains; ++g) {
    const long t = take_top(1);
    if (t < 0) break;
    const int i = static_cast<int>(t % nx), j = static_cast<int>(t / nx);
    // Triangle a b c on the cell's top face with hypotenuse a-c (so the cell's top is T, half exposed).
    std::array<std::int32_t, 3> tri = {nid(i, j, nz), nid(i + 1, j, nz), nid(i + 1, j + 1, nz)};
    const int len = o.chain_length > 0 ? o.chain_length : 1 + static_cast<int>(rng() % 3);
    const double shift = uni(-0.15, 0.15);
    for (int l = 0; l < len; ++l) {
      std::array<std::int32_t, 3> up{};
      for (int v = 0; v < 3; ++v) {
        Vec3 p = m.nodes[static_cast<std::size_t>(tri[v])];
        p.z += h;
        p.x += shift;
        up[v] = add_node(p);
      }
      pri.add({tri[0], tri[1], tri[2], up[0], up[1], up[2]});
      tri = up;
    }
    // A hex on top whose bottom is the parallelogram over triangle edge e (diagonal = e).
    const int e = o.chain_edge >= 0 ? o.chain_edge : static_cast<int>(rng() % 3);  // edge (tri[e], tri[e+1])
    const std::int32_t P = tri[e], Q = tri[(e + 1) % 3], R = tri[(e + 2) % 3];
    // Parallelogram (P, Q, R, X) with diagonal P-R... we want diagonal = edge (P,Q): use (P, R, Q, X).
    const Vec3 X = m.nodes[static_cast<std::size_t>(P)] + m.nodes[static_cast<std::size_t>(Q)] -
                   m.nodes[static_cast<std::size_t>(R)];
    const std::int32_t x = add_node(X);
    std::array<std::int32_t, 4> base = {P, R, Q, x};
    // Orient counter-clockwise seen from above.
    const Vec3 n0 = cross(m.nodes[static_cast<std::size_t>(base[1])] - m.nodes[static_cast<std::size_t>(base[0])],
                          m.nodes[static_cast<std::size_t>(base[3])] - m.nodes[static_cast<std::size_t>(base[0])]);
    if (n0.z < 0) std::swap(base[1], base[3]);
    std::array<std::int32_t, 4> top{};
    for (int v = 0; v < 4; ++v) {
      Vec3 p = m.nodes[static_cast<std::size_t>(base[v])];
      p.z += h;
      top[v] = add_node(p);
    }
    hex.add({base[0], base[1], base[2], base[3], top[0], top[1], top[2], top[3]});
    ++info.hexes;
    const bool consistent = (e == 2);  // the fan edge carried from the bottom is tri edge (0,2)
    (consistent ? info.chains_consistent : info.chains_conflicting)++;
  }
  if (o.three_share) {
    const long t = take_top(1);
    if (t >= 0) {
      const int i = static_cast<int>(t % nx), j = static_cast<int>(t / nx);
      const std::int32_t a = nid(i, j, nz), b = nid(i + 1, j, nz), c = nid(i + 1, j + 1, nz), d = nid(i, j + 1, nz);
      Vec3 X = m.nodes[static_cast<std::size_t>(d)];
      X.z += 0.4;
      const std::int32_t x = add_node(X);
      std::array<std::int32_t, 4> top{};
      const std::array<std::int32_t, 4> base{a, b, c, x};
      for (int v = 0; v < 4; ++v) {
        Vec3 p = m.nodes[static_cast<std::size_t>(base[v])];
        p.z = nz + h + 0.4;
        top[v] = add_node(p);
      }
      hex.add({a, b, c, x, top[0], top[1], top[2], top[3]});
      tet.add({a, c, d, x});  // fills the gap between the two halves a-c-d and a-c-x
      ++info.hexes;
      info.three_share = true;
    }
  }
  if (o.fig18 && nx >= 2) {
    const long t = take_top(2);
    if (t >= 0) {
      const int i = static_cast<int>(t % nx), j = static_cast<int>(t / nx);
      const std::int32_t a = nid(i, j, nz), b = nid(i + 1, j, nz), c = nid(i + 1, j + 1, nz), f = nid(i + 2, j + 1, nz);
      // Parallelogram b, f, c, a (ccw from above: b(1,0) f(2,1) c(1,1) a(0,0)) sharing a-b-c with
      // the first cell's top face and b-c-f with the second's, both with the other diagonal.
      const std::array<std::int32_t, 4> base{b, f, c, a};
      std::array<std::int32_t, 4> top{};
      for (int v = 0; v < 4; ++v) {
        Vec3 p = m.nodes[static_cast<std::size_t>(base[v])];
        p.z = nz + h;
        top[v] = add_node(p);
      }
      hex.add({base[0], base[1], base[2], base[3], top[0], top[1], top[2], top[3]});
      ++info.hexes;
      info.fig18 = true;
    }
  }
  if (o.flip_one && hex.size() > 0) {
    auto e = hex.element(rng() % hex.size());
    std::swap(e[1], e[3]);
    std::swap(e[5], e[7]);
    info.flipped = true;
  }
  if (o.break_one && hex.size() > 0) {
    auto e = hex.element(rng() % hex.size());
    std::swap(e[0], e[1]);
    info.unlegalisable = true;
  }
  m.remove_empty_blocks();
  if (info_out) *info_out = info;
  return m;
}

}  // namespace hc::gen
