// The conversion's working model: a flat list of linear cells (tet, prism, hex, pyramid) that the
// input passes (pyramid split, legalisation, conflict fixes) can replace one by one. Every cell
// remembers the input element it came from, so that messages and the report name input ids.
#pragma once

#include <array>
#include <cstdint>
#include <span>
#include <vector>

#include "mesh/mesh.h"

namespace hc::conv {

struct Cell {
  ElemType type = ElemType::Tet4;      // Tet4, Pyramid5, Prism6 or Hex8
  std::array<std::int32_t, 8> n{};     // corner ids, Abaqus order; unused entries -1
  std::int32_t region = -1;            // region id of the input element, -1 when none
  std::int32_t origin = -1;            // global id of the input element it came from

  int corners() const { return corners_per_element(type); }
  std::span<const std::int32_t> nodes() const { return {n.data(), static_cast<std::size_t>(corners())}; }
};

struct WorkMesh {
  std::vector<Vec3> nodes;
  std::vector<Cell> cells;
  bool has_regions = false;
  // Volume the passes added by replacing bilinear quads with triangle pairs (pyramid bases,
  // legalised cells); zero when those quads are planar.
  double volume_change = 0;
};

// Linear corners of every element of m (quadratic elements keep their corners only).
WorkMesh to_work_mesh(const Mesh& m);

// A cell made of the given corner ids, copying region and origin from `from`.
Cell make_cell(ElemType t, std::initializer_list<std::int32_t> ids, const Cell& from);

// Minimum scaled Jacobian of a cell of the working mesh.
double cell_min_sj(const WorkMesh& w, const Cell& c);

}  // namespace hc::conv
