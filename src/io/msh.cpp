// Gmsh MSH: 4.1 ASCII read and write, 2.2 ASCII read. Regions are physical groups: region r is
// written as physical tag r+1 named "region_r" on volume entity r+1; a foreign file's physical
// tag becomes the region (entity tags when the file has no physical groups but several volumes).
#include <algorithm>
#include <map>
#include <set>

#include <fmt/format.h>

#include "io/formats.h"
#include "io/node_order.h"
#include "io/out_buffer.h"
#include "io/text_reader.h"
#include "mesh/geometry.h"
#include "util/error.h"

namespace hc::io {

namespace {

int gmsh_type(ElemType t) {
  switch (t) {
    case ElemType::Tet4: return 4;
    case ElemType::Hex8: return 5;
    case ElemType::Prism6: return 6;
    case ElemType::Pyramid5: return 7;
    case ElemType::Tet10: return 11;
    case ElemType::Hex20: return 17;
    case ElemType::Prism15: return 18;
  }
  return 0;
}

// Our type for a Gmsh volume type; false for types we do not hold.
bool from_gmsh_type(std::int64_t g, ElemType& t) {
  switch (g) {
    case 4: t = ElemType::Tet4; return true;
    case 5: t = ElemType::Hex8; return true;
    case 6: t = ElemType::Prism6; return true;
    case 7: t = ElemType::Pyramid5; return true;
    case 11: t = ElemType::Tet10; return true;
    case 17: t = ElemType::Hex20; return true;
    case 18: t = ElemType::Prism15; return true;
    default: return false;
  }
}

// Gmsh types of dimension 0..2 (points, lines, triangles, quadrangles of any order) are skipped;
// the other volume types (hex27, prism18, pyramid13/14, high order) are refused.
bool is_lower_dim_gmsh_type(std::int64_t g) {
  static const std::set<std::int64_t> lower = {1, 2, 3, 8, 9, 10, 15, 16, 20, 21, 22, 23, 24, 25, 26, 27, 28,
                                               36, 37, 38, 39, 40, 41, 42, 43, 44, 45, 46, 47};
  return lower.count(g) > 0;
}

struct RawElem {
  ElemType type;
  std::int64_t id, phys, entity;
  std::size_t conn;  // offset into the connectivity buffer
};

struct MshReader {
  TextReader r;
  std::vector<Vec3> nodes;
  IdMap ids;
  std::map<std::int64_t, std::string> phys_names;  // 3D physical tag -> name
  std::map<std::int64_t, std::int64_t> volume_phys;  // 3D entity tag -> first physical tag or -1
  bool have_entities = false;
  bool have_nodes = false;
  std::vector<RawElem> elems;
  std::vector<std::int32_t> conn;

  MshReader(std::string_view d, const std::string& name) : r(d, name), ids(0) {}

  std::size_t count(const char* what, std::size_t min_bytes_each = 2) { return r.count(what, min_bytes_each); }

  void end_section(std::string_view name) {
    const auto t = r.token("end of section");
    if (t != fmt::format("$End{}", name))
      r.fail(fmt::format("expected $End{}, found '{}'", name, show(t)), "the section has more or fewer entries than announced");
  }

  void skip_section(std::string_view name) {
    const std::string end = fmt::format("$End{}", name);
    while (!r.at_end()) {
      const auto t = r.token("section end");
      if (t == end) return;
      r.skip_line();
    }
    r.fail(fmt::format("section ${} has no {}", name, end), "the file is truncated");
  }

  void physical_names() {
    const std::size_t n = count("number of physical names");
    for (std::size_t i = 0; i < n; ++i) {
      const auto dim = r.integer("physical dimension");
      const auto tag = r.integer("physical tag");
      auto nm = r.rest_of_line();
      const auto a = nm.find('"'), b = nm.rfind('"');
      if (a == std::string_view::npos || b == a) r.fail("physical name must be in double quotes");
      if (dim == 3) phys_names[tag] = std::string(nm.substr(a + 1, b - a - 1));
    }
    end_section("PhysicalNames");
  }

  void entities() {
    const std::size_t np = count("number of points"), nc = count("number of curves"),
                      ns = count("number of surfaces"), nv = count("number of volumes");
    auto phys_list = [&]() {
      const std::size_t k = count("number of physical tags");
      std::int64_t first = -1;
      for (std::size_t j = 0; j < k; ++j) {
        const auto p = r.integer("physical tag");
        if (j == 0) first = p;
      }
      return first;
    };
    for (std::size_t i = 0; i < np; ++i) {
      r.integer("point tag");
      for (int k = 0; k < 3; ++k) r.real("point coordinate");
      phys_list();
    }
    for (int dim = 1; dim <= 3; ++dim) {
      const std::size_t n = dim == 1 ? nc : (dim == 2 ? ns : nv);
      for (std::size_t i = 0; i < n; ++i) {
        const auto tag = r.integer("entity tag");
        for (int k = 0; k < 6; ++k) r.real("entity bounding box");
        const auto p = phys_list();
        const std::size_t nb = count("number of bounding entities");
        for (std::size_t j = 0; j < nb; ++j) r.integer("bounding entity tag");
        if (dim == 3) volume_phys[tag] = p;
      }
    }
    have_entities = true;
    end_section("Entities");
  }

  void add_node(std::int64_t tag) {
    if (!ids.add(tag, static_cast<std::int32_t>(nodes.size())))
      r.fail(fmt::format("node tag {} appears twice", tag));
    if (nodes.size() >= 0x7fffffff) r.fail("too many nodes");
    nodes.emplace_back();
  }

  void nodes41() {
    const std::size_t nblocks = count("number of node blocks", 8);
    const std::size_t total = count("number of nodes");
    r.integer("minimum node tag");
    r.integer("maximum node tag");
    ids = IdMap(total);
    nodes.reserve(total);
    std::vector<std::int64_t> tags;
    for (std::size_t b = 0; b < nblocks; ++b) {
      const auto dim = r.integer("entity dimension");
      r.integer("entity tag");
      const auto parametric = r.integer("parametric flag");
      const std::size_t n = count("number of nodes in block");
      if (dim < 0 || dim > 3) r.fail(fmt::format("entity dimension {} is not 0..3", dim));
      const std::size_t first = nodes.size();
      for (std::size_t i = 0; i < n; ++i) add_node(r.integer("node tag"));
      const int extra = parametric ? static_cast<int>(dim) : 0;
      for (std::size_t i = 0; i < n; ++i) {
        auto& p = nodes[first + i];
        p.x = r.real("x coordinate");
        p.y = r.real("y coordinate");
        p.z = r.real("z coordinate");
        for (int k = 0; k < extra; ++k) r.real("parametric coordinate");
      }
    }
    if (nodes.size() != total)
      r.fail(fmt::format("$Nodes announces {} nodes but its blocks hold {}", total, nodes.size()));
    have_nodes = true;
    end_section("Nodes");
  }

  void nodes22() {
    const std::size_t n = count("number of nodes", 8);
    ids = IdMap(n);
    nodes.reserve(n);
    for (std::size_t i = 0; i < n; ++i) {
      add_node(r.integer("node id"));
      auto& p = nodes.back();
      p.x = r.real("x coordinate");
      p.y = r.real("y coordinate");
      p.z = r.real("z coordinate");
    }
    have_nodes = true;
    end_section("Nodes");
  }

  void element_nodes(ElemType t, std::int64_t id) {
    const int n = nodes_per_element(t);
    const auto perm = gmsh_order(t);
    std::int32_t f[20];
    for (int k = 0; k < n; ++k) {
      const auto tag = r.integer("element node tag");
      const auto idx = ids.find(tag);
      if (idx < 0) r.fail(fmt::format("element {} names node {}, which is not in $Nodes", id, tag));
      f[k] = idx;
    }
    const std::size_t off = conn.size();
    conn.resize(off + static_cast<std::size_t>(n));
    from_file_order(perm, std::span<const std::int32_t>(f, static_cast<std::size_t>(n)), conn.data() + off);
  }

  void need_nodes() {
    if (!have_nodes) r.fail("$Elements comes before $Nodes");
  }

  void elements41() {
    need_nodes();
    const std::size_t nblocks = count("number of element blocks", 8);
    count("number of elements");
    r.integer("minimum element tag");
    r.integer("maximum element tag");
    for (std::size_t b = 0; b < nblocks; ++b) {
      const auto dim = r.integer("entity dimension");
      const auto ent = r.integer("entity tag");
      const auto gt = r.integer("element type");
      const std::size_t n = count("number of elements in block");
      ElemType t{};
      if (!from_gmsh_type(gt, t)) {
        if (dim < 3 && is_lower_dim_gmsh_type(gt)) {
          r.skip_line();
          for (std::size_t i = 0; i < n; ++i) {
            if (r.at_end()) r.fail("unexpected end of file in an element block", "the file is truncated");
            r.skip_line();
          }
          continue;
        }
        r.fail(fmt::format("element type {} is not supported", gt),
               "hexconform reads tet4/10, hex8/20, prism6/15 and pyramid5 (Gmsh types 4, 5, 6, 7, 11, 17, 18)");
      }
      if (dim != 3) r.fail(fmt::format("volume element type {} on an entity of dimension {}", gt, dim));
      const auto it = volume_phys.find(ent);
      const std::int64_t phys = it == volume_phys.end() ? -1 : it->second;
      for (std::size_t i = 0; i < n; ++i) {
        const auto id = r.integer("element tag");
        const std::size_t off = conn.size();
        element_nodes(t, id);
        elems.push_back({t, id, phys, ent, off});
      }
    }
    end_section("Elements");
  }

  void elements22() {
    need_nodes();
    const std::size_t n = count("number of elements", 8);
    for (std::size_t i = 0; i < n; ++i) {
      const auto id = r.integer("element id");
      const auto gt = r.integer("element type");
      ElemType t{};
      if (!from_gmsh_type(gt, t)) {
        if (is_lower_dim_gmsh_type(gt)) {
          r.skip_line();
          continue;
        }
        r.fail(fmt::format("element type {} is not supported", gt),
               "hexconform reads tet4/10, hex8/20, prism6/15 and pyramid5 (Gmsh types 4, 5, 6, 7, 11, 17, 18)");
      }
      const std::size_t ntags = count("number of tags");
      std::int64_t phys = 0, ent = 0;
      for (std::size_t k = 0; k < ntags; ++k) {
        const auto v = r.integer("element tag");
        if (k == 0) phys = v;
        if (k == 1) ent = v;
      }
      const std::size_t off = conn.size();
      element_nodes(t, id);
      elems.push_back({t, id, phys > 0 ? phys : -1, ent, off});
    }
    end_section("Elements");
  }

  std::int32_t region_of_phys(std::int64_t p) const {
    const auto it = phys_names.find(p);
    if (it != phys_names.end() && it->second.rfind("region_", 0) == 0) {
      std::int64_t v;
      if (parse_int(std::string_view(it->second).substr(7), v) && v >= 0 && v <= 0x7fffffff)
        return static_cast<std::int32_t>(v);
    }
    return static_cast<std::int32_t>(std::clamp<std::int64_t>(p, 0, 0x7fffffff));
  }

  Mesh run() {
    bool have_format = false, v41 = false, have_elements = false;
    while (!r.at_end()) {
      const auto sec = r.token("section");
      if (sec.size() < 2 || sec[0] != '$') r.fail(fmt::format("expected a $Section, found '{}'", show(sec)));
      const auto name = sec.substr(1);
      if (name == "MeshFormat") {
        const auto ver = r.token("format version");
        const auto ft = r.integer("file type");
        r.integer("data size");
        if (ft != 0) r.fail("binary MSH is not supported", "save the mesh as ASCII MSH 4.1 or 2.2");
        if (ver == "4.1") v41 = true;
        else if (ver.substr(0, 2) == "2." || ver == "2") v41 = false;
        else r.fail(fmt::format("MSH version {} is not supported", show(ver)), "use MSH 4.1 or 2.2");
        have_format = true;
        end_section("MeshFormat");
        continue;
      }
      if (!have_format) r.fail("the file does not start with $MeshFormat", "not a Gmsh MSH file");
      if (name == "PhysicalNames") physical_names();
      else if (name == "Entities" && v41) entities();
      else if (name == "Nodes") v41 ? nodes41() : nodes22();
      else if (name == "Elements") {
        v41 ? elements41() : elements22();
        have_elements = true;
      } else if (name == "PartitionedEntities") r.fail("partitioned MSH files are not supported");
      else skip_section(name);
    }
    if (!have_format) r.fail("no $MeshFormat section", "not a Gmsh MSH file");
    if (!have_elements) r.fail("no $Elements section");
    if (!v41) {
      // A 2.2 file: elementary tags stand in for regions when there is no physical group.
      std::set<std::int64_t> ents;
      for (const auto& e : elems) ents.insert(e.entity);
      const bool any_phys = std::any_of(elems.begin(), elems.end(), [](const RawElem& e) { return e.phys > 0; });
      if (!any_phys && ents.size() > 1)
        for (auto& e : elems) e.phys = -2;
    } else if (have_entities) {
      const bool any_phys = std::any_of(volume_phys.begin(), volume_phys.end(), [](auto& kv) { return kv.second > 0; });
      std::set<std::int64_t> ents;
      for (const auto& e : elems) ents.insert(e.entity);
      if (!any_phys && ents.size() > 1)
        for (auto& e : elems) e.phys = -2;
    }
    Mesh m;
    m.nodes = std::move(nodes);
    ElementCollector col;
    IdMap elem_ids(elems.size());
    for (const auto& e : elems)
      if (!elem_ids.add(e.id, 0)) r.fail(fmt::format("element tag {} appears twice", e.id));
    for (const auto& e : elems) {
      std::int32_t reg = -1;
      if (e.phys == -2) reg = static_cast<std::int32_t>(std::clamp<std::int64_t>(e.entity, 0, 0x7fffffff));
      else if (e.phys > 0) reg = region_of_phys(e.phys);
      col.add(e.type, conn.data() + e.conn, e.id, reg);
    }
    col.finish(m);
    return m;
  }
};

}  // namespace

Mesh read_msh(std::string_view data, const std::string& name) { return MshReader(data, name).run(); }

void write_msh41(std::ostream& os, const Mesh& m) {
  OutBuffer out(os);
  // Regions present, sorted; one volume entity per region (tag r+1), or entity 1 when none.
  const bool regions = m.has_regions();
  std::vector<std::int64_t> regs;
  if (regions) {
    std::set<std::int64_t> s;
    for (const auto& b : m.blocks)
      for (auto r : b.region) s.insert(r);
    regs.assign(s.begin(), s.end());
  } else {
    regs.push_back(0);
  }
  auto entity_of = [&](std::int64_t r) { return r + 1; };
  // Bounding box per entity.
  std::map<std::int64_t, BoundingBox> box;
  for (const auto& b : m.blocks)
    for (std::size_t i = 0; i < b.size(); ++i) {
      auto& bb = box[regions ? b.region[i] : 0];
      for (auto v : b.element(i)) bb.add(m.nodes[static_cast<std::size_t>(v)]);
    }
  out.print("$MeshFormat\n4.1 0 8\n$EndMeshFormat\n");
  if (regions) {
    out.print("$PhysicalNames\n{}\n", regs.size());
    for (auto r : regs) out.print("3 {} \"region_{}\"\n", entity_of(r), r);
    out.print("$EndPhysicalNames\n");
  }
  out.print("$Entities\n0 0 0 {}\n", regs.size());
  for (auto r : regs) {
    const auto& bb = box[r];
    const Vec3 lo = bb.empty ? Vec3{} : bb.min, hi = bb.empty ? Vec3{} : bb.max;
    out.print("{} {} {} {} {} {} {} ", entity_of(r), lo.x, lo.y, lo.z, hi.x, hi.y, hi.z);
    if (regions) out.print("1 {} 0\n", entity_of(r));
    else out.print("0 0\n");
  }
  out.print("$EndEntities\n");
  const std::size_t nn = m.nodes.size();
  // All nodes sit on the first volume entity.
  out.print("$Nodes\n{} {} {} {}\n", nn ? 1 : 0, nn, nn ? 1 : 0, nn);
  if (nn) {
    out.print("3 {} 0 {}\n", entity_of(regs.front()), nn);
    for (std::size_t i = 0; i < nn; ++i) out.print("{}\n", i + 1);
    for (const auto& p : m.nodes) out.print("{} {} {}\n", p.x, p.y, p.z);
  }
  out.print("$EndNodes\n");
  // One element block per (mesh block, region), elements tagged by global id + 1.
  std::size_t nblocks = 0;
  for (const auto& b : m.blocks) {
    if (!b.size()) continue;
    if (!regions) ++nblocks;
    else nblocks += std::set<std::int32_t>(b.region.begin(), b.region.end()).size();
  }
  const std::size_t ne = m.num_elements();
  out.print("$Elements\n{} {} {} {}\n", nblocks, ne, ne ? 1 : 0, ne);
  std::size_t first_id = 1;
  std::int32_t f[20];
  for (const auto& b : m.blocks) {
    const std::size_t n = b.size();
    const auto perm = gmsh_order(b.type);
    const int npe = nodes_per_element(b.type);
    std::vector<std::int64_t> bregs;
    if (regions) {
      std::set<std::int32_t> s(b.region.begin(), b.region.end());
      bregs.assign(s.begin(), s.end());
    } else if (n) {
      bregs.push_back(0);
    }
    for (auto r : bregs) {
      std::size_t cnt = 0;
      for (std::size_t i = 0; i < n; ++i) cnt += !regions || b.region[i] == r;
      out.print("3 {} {} {}\n", entity_of(r), gmsh_type(b.type), cnt);
      for (std::size_t i = 0; i < n; ++i) {
        if (regions && b.region[i] != r) continue;
        to_file_order(perm, b.element(i), f);
        out.print("{}", first_id + i);
        for (int k = 0; k < npe; ++k) out.print(" {}", f[k] + 1);
        out.put('\n');
      }
    }
    first_id += n;
  }
  out.print("$EndElements\n");
}

}  // namespace hc::io
