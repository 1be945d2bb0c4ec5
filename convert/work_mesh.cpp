#include "convert/work_mesh.h"

#include "mesh/geometry.h"

namespace hc::conv {

WorkMesh to_work_mesh(const Mesh& m) {
  WorkMesh w;
  w.nodes = m.nodes;
  w.has_regions = m.has_regions();
  w.cells.reserve(m.num_elements());
  std::int32_t gid = 0;
  for_each_element(m, [&](ElemRef r, std::span<const std::int32_t> nodes, ElemType t) {
    Cell c;
    c.type = linear_type(t);
    c.n.fill(-1);
    for (int i = 0; i < c.corners(); ++i) c.n[i] = nodes[i];
    const auto& blk = m.blocks[r.block];
    c.region = blk.region.empty() ? -1 : blk.region[r.index];
    c.origin = gid++;
    w.cells.push_back(c);
  });
  return w;
}

Cell make_cell(ElemType t, std::initializer_list<std::int32_t> ids, const Cell& from) {
  Cell c;
  c.type = t;
  c.n.fill(-1);
  int i = 0;
  for (auto v : ids) c.n[i++] = v;
  c.region = from.region;
  c.origin = from.origin;
  return c;
}

double cell_min_sj(const WorkMesh& w, const Cell& c) { return min_scaled_jacobian(c.type, c.nodes(), w.nodes); }

}  // namespace hc::conv
