#include "mesh/mesh.h"

#include <algorithm>
#include <stdexcept>

#include "mesh/element_tables.h"
#include "util/error.h"

namespace hc {

int nodes_per_element(ElemType t) {
  switch (t) {
    case ElemType::Tet4: return 4;
    case ElemType::Pyramid5: return 5;
    case ElemType::Prism6: return 6;
    case ElemType::Hex8: return 8;
    case ElemType::Tet10: return 10;
    case ElemType::Prism15: return 15;
    case ElemType::Hex20: return 20;
  }
  return 0;
}

int corners_per_element(ElemType t) { return nodes_per_element(linear_type(t)); }

bool is_quadratic(ElemType t) {
  return t == ElemType::Tet10 || t == ElemType::Prism15 || t == ElemType::Hex20;
}

ElemType linear_type(ElemType t) {
  switch (t) {
    case ElemType::Tet10: return ElemType::Tet4;
    case ElemType::Prism15: return ElemType::Prism6;
    case ElemType::Hex20: return ElemType::Hex8;
    default: return t;
  }
}

ElemType quadratic_type(ElemType t) {
  switch (t) {
    case ElemType::Tet4: case ElemType::Tet10: return ElemType::Tet10;
    case ElemType::Prism6: case ElemType::Prism15: return ElemType::Prism15;
    case ElemType::Hex8: case ElemType::Hex20: return ElemType::Hex20;
    case ElemType::Pyramid5: break;
  }
  throw Error(ErrorKind::Internal, "quadratic_type: pyramid5 has no quadratic form here");
}

const char* to_string(ElemType t) {
  switch (t) {
    case ElemType::Tet4: return "tet4";
    case ElemType::Pyramid5: return "pyramid5";
    case ElemType::Prism6: return "prism6";
    case ElemType::Hex8: return "hex8";
    case ElemType::Tet10: return "tet10";
    case ElemType::Prism15: return "prism15";
    case ElemType::Hex20: return "hex20";
  }
  return "?";
}

const ElementTable& element_table(ElemType t) {
  using namespace tables;
  static const ElementTable tet{kTetFaces, kTetEdges, kTetCorners};
  static const ElementTable pyr{kPyramidFaces, kPyramidEdges, kPyramidCorners};
  static const ElementTable pri{kPrismFaces, kPrismEdges, kPrismCorners};
  static const ElementTable hex{kHexFaces, kHexEdges, kHexCorners};
  switch (linear_type(t)) {
    case ElemType::Tet4: return tet;
    case ElemType::Pyramid5: return pyr;
    case ElemType::Prism6: return pri;
    default: return hex;
  }
}

void ElementBlock::add(std::span<const std::int32_t> nodes, std::int32_t region_id) {
  if (static_cast<int>(nodes.size()) != nodes_per_element(type))
    throw Error(ErrorKind::Internal, std::string("ElementBlock::add: wrong node count for ") +
                                         to_string(type));
  conn.insert(conn.end(), nodes.begin(), nodes.end());
  if (region_id >= 0 && region.empty() && size() > 1) region.assign(size() - 1, 0);
  if (region_id >= 0 || !region.empty()) region.push_back(std::max(region_id, 0));
}

std::size_t Mesh::num_elements() const {
  std::size_t n = 0;
  for (const auto& b : blocks) n += b.size();
  return n;
}

std::size_t Mesh::num_elements(ElemType t) const {
  std::size_t n = 0;
  for (const auto& b : blocks)
    if (b.type == t) n += b.size();
  return n;
}

ElementBlock& Mesh::block(ElemType t) {
  for (auto& b : blocks)
    if (b.type == t) return b;
  blocks.push_back(ElementBlock{t, {}, {}});
  return blocks.back();
}

std::size_t Mesh::global_id(ElemRef r) const {
  std::size_t id = 0;
  for (std::uint32_t b = 0; b < r.block; ++b) id += blocks[b].size();
  return id + r.index;
}

ElemRef Mesh::ref(std::size_t global) const {
  for (std::uint32_t b = 0; b < blocks.size(); ++b) {
    const std::size_t n = blocks[b].size();
    if (global < n) return ElemRef{b, static_cast<std::uint32_t>(global)};
    global -= n;
  }
  throw Error(ErrorKind::Internal, "Mesh::ref: element id out of range");
}

bool Mesh::has_regions() const {
  return std::any_of(blocks.begin(), blocks.end(), [](const auto& b) { return !b.region.empty(); });
}

void Mesh::remove_empty_blocks() {
  std::erase_if(blocks, [](const ElementBlock& b) { return b.conn.empty(); });
}

}  // namespace hc
