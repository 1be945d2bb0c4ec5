// Meshes the FE tests build themselves: structured hex / prism / tet blocks, a hex cylinder, box
// and cylinder surfaces.
#pragma once

#include <algorithm>
#include <cmath>
#include <vector>

#include "mesh/mesh.h"

namespace hc::fe_test {

// nx x ny x nz hexes filling [0,lx] x [0,ly] x [0,lz].
inline Mesh hex_block(int nx, int ny, int nz, double lx, double ly, double lz) {
  Mesh m;
  for (int k = 0; k <= nz; ++k)
    for (int j = 0; j <= ny; ++j)
      for (int i = 0; i <= nx; ++i) m.nodes.push_back({lx * i / nx, ly * j / ny, lz * k / nz});
  auto id = [&](int i, int j, int k) { return i + (nx + 1) * (j + (ny + 1) * k); };
  auto& b = m.block(ElemType::Hex8);
  for (int k = 0; k < nz; ++k)
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i < nx; ++i)
        b.add({id(i, j, k), id(i + 1, j, k), id(i + 1, j + 1, k), id(i, j + 1, k), id(i, j, k + 1),
               id(i + 1, j, k + 1), id(i + 1, j + 1, k + 1), id(i, j + 1, k + 1)});
  return m;
}

// The same block with every hex split into two prisms (bottom quad split along 0-2).
inline Mesh prism_block(int nx, int ny, int nz, double lx, double ly, double lz) {
  Mesh h = hex_block(nx, ny, nz, lx, ly, lz);
  Mesh m;
  m.nodes = h.nodes;
  auto& p = m.block(ElemType::Prism6);
  for (std::size_t e = 0; e < h.blocks[0].size(); ++e) {
    const auto n = h.blocks[0].element(e);
    // Triangles 0-1-2 and 0-2-3 of the bottom quad, extruded to the top.
    p.add({n[0], n[1], n[2], n[4], n[5], n[6]});
    p.add({n[0], n[2], n[3], n[4], n[6], n[7]});
  }
  return m;
}

// Kuhn split of every hex into six tets along the diagonal 0-6: conformal between hexes of a block.
inline Mesh tet_block(int nx, int ny, int nz, double lx, double ly, double lz) {
  Mesh h = hex_block(nx, ny, nz, lx, ly, lz);
  Mesh m;
  m.nodes = h.nodes;
  auto& t = m.block(ElemType::Tet4);
  static constexpr int kuhn[6][4] = {{0, 1, 2, 6}, {0, 2, 3, 6}, {0, 3, 7, 6}, {0, 7, 4, 6}, {0, 4, 5, 6}, {0, 5, 1, 6}};
  for (std::size_t e = 0; e < h.blocks[0].size(); ++e) {
    const auto n = h.blocks[0].element(e);
    for (const auto& k : kuhn) {
      std::int32_t v[4] = {n[k[0]], n[k[1]], n[k[2]], n[k[3]]};
      // Orient positively.
      const Vec3 a = m.nodes[v[0]], b = m.nodes[v[1]], c = m.nodes[v[2]], d = m.nodes[v[3]];
      if (triple(b - a, c - a, d - a) < 0) std::swap(v[1], v[2]);
      t.add({v[0], v[1], v[2], v[3]});
    }
  }
  return m;
}

// Closed triangulated box surface [0,lx]x[0,ly]x[0,lz], outward, each side split n x n.
inline Surface box_surface(double lx, double ly, double lz, int n = 1) {
  Surface s;
  auto quad = [&](Vec3 o, Vec3 u, Vec3 v) {  // u x v outward
    const auto base = static_cast<std::int32_t>(s.vertices.size());
    for (int j = 0; j <= n; ++j)
      for (int i = 0; i <= n; ++i) s.vertices.push_back(o + u * (double(i) / n) + v * (double(j) / n));
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i) {
        const std::int32_t a = base + i + (n + 1) * j, b = a + 1, c = a + n + 2, d = a + n + 1;
        s.triangles.push_back({a, b, c});
        s.triangles.push_back({a, c, d});
      }
  };
  quad({0, 0, 0}, {0, ly, 0}, {lx, 0, 0});    // z = 0, normal -z
  quad({0, 0, lz}, {lx, 0, 0}, {0, ly, 0});   // z = lz
  quad({0, 0, 0}, {lx, 0, 0}, {0, 0, lz});    // y = 0
  quad({0, ly, 0}, {0, 0, lz}, {lx, 0, 0});   // y = ly
  quad({0, 0, 0}, {0, 0, lz}, {0, ly, 0});    // x = 0
  quad({lx, 0, 0}, {0, ly, 0}, {0, 0, lz});   // x = lx
  return s;  // vertices along shared edges are duplicated: fine for projection and patches by normal
}

// Closed box surface with near-square triangles of about size h (vertices shared, outward).
inline Surface box_surface_h(double lx, double ly, double lz, double h) {
  const int nx = std::max(1, static_cast<int>(std::lround(lx / h)));
  const int ny = std::max(1, static_cast<int>(std::lround(ly / h)));
  const int nz = std::max(1, static_cast<int>(std::lround(lz / h)));
  // Grid points on the box's surface only, numbered through a full (nx+1)(ny+1)(nz+1) index.
  Surface s;
  std::vector<std::int32_t> id((nx + 1) * (ny + 1) * (nz + 1), -1);
  auto v = [&](int i, int j, int k) {
    std::int32_t& r = id[i + (nx + 1) * (j + (ny + 1) * k)];
    if (r < 0) {
      r = static_cast<std::int32_t>(s.vertices.size());
      s.vertices.push_back({lx * i / nx, ly * j / ny, lz * k / nz});
    }
    return r;
  };
  auto quad = [&](std::int32_t a, std::int32_t b, std::int32_t c, std::int32_t d) {  // counter-clockwise outside
    s.triangles.push_back({a, b, c});
    s.triangles.push_back({a, c, d});
  };
  for (int i = 0; i < nx; ++i)
    for (int j = 0; j < ny; ++j) {
      quad(v(i, j, 0), v(i, j + 1, 0), v(i + 1, j + 1, 0), v(i + 1, j, 0));
      quad(v(i, j, nz), v(i + 1, j, nz), v(i + 1, j + 1, nz), v(i, j + 1, nz));
    }
  for (int i = 0; i < nx; ++i)
    for (int k = 0; k < nz; ++k) {
      quad(v(i, 0, k), v(i + 1, 0, k), v(i + 1, 0, k + 1), v(i, 0, k + 1));
      quad(v(i, ny, k), v(i, ny, k + 1), v(i + 1, ny, k + 1), v(i + 1, ny, k));
    }
  for (int j = 0; j < ny; ++j)
    for (int k = 0; k < nz; ++k) {
      quad(v(0, j, k), v(0, j, k + 1), v(0, j + 1, k + 1), v(0, j + 1, k));
      quad(v(nx, j, k), v(nx, j + 1, k), v(nx, j + 1, k + 1), v(nx, j, k + 1));
    }
  return s;
}

// A hex mesh of the cylinder x^2 + y^2 <= r^2, 0 <= z <= h: a square core and a ring of
// nr x (4 nq) hexes mapped to the circle.
inline Mesh hex_cylinder(double r, double h, int nq, int nr, int nz) {
  Mesh m;
  const int ns = nq;  // core nodes per side
  // Rings: ring 0 = the square core boundary (half-size a), ring nr = the circle.
  const double a = 0.5 * r;
  const int nper = 4 * ns;
  std::vector<std::array<double, 2>> pts;
  auto core_index = [&](int i, int j) { return i + (ns + 1) * j; };
  for (int j = 0; j <= ns; ++j)
    for (int i = 0; i <= ns; ++i) pts.push_back({-a + 2 * a * i / ns, -a + 2 * a * j / ns});
  // Perimeter of the core, counter-clockwise, as core indices.
  std::vector<int> perim;
  for (int i = 0; i < ns; ++i) perim.push_back(core_index(i, 0));
  for (int j = 0; j < ns; ++j) perim.push_back(core_index(ns, j));
  for (int i = ns; i > 0; --i) perim.push_back(core_index(i, ns));
  for (int j = ns; j > 0; --j) perim.push_back(core_index(0, j));
  std::vector<std::vector<int>> ring(nr + 1);
  ring[0] = perim;
  for (int k = 1; k <= nr; ++k)
    for (int p = 0; p < nper; ++p) {
      const auto s = pts[perim[p]];
      const double t = double(k) / nr, ang = std::atan2(s[1], s[0]);
      const double x = (1 - t) * s[0] + t * r * std::cos(ang), y = (1 - t) * s[1] + t * r * std::sin(ang);
      ring[k].push_back(static_cast<int>(pts.size()));
      pts.push_back({x, y});
    }
  const int np = static_cast<int>(pts.size());
  for (int l = 0; l <= nz; ++l)
    for (const auto& p : pts) m.nodes.push_back({p[0], p[1], h * l / nz});
  auto& b = m.block(ElemType::Hex8);
  auto quad = [&](int q0, int q1, int q2, int q3) {  // counter-clockwise in xy
    for (int l = 0; l < nz; ++l)
      b.add({q0 + np * l, q1 + np * l, q2 + np * l, q3 + np * l, q0 + np * (l + 1), q1 + np * (l + 1),
             q2 + np * (l + 1), q3 + np * (l + 1)});
  };
  for (int j = 0; j < ns; ++j)
    for (int i = 0; i < ns; ++i)
      quad(core_index(i, j), core_index(i + 1, j), core_index(i + 1, j + 1), core_index(i, j + 1));
  for (int k = 0; k < nr; ++k)
    for (int p = 0; p < nper; ++p) {
      const int q = (p + 1) % nper;
      quad(ring[k][p], ring[k + 1][p], ring[k + 1][q], ring[k][q]);
    }
  return m;
}

// A finely faceted closed cylinder surface (n segments), outward.
inline Surface cylinder_surface(double r, double h, int n) {
  Surface s;
  for (int l = 0; l < 2; ++l)
    for (int i = 0; i < n; ++i) {
      const double a = 2 * M_PI * i / n;
      s.vertices.push_back({r * std::cos(a), r * std::sin(a), h * l});
    }
  s.vertices.push_back({0, 0, 0});
  s.vertices.push_back({0, 0, h});
  const int c0 = 2 * n, c1 = 2 * n + 1;
  for (int i = 0; i < n; ++i) {
    const int j = (i + 1) % n;
    s.triangles.push_back({i, j, n + j});
    s.triangles.push_back({i, n + j, n + i});
    s.triangles.push_back({c0, j, i});
    s.triangles.push_back({c1, n + i, n + j});
  }
  return s;
}

}  // namespace hc::fe_test
