#include "mesher/tetrahedralize.h"

#include <tetgen.h>

#include <fmt/format.h>

#include <array>
#include <cmath>
#include <string>
#include <utility>

#include "mesh/geometry.h"
#include "mesher/mesh_size.h"
#include "util/error.h"

namespace hc {

namespace {

// TetGen terminates with `throw int` in library mode; these are its own meanings of the codes.
Error tetgen_error(int code) {
  switch (code) {
    case 1: return Error(ErrorKind::Internal, "TetGen ran out of memory", {}, "use a larger --size");
    case 2: return Error(ErrorKind::Internal, "TetGen reported an internal error (code 2)");
    case 3:
      return Error(ErrorKind::BadInput, "TetGen found a self-intersection in the surface", {},
                   "the surface must not intersect itself; fix it in the CAD/STL source");
    case 4:
      return Error(ErrorKind::BadInput, "TetGen found an input feature smaller than its tolerance", {},
                   "two surface edges or vertices nearly touch; fix the surface or use a smaller --size");
    case 5:
      return Error(ErrorKind::BadInput, "TetGen found two surface facets too close to each other", {},
                   "the surface has nearly touching sheets; fix the surface");
    case 10: return Error(ErrorKind::BadInput, "TetGen rejected the input surface (code 10)");
    default: return Error(ErrorKind::Internal, fmt::format("TetGen failed with code {}", code));
  }
}

}  // namespace

Mesh tetrahedralize(const Surface& surface, std::span<const Vec3> interior_points, std::span<const Vec3> holes,
                    const TetgenOptions& opt, TetgenReport* report) {
  if (surface.triangles.size() < 4)
    throw Error(ErrorKind::BadInput, "the surface has fewer than 4 triangles: it encloses no volume");
  const std::size_t nsurf = surface.vertices.size();

  // tetgenio frees its arrays with delete[] in its destructor, so they are allocated with new[].
  // The interior points go in as isolated PLC vertices, not with -i: TetGen 1.5.0's -i path
  // (insertconstrainedpoints) crashes on some lattices.
  tetgenio in, out;
  const std::size_t npts = nsurf + interior_points.size();
  in.firstnumber = 0;
  in.numberofpoints = static_cast<int>(npts);
  in.pointlist = new REAL[npts * 3];
  for (std::size_t i = 0; i < npts; ++i) {
    const Vec3& p = i < nsurf ? surface.vertices[i] : interior_points[i - nsurf];
    for (int k = 0; k < 3; ++k) in.pointlist[3 * i + static_cast<std::size_t>(k)] = p[k];
  }
  in.numberoffacets = static_cast<int>(surface.triangles.size());
  in.facetlist = new tetgenio::facet[surface.triangles.size()];
  for (std::size_t f = 0; f < surface.triangles.size(); ++f) {
    tetgenio::facet& fa = in.facetlist[f];
    tetgenio::init(&fa);
    fa.numberofpolygons = 1;
    fa.polygonlist = new tetgenio::polygon[1];
    tetgenio::init(&fa.polygonlist[0]);
    fa.polygonlist[0].numberofvertices = 3;
    fa.polygonlist[0].vertexlist = new int[3];
    for (int k = 0; k < 3; ++k) fa.polygonlist[0].vertexlist[k] = surface.triangles[f][static_cast<std::size_t>(k)];
  }
  if (!holes.empty()) {
    in.numberofholes = static_cast<int>(holes.size());
    in.holelist = new REAL[holes.size() * 3];
    for (std::size_t i = 0; i < holes.size(); ++i)
      for (int k = 0; k < 3; ++k) in.holelist[3 * i + static_cast<std::size_t>(k)] = holes[i][k];
  }

  // p: PLC; Y: no Steiner point on the boundary (the surface triangles stay as they are);
  // z: zero-based; Q: quiet; q/a: quality and volume bounds.
  std::string sw = "pYzQ";
  if (opt.radius_edge > 0) {
    sw += fmt::format("q{:g}", opt.radius_edge);
    if (opt.min_dihedral_deg > 0) sw += fmt::format("/{:g}", opt.min_dihedral_deg);
  }
  if (opt.max_volume > 0) sw += fmt::format("a{:g}", opt.max_volume);

  tetgenbehavior b;
  std::string args = sw;
  if (!b.parse_commandline(args.data())) throw Error(ErrorKind::Internal, "TetGen rejected the switches " + sw);
  try {
    ::tetrahedralize(&b, &in, &out, nullptr, nullptr);
  } catch (int code) {
    throw tetgen_error(code);
  }
  if (out.numberoftetrahedra <= 0 || out.numberofcorners != 4)
    throw Error(ErrorKind::Internal, "TetGen produced no tetrahedra");

  // Keep only the nodes the tets use, surface vertices first in their order (TetGen keeps the
  // input points first).
  const auto np = static_cast<std::size_t>(out.numberofpoints);
  const auto nt = static_cast<std::size_t>(out.numberoftetrahedra);
  std::vector<char> used(np, 0);
  for (std::size_t i = 0; i < nt * 4; ++i) used[static_cast<std::size_t>(out.tetrahedronlist[i])] = 1;
  for (std::size_t i = 0; i < nsurf && i < np; ++i)
    if (!used[i]) throw Error(ErrorKind::Internal, fmt::format("TetGen left surface vertex {} out of the mesh", i));
  std::vector<std::int32_t> id(np, -1);
  Mesh m;
  m.nodes.reserve(np);
  for (std::size_t i = 0; i < np; ++i) {
    if (!used[i]) continue;
    id[i] = static_cast<std::int32_t>(m.nodes.size());
    m.nodes.push_back({out.pointlist[3 * i], out.pointlist[3 * i + 1], out.pointlist[3 * i + 2]});
  }
  ElementBlock& blk = m.block(ElemType::Tet4);
  blk.conn.reserve(nt * 4);
  double filled = 0;
  for (std::size_t t = 0; t < nt; ++t) {
    std::array<std::int32_t, 4> v{};
    for (std::size_t k = 0; k < 4; ++k) v[k] = id[static_cast<std::size_t>(out.tetrahedronlist[4 * t + k])];
    const double vol = tet_volume(m.nodes[v[0]], m.nodes[v[1]], m.nodes[v[2]], m.nodes[v[3]]);
    if (vol < 0) std::swap(v[2], v[3]);
    filled += std::abs(vol);
    blk.add(v);
  }
  // The tets must fill exactly what the surface encloses (voids subtracted): a hole point outside
  // its void, or one TetGen did not honour, empties the solid or fills a void.
  const double enclosed = enclosed_volume(surface, surface.vertices.front());
  if (!(std::abs(filled - enclosed) <= 1e-8 * std::abs(enclosed)))
    throw Error(ErrorKind::Internal,
                fmt::format("TetGen's tets fill a volume of {:.6g} where the surface encloses {:.6g} ({} hole points): a "
                            "void was filled or the solid emptied",
                            filled, enclosed, holes.size()));

  if (report) {
    report->surface_points = nsurf;
    report->surface_triangles = surface.triangles.size();
    report->inserted_points = interior_points.size();
    report->nodes = m.nodes.size();
    report->tets = nt;
    report->interior_nodes = m.nodes.size() - nsurf;
    report->unused_points = np - m.nodes.size();
    report->switches = sw;
  }
  return m;
}

}  // namespace hc
