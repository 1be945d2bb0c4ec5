// Writes the fuzzers' seed corpus: small files our writers produce (every format, every element
// type it holds, with regions), an ASCII and a binary STL, and a hand-written Gmsh 2.2 file.
// Usage: fuzz_seeds DIR  (creates DIR/<reader>/...)
#include <filesystem>
#include <fstream>
#include <iostream>

#include "../io_test_mesh.h"
#include "io/mesh_io.h"

namespace fs = std::filesystem;

int main(int argc, char** argv) {
  if (argc != 2) {
    std::cerr << "usage: fuzz_seeds DIR\n";
    return 2;
  }
  const fs::path dir = argv[1];
  for (const char* r : {"stl", "msh", "vtu", "vtk", "inp", "medit"}) fs::create_directories(dir / r);
  using hc::ElemType;
  const hc::Mesh all = hc::iotest::every_type_mesh(hc::iotest::all_types());
  const hc::Mesh no_pyr = hc::iotest::every_type_mesh({ElemType::Tet4, ElemType::Prism6, ElemType::Hex8,
                                                       ElemType::Tet10, ElemType::Prism15, ElemType::Hex20});
  const hc::Mesh linear = hc::iotest::every_type_mesh({ElemType::Tet4, ElemType::Pyramid5, ElemType::Prism6,
                                                       ElemType::Hex8});
  const hc::Mesh plain = hc::iotest::every_type_mesh({ElemType::Hex8, ElemType::Tet4}, false);
  hc::write_mesh(dir / "msh/all.msh", all);
  hc::write_mesh(dir / "msh/plain.msh", plain);
  hc::write_mesh(dir / "vtu/all.vtu", all);
  hc::write_mesh(dir / "vtu/plain.vtu", plain);
  hc::write_mesh(dir / "vtk/all.vtk", all);
  hc::write_mesh(dir / "vtk/plain.vtk", plain);
  hc::write_mesh(dir / "inp/no_pyramid.inp", no_pyr);
  hc::write_mesh(dir / "inp/plain.inp", plain);
  hc::write_mesh(dir / "medit/linear.mesh", linear);
  hc::write_mesh(dir / "medit/plain.mesh", plain);
  std::ofstream(dir / "msh/v22.msh") << "$MeshFormat\n2.2 0 8\n$EndMeshFormat\n"
                                        "$PhysicalNames\n1\n3 1 \"region_0\"\n$EndPhysicalNames\n"
                                        "$Nodes\n5\n1 0 0 0\n2 1 0 0\n3 0 1 0\n4 0 0 1\n5 1 1 1\n$EndNodes\n"
                                        "$Elements\n2\n1 4 2 1 1 1 2 3 4\n2 4 2 1 1 2 3 4 5\n$EndElements\n";
  // A closed tetrahedron surface, outward.
  hc::Surface s;
  s.vertices = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
  s.triangles = {{0, 2, 1}, {0, 1, 3}, {0, 3, 2}, {1, 2, 3}};
  hc::write_stl(dir / "stl/tet_binary.stl", s, false);
  hc::write_stl(dir / "stl/tet_ascii.stl", s, true);
  return 0;
}
