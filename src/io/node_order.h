// Node-order permutations between our (Abaqus) order and other formats, checked by the
// signed-volume / mid-edge tests in tests/test_io.cpp and by meshio in tests/io_meshio_check.py.
// file[i] = ours[perm[i]]. Internal to src/io.
#pragma once

#include <array>
#include <cstdint>
#include <span>

#include "mesh/mesh.h"

namespace hc::io {

// Gmsh: linear types equal ours. Quadratic ones list mid-edge nodes by edge (0,1),(0,2)/(0,3),...
// (gmsh.info/doc/texinfo "Node ordering"): tet10 swaps the last two; hex20 and prism15 reorder.
inline constexpr std::uint8_t kGmshTet10[] = {0, 1, 2, 3, 4, 5, 6, 7, 9, 8};
inline constexpr std::uint8_t kGmshHex20[] = {0, 1, 2, 3, 4, 5, 6, 7, 8, 11, 16, 9, 17, 10, 18, 19, 12, 15, 13, 14};
inline constexpr std::uint8_t kGmshPrism15[] = {0, 1, 2, 3, 4, 5, 6, 8, 12, 7, 13, 14, 9, 11, 10};
// VTK: vtkWedge's triangle (0,1,2) has its normal pointing away from (3,4,5), ours points towards
// it. vtkQuadraticWedge's parametric corners are (0,0,0),(1,0,0),(0,1,0),(0,0,1).. i.e. ours, so
// VTK_QUADRATIC_WEDGE needs no permutation (VTK source, vtkQuadraticWedge.cxx).
inline constexpr std::uint8_t kVtkWedge[] = {0, 2, 1, 3, 5, 4};

// The permutation for a format and type; empty = identity.
inline std::span<const std::uint8_t> gmsh_order(ElemType t) {
  switch (t) {
    case ElemType::Tet10: return kGmshTet10;
    case ElemType::Hex20: return kGmshHex20;
    case ElemType::Prism15: return kGmshPrism15;
    default: return {};
  }
}
inline std::span<const std::uint8_t> vtk_order(ElemType t) {
  return t == ElemType::Prism6 ? std::span<const std::uint8_t>(kVtkWedge) : std::span<const std::uint8_t>{};
}

// Writes element e (our order) in file order into out.
inline void to_file_order(std::span<const std::uint8_t> perm, std::span<const std::int32_t> e, std::int32_t* out) {
  if (perm.empty()) {
    for (std::size_t i = 0; i < e.size(); ++i) out[i] = e[i];
  } else {
    for (std::size_t i = 0; i < e.size(); ++i) out[i] = e[perm[i]];
  }
}
// Reads element f (file order) into our order.
inline void from_file_order(std::span<const std::uint8_t> perm, std::span<const std::int32_t> f, std::int32_t* out) {
  if (perm.empty()) {
    for (std::size_t i = 0; i < f.size(); ++i) out[i] = f[i];
  } else {
    for (std::size_t i = 0; i < f.size(); ++i) out[perm[i]] = f[i];
  }
}

}  // namespace hc::io
