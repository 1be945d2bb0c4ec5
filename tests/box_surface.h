// Closed test boxes: [0,n]^3 with every face split into unit squares of two triangles, each
// corner mapped by f; outward.
#pragma once

#include <array>
#include <map>

#include "mesh/mesh.h"

template <class F>
hc::Surface unit_square_box(int n, F&& f) {
  hc::Surface s;
  std::map<std::array<int, 3>, std::int32_t> id;
  const auto node = [&](int i, int j, int k) {
    const auto [it, fresh] = id.try_emplace({i, j, k}, static_cast<std::int32_t>(s.vertices.size()));
    if (fresh) s.vertices.push_back(f(hc::Vec3{double(i), double(j), double(k)}));
    return it->second;
  };
  // Face normal to axis a at level 0 (outward -a) or n (outward +a).
  for (int a = 0; a < 3; ++a)
    for (int side = 0; side < 2; ++side)
      for (int u = 0; u < n; ++u)
        for (int v = 0; v < n; ++v) {
          std::int32_t q[4];
          const int du[4] = {0, 1, 1, 0}, dv[4] = {0, 0, 1, 1};
          for (int c = 0; c < 4; ++c) {
            std::array<int, 3> p{};
            p[static_cast<std::size_t>(a)] = side * n;
            p[static_cast<std::size_t>((a + 1) % 3)] = u + du[c];
            p[static_cast<std::size_t>((a + 2) % 3)] = v + dv[c];
            q[c] = node(p[0], p[1], p[2]);
          }
          // (a+1, a+2) is right-handed about +a: counter-clockwise seen from +a.
          if (side == 1) {
            s.triangles.push_back({q[0], q[1], q[2]});
            s.triangles.push_back({q[0], q[2], q[3]});
          } else {
            s.triangles.push_back({q[0], q[2], q[1]});
            s.triangles.push_back({q[0], q[3], q[2]});
          }
        }
  return s;
}
