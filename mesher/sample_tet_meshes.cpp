#include "sample_tet_meshes.h"

#include <random>
#include <utility>

#include <tetgen.h>

#include "mesh/geometry.h"
#include "util/error.h"

namespace hc {

namespace {
void add_positive(Mesh& m, std::int32_t a, std::int32_t b, std::int32_t c, std::int32_t d) {
  if (tet_volume(m.nodes[a], m.nodes[b], m.nodes[c], m.nodes[d]) < 0) std::swap(c, d);
  m.block(ElemType::Tet4).add({a, b, c, d});
}
}  // namespace

Mesh structured_tet_block(int nx, int ny, int nz, CubeSplit split) {
  Mesh m;
  const auto id = [&](int i, int j, int k) { return static_cast<std::int32_t>(i + (nx + 1) * (j + (ny + 1) * k)); };
  for (int k = 0; k <= nz; ++k)
    for (int j = 0; j <= ny; ++j)
      for (int i = 0; i <= nx; ++i) m.nodes.push_back({double(i), double(j), double(k)});
  for (int k = 0; k < nz; ++k)
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i < nx; ++i) {
        // Corner c(bits) = node at (i + bit0, j + bit1, k + bit2).
        const auto c = [&](int bits) { return id(i + (bits & 1), j + ((bits >> 1) & 1), k + ((bits >> 2) & 1)); };
        if (split == CubeSplit::Six) {
          // Kuhn split: the six paths from corner 0 to corner 7 through the axes in every order.
          const int axes[6][3] = {{1, 2, 4}, {1, 4, 2}, {2, 1, 4}, {2, 4, 1}, {4, 1, 2}, {4, 2, 1}};
          for (const auto& a : axes) add_positive(m, c(0), c(a[0]), c(a[0] | a[1]), c(7));
        } else {
          // Central tet on the corners of one parity, flipped cube by cube so that face diagonals match.
          const bool even = ((i + j + k) % 2) == 0;
          const int centre[4] = {even ? 0 : 1, even ? 3 : 2, even ? 5 : 4, even ? 6 : 7};
          add_positive(m, c(centre[0]), c(centre[1]), c(centre[2]), c(centre[3]));
          for (int corner = 0; corner < 8; ++corner) {
            const bool in_centre = corner == centre[0] || corner == centre[1] || corner == centre[2] || corner == centre[3];
            if (!in_centre) add_positive(m, c(corner), c(corner ^ 1), c(corner ^ 2), c(corner ^ 4));
          }
        }
      }
  return m;
}

Mesh jittered_lattice_tets(int nx, int ny, int nz, double jitter, std::uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-jitter, jitter);
  tetgenio in, out;
  in.numberofpoints = (nx + 1) * (ny + 1) * (nz + 1);
  in.pointlist = new REAL[static_cast<std::size_t>(in.numberofpoints) * 3];
  int p = 0;
  const int n[3] = {nx, ny, nz};
  for (int k = 0; k <= nz; ++k)
    for (int j = 0; j <= ny; ++j)
      for (int i = 0; i <= nx; ++i) {
        const int ijk[3] = {i, j, k};
        for (int a = 0; a < 3; ++a) {
          const bool on_face = ijk[a] == 0 || ijk[a] == n[a];
          in.pointlist[p++] = ijk[a] + (on_face ? 0.0 : u(rng));
        }
      }
  try {
    char sw[] = "Q";
    tetrahedralize(sw, &in, &out);
  } catch (int code) {
    throw Error(ErrorKind::Internal, "TetGen failed on the lattice points (code " + std::to_string(code) + ")");
  }
  Mesh m;
  for (int i = 0; i < out.numberofpoints; ++i)
    m.nodes.push_back({out.pointlist[3 * i], out.pointlist[3 * i + 1], out.pointlist[3 * i + 2]});
  for (int t = 0; t < out.numberoftetrahedra; ++t) {
    const int* v = out.tetrahedronlist + 4 * t;
    add_positive(m, v[0] - out.firstnumber, v[1] - out.firstnumber, v[2] - out.firstnumber, v[3] - out.firstnumber);
  }
  return m;
}

}  // namespace hc
