// The per-format readers and writers behind read_mesh / write_mesh (mesh_io.cpp dispatches by
// extension), plus what the readers share: file-id -> index maps and an element collector that
// restores file order. Internal to src/io.
#pragma once

#include <cstdint>
#include <ostream>
#include <string>
#include <string_view>
#include <unordered_map>
#include <vector>

#include "mesh/mesh.h"
#include "util/error.h"

namespace hc::io {

// Readers parse a whole file held in memory; name is used in error messages.
Mesh read_msh(std::string_view data, const std::string& name);  // 4.1 and 2.2, ASCII
Mesh read_vtu(std::string_view data, const std::string& name);
Mesh read_vtk_legacy(std::string_view data, const std::string& name);
Mesh read_medit(std::string_view data, const std::string& name);
Mesh read_abaqus_text(std::string_view data, const std::string& name);

void write_msh41(std::ostream& os, const Mesh& m);
void write_vtu(std::ostream& os, const Mesh& m);
void write_vtk_legacy(std::ostream& os, const Mesh& m);
void write_medit(std::ostream& os, const Mesh& m);

// Maps the ids a file gives its nodes (any integers) to 0-based indices.
class IdMap {
 public:
  // Dense storage for ids up to about 4 x expected, a hash map beyond.
  explicit IdMap(std::size_t expected = 0) : dense_limit_(4 * static_cast<std::int64_t>(expected) + 4096) {}
  // False when the id is already taken.
  bool add(std::int64_t id, std::int32_t index);
  // -1 when unknown.
  std::int32_t find(std::int64_t id) const;

 private:
  std::int64_t dense_limit_;
  std::vector<std::int32_t> dense_;
  std::unordered_map<std::int64_t, std::int32_t> sparse_;
};

// Collects elements as they come (any type order, optional file ids and regions) and builds the
// Mesh: blocks in order of first appearance, elements of one type sorted by file id (stable).
class ElementCollector {
 public:
  // nodes: our order, already 0-based. region < 0: none. id: the file's element id (or running index).
  void add(ElemType t, const std::int32_t* nodes, std::int64_t id, std::int32_t region);
  std::size_t size() const { return count_; }
  // Moves everything into m.blocks.
  void finish(Mesh& m);

 private:
  struct Pending {
    ElemType type;
    std::vector<std::int32_t> conn;
    std::vector<std::int32_t> region;
    std::vector<std::int64_t> id;
    bool any_region = false;
  };
  std::vector<Pending> blocks_;
  int slot_[kNumElemTypes] = {-1, -1, -1, -1, -1, -1, -1};
  std::size_t count_ = 0;
};

// Checks every node index of every element is inside [0, nodes) and every coordinate is finite;
// throws kind (BadInput for what a reader produced, Internal before writing) naming the element.
void check_node_refs(const Mesh& m, const std::string& name, ErrorKind kind = ErrorKind::BadInput);

}  // namespace hc::io
