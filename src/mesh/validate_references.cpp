#include "mesh/validate_references.h"

#include <fmt/format.h>

#include <vector>

#include "util/error.h"

namespace hc {

void validate_references(const Mesh& m) {
  const auto num_nodes = static_cast<std::int64_t>(m.nodes.size());
  std::size_t gid = 0;
  for (const auto& blk : m.blocks) {
    const auto npe = static_cast<std::size_t>(nodes_per_element(blk.type));
    for (std::size_t i = 0; i < blk.conn.size(); ++i) {
      const std::int32_t v = blk.conn[i];
      if (v < 0 || v >= num_nodes)
        throw Error(ErrorKind::BadInput, fmt::format("element refers to node {} but the mesh has {} nodes", v, num_nodes),
                    Location{{}, -1, static_cast<std::int64_t>(gid + i / npe)},
                    "the mesh is inconsistent; re-export it");
      if (!is_finite(m.nodes[static_cast<std::size_t>(v)]))
        throw Error(ErrorKind::BadInput, fmt::format("node {} has a non-finite coordinate", v),
                    Location{{}, -1, static_cast<std::int64_t>(gid + i / npe)},
                    "the mesh is inconsistent; re-export it");
    }
    gid += blk.size();
  }
}

}  // namespace hc
