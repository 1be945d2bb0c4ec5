#include "mesher/pillow_boundary.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <fmt/format.h>
#include <nlohmann/json.hpp>
#include <utility>
#include <vector>

#include "mesh/element_tables.h"
#include "mesh/geometry.h"
#include "mesh/topology.h"
#include "mesher/improve_nodes.h"
#include "util/error.h"
#include "util/parallel_chunks.h"

namespace hc {

nlohmann::json PillowReport::to_json() const {
  return {{"boundary_faces", boundary_faces}, {"layer_faces", layer_faces}, {"new_nodes", new_nodes},
          {"hexes", hexes},                   {"prisms", prisms},           {"left_out", left_out},
          {"rounds", rounds},                 {"shortened", shortened},     {"rescue_rounds", rescue_rounds},
          {"min_sj_before", min_sj_before},
          {"min_sj_after", min_sj_after}};
}

namespace {

// The direction most inside all of a node's faces: the one whose smallest cosine to the inward
// normals is largest (the axis of the smallest cone around them, approached by moving a guess
// towards the worst normal with shrinking steps), and that smallest cosine.
std::pair<Vec3, double> inward_direction(const std::vector<Vec3>& normals, Vec3 d) {
  Vec3 u{0, 0, 0};
  const auto worst_of = [&](const Vec3& x) {
    double w = 2;
    for (const Vec3& n : normals)
      if (-dot(x, n) < w) w = -dot(x, n), u = -1.0 * n;
    return w;
  };
  double best = worst_of(d);
  Vec3 best_d = d;
  for (int k = 1; k <= 64; ++k) {
    d = normalized(d + (1.0 / (k + 1)) * (u - d));
    const double w = worst_of(d);
    if (w > best) best = w, best_d = d;
  }
  return {best_d, best};
}

}  // namespace

void pillow_boundary(Mesh& m, const PillowOptions& opt, PillowReport* report) {
  PillowReport r;
  const std::size_t nn = m.nodes.size(), ne = m.num_elements();
  const std::vector<double> q_before = element_min_scaled_jacobians(m);
  r.min_sj_before = q_before.empty() ? 0 : *std::min_element(q_before.begin(), q_before.end());
  const FaceGroups groups = group_faces(m);
  const auto n2e = node_to_elements(m);
  std::vector<std::size_t> offset(m.blocks.size(), 0);
  for (std::size_t b = 1; b < m.blocks.size(); ++b) offset[b] = offset[b - 1] + m.blocks[b - 1].size();
  const auto gid = [&](ElemRef e) { return offset[e.block] + e.index; };
  const auto at = [&](std::int32_t v) -> const Vec3& { return m.nodes[static_cast<std::size_t>(v)]; };
  // The shortest element edge at each node: thin elements at the boundary (cap children of the
  // templates) must not be crushed by a move sized by the boundary's edges.
  std::vector<double> shortest(nn, std::numeric_limits<double>::max());
  for_each_element(m, [&](ElemRef, std::span<const std::int32_t> nodes, ElemType t) {
    for (const auto& ed : element_table(t).edges) {
      const auto a = static_cast<std::size_t>(nodes[ed[0]]), b = static_cast<std::size_t>(nodes[ed[1]]);
      const double l = norm(m.nodes[a] - m.nodes[b]);
      shortest[a] = std::min(shortest[a], l), shortest[b] = std::min(shortest[b], l);
    }
  });
  for (std::size_t g = 0; g < groups.num_groups(); ++g) r.boundary_faces += groups.group_begin[g + 1] - groups.group_begin[g] == 1;

  // The worst scaled Jacobian of each element type.
  const auto by_type = [&](const Mesh& mesh, const std::vector<double>& q) {
    std::map<ElemType, double> worst;
    for (std::size_t e = 0; e < q.size(); ++e) {
      const ElemType t = mesh.type(mesh.ref(e));
      worst[t] = worst.count(t) ? std::min(worst[t], q[e]) : q[e];
    }
    return worst;
  };
  const auto before = by_type(m, q_before);
  const auto worst_before = [&](ElemType t) { return before.count(t) ? before.at(t) : 1.0; };
  // The layer goes around the kept elements (all but `left_out`): over their boundary faces and
  // over their faces towards the left-out ones. Where a node has no direction into the kept
  // elements, or the layer would fold there, the elements around it are left out (they keep
  // their shape and stand outside the layer), and the layer is laid again.
  std::vector<char> left_out(ne, 0);
  int improve_rounds = 0;
  const auto leave_out_around = [&](std::size_t v) {
    bool any = false;
    for (const std::uint32_t e : n2e[v]) any |= !left_out[e], left_out[e] = 1;
    return any;
  };
  for (int round = 0;; ++round) {
    r.layer_faces = r.new_nodes = r.hexes = r.prisms = r.left_out = r.shortened = 0;
    r.rounds = round + 1;
    if (round == 30)
      throw Error(ErrorKind::Internal, "pillowing the boundary: no valid layer after 30 rounds of leaving out elements", {},
                  "mesh without the boundary layer (--pillow 0)");
    // The kept elements' faces the layer goes over: faces of a group with exactly one kept element.
    std::vector<ElementFace> faces;
    for (std::size_t g = 0; g < groups.num_groups(); ++g) {
      const ElementFace* kept = nullptr;
      int n_kept = 0;
      for (std::uint32_t i = groups.group_begin[g]; i < groups.group_begin[g + 1]; ++i)
        if (!left_out[gid(groups.faces[i].elem)]) kept = &groups.faces[i], ++n_kept;
      if (n_kept == 1) faces.push_back(*kept);
    }
    // The layer needs a manifold surface: each of its edges in exactly two of its faces.
    std::vector<std::uint64_t> edge_use;  // each edge once per face using it, sorted
    for (const ElementFace& f : faces)
      for (int k = 0; k < f.size; ++k) edge_use.push_back(edge_key(f.nodes[k], f.nodes[(k + 1) % f.size]));
    std::sort(edge_use.begin(), edge_use.end());
    bool changed = false;
    for (std::size_t i = 0, j = 0; i < edge_use.size(); i = j) {
      while (j < edge_use.size() && edge_use[j] == edge_use[i]) ++j;
      if (j - i != 2) changed |= leave_out_around(edge_use[i] >> 32) | leave_out_around(edge_use[i] & 0xffffffffu);
    }
    if (changed) continue;

    // Per layer node: its faces' unit normals (outward from the kept elements), area sum, length.
    std::vector<Vec3> area_sum(nn, Vec3{0, 0, 0});
    std::vector<std::vector<Vec3>> normals(nn);
    std::vector<double> len(nn, 0);
    std::vector<int> nlen(nn, 0);
    for (const ElementFace& f : faces) {
      const Vec3 a = f.size == 4 ? 0.5 * cross(at(f.nodes[2]) - at(f.nodes[0]), at(f.nodes[3]) - at(f.nodes[1]))
                                 : 0.5 * cross(at(f.nodes[1]) - at(f.nodes[0]), at(f.nodes[2]) - at(f.nodes[0]));
      for (int k = 0; k < f.size; ++k) {
        const auto v = static_cast<std::size_t>(f.nodes[static_cast<std::size_t>(k)]);
        area_sum[v] = area_sum[v] + a;
        normals[v].push_back(normalized(a));
        len[v] += norm(at(f.nodes[static_cast<std::size_t>((k + 1) % f.size)]) - m.nodes[v]);
        ++nlen[v];
      }
    }
    // Where each layer node's inner copy goes: inwards, far enough that the layer is about
    // `thickness` thick over each of its faces (so further at sharp edges).
    std::vector<Vec3> move(nn, Vec3{0, 0, 0});
    std::vector<std::pair<Vec3, double>> inward(nn);  // each node's alone, on every core
    parallel_chunks(nn, 2048, [&](std::size_t, std::size_t lo, std::size_t hi) {
      for (std::size_t v = lo; v < hi; ++v)
        if (nlen[v]) inward[v] = inward_direction(normals[v], -1.0 * normalized(area_sum[v]));
    });
    for (std::size_t v = 0; v < nn; ++v) {
      if (!nlen[v]) continue;
      const auto [d, worst] = inward[v];
      if (worst < opt.min_inward_cosine) changed |= leave_out_around(v);
      move[v] = (opt.thickness * std::min(len[v] / nlen[v], shortest[v]) / std::max(worst, 0.5)) * d;
    }
    if (changed) continue;

    // The layer: each face (outward) on top, its inner copy below. The kept elements keep the old
    // node ids, which become the inner nodes; the left-out elements and the layer's top take the
    // copies, which stay where the nodes were.
    std::vector<std::int32_t> copy(nn, -1);
    Mesh out = m;
    for (std::size_t v = 0; v < nn; ++v)
      if (nlen[v]) {
        copy[v] = static_cast<std::int32_t>(out.nodes.size());
        out.nodes.push_back(m.nodes[v]);
        ++r.new_nodes;
      }
    for (std::uint32_t b = 0; b < out.blocks.size(); ++b)
      for (std::uint32_t i = 0; i < out.blocks[b].size(); ++i)
        if (left_out[gid({b, i})]) {
          ++r.left_out;
          for (std::int32_t& u : out.blocks[b].element(i))
            if (copy[static_cast<std::size_t>(u)] >= 0) u = copy[static_cast<std::size_t>(u)];
        }
    const bool regions = m.has_regions();
    std::vector<std::size_t> hex_face, prism_face;  // the face of each layer hex / prism, in order
    for (const ElementFace& f : faces) {
      const auto& reg = m.blocks[f.elem.block].region;
      const std::int32_t region = regions ? (reg.empty() ? 0 : reg[f.elem.index]) : -1;
      const auto c = [&](int k) { return copy[static_cast<std::size_t>(f.nodes[static_cast<std::size_t>(k)])]; };
      if (f.size == 4) {
        out.block(ElemType::Hex8).add({f.nodes[0], f.nodes[1], f.nodes[2], f.nodes[3], c(0), c(1), c(2), c(3)}, region);
        hex_face.push_back(static_cast<std::size_t>(&f - faces.data()));
        ++r.hexes;
      } else {
        out.block(ElemType::Prism6).add({f.nodes[0], f.nodes[1], f.nodes[2], c(0), c(1), c(2)}, region);
        prism_face.push_back(static_cast<std::size_t>(&f - faces.data()));
        ++r.prisms;
      }
    }
    r.layer_faces = faces.size();

    // Move the inner nodes, halving the moves around any kept element that would fall below
    // min(floor, what it was): shorter moves give back its old shape. (The layer's elements take
    // their shape from the directions of the moves more than from their lengths.)
    const auto n2e_out = node_to_elements(out);
    std::vector<ElemRef> refs(out.num_elements());
    for (std::size_t e = 0; e < refs.size(); ++e) refs[e] = out.ref(e);
    const auto old_id = [&](ElemRef er) -> std::int64_t {
      return er.block < m.blocks.size() && er.index < m.blocks[er.block].size() ? static_cast<std::int64_t>(gid(er)) : -1;
    };
    // The face under each layer element (-1: an old element).
    const auto layer_face = [&](ElemRef er) -> std::int64_t {
      if (old_id(er) >= 0) return -1;
      const std::size_t i = er.index - (er.block < m.blocks.size() ? m.blocks[er.block].size() : 0);
      return static_cast<std::int64_t>(out.type(er) == ElemType::Hex8 ? hex_face[i] : prism_face[i]);
    };
    std::vector<double> scale(nn, 1.0);
    std::vector<char> pending(refs.size(), 0), halve(nn, 0), was_shortened(nn, 0);
    for (std::size_t v = 0; v < nn; ++v)
      if (nlen[v])
        for (const std::uint32_t e : n2e_out[v]) pending[e] = 1;
    for (int step = 0; step <= opt.max_halvings; ++step) {
      for (std::size_t v = 0; v < nn; ++v)
        if (nlen[v]) out.nodes[v] = m.nodes[v] + scale[v] * move[v];
      std::fill(halve.begin(), halve.end(), 0);
      bool any = false;
      for (std::size_t e = 0; e < refs.size(); ++e) {
        if (!pending[e]) continue;
        pending[e] = 0;
        const std::int64_t o = old_id(refs[e]);
        if (o < 0) continue;
        // At or above the bar: min(bar, its minimum) is the bar (computed mostly without roots).
        const double bar = std::min(opt.floor, 0.999 * q_before[static_cast<std::size_t>(o)]);
        if (min_scaled_jacobian_below(out.type(refs[e]), out.element(refs[e]), out.nodes, bar) >= bar) continue;
        for (const std::int32_t u : out.element(refs[e]))
          if (static_cast<std::size_t>(u) < nn && nlen[static_cast<std::size_t>(u)]) halve[static_cast<std::size_t>(u)] = 1, any = true;
      }
      if (!any) break;
      if (step == opt.max_halvings) break;  // what is left, the optimisation below takes up
      for (std::size_t v = 0; v < nn; ++v)
        if (halve[v]) {
          scale[v] *= 0.5;
          was_shortened[v] = 1;
          for (const std::uint32_t e : n2e_out[v]) pending[e] = 1;
        }
    }
    for (const char s : was_shortened) r.shortened += s;

    // The inner nodes are free now: they and their neighbours are optimised where anything is
    // poor. The copies stay on the boundary, the left-out elements' nodes stay.
    std::vector<char> movable(out.nodes.size(), 0);
    for (std::size_t v = 0; v < nn; ++v)
      if (nlen[v])
        for (const std::uint32_t e : n2e_out[v])
          for (const std::int32_t u : out.element(refs[e]))
            if (static_cast<std::size_t>(u) < nn) movable[static_cast<std::size_t>(u)] = 1;
    for (std::size_t e = 0; e < ne; ++e)
      if (left_out[e])
        for (const std::int32_t u : out.element(refs[e])) movable[static_cast<std::size_t>(u)] = 0;
    ImproveOptions io;
    io.sweeps = opt.improve_sweeps;
    io.target = opt.improve_target;
    // An inner node keeps at least half its move's depth below its copy: the scaled Jacobian
    // does not mind thinness, so the optimisation would flatten layer elements.
    const auto keep_depth = [&](std::size_t v, const Vec3& p) {
      if (v >= nn || !nlen[v]) return p;
      const double want = 0.5 * scale[v] * norm(move[v]), depth = dot(p - m.nodes[v], normalized(move[v]));
      return depth < want ? p + (want - depth) * normalized(move[v]) : p;
    };
    std::vector<double> q_after;  // kept by the optimisation
    improve_nodes(out, movable, keep_depth, io, &q_after);

    // Still folded: leave out the elements around the inner nodes of what folds. A layer element
    // worse than the element it stands on was (on a sliver of a boundary face): leave that one
    // out. Then lay the layer again (at most max_improve_rounds times: this part costs the
    // optimisation).
    for (std::size_t e = 0; e < q_after.size(); ++e) {
      if (q_after[e] <= 0) {
        for (const std::int32_t u : out.element(refs[e]))
          if (static_cast<std::size_t>(u) < nn && nlen[static_cast<std::size_t>(u)]) changed |= leave_out_around(static_cast<std::size_t>(u));
      } else if (const std::int64_t lf = layer_face(refs[e]); improve_rounds < opt.max_improve_rounds - 1 && lf >= 0) {
        const std::size_t owner = gid(faces[static_cast<std::size_t>(lf)].elem);
        // Worse than its owner was, or than the worst of its type was (which the check below holds).
        const double need = std::min(opt.floor, std::max(q_before[owner], worst_before(out.type(refs[e])) - 0.01));
        if (q_after[e] < need && !left_out[owner]) left_out[owner] = 1, changed = true;
      }
    }
    ++improve_rounds;
    if (changed) continue;
    // A layer the check below would refuse is rescued where it can be: what lowers the worst of
    // its type at all is left out (an old element keeps its shape outside the layer; a layer
    // element goes with the element it stands on) and the layer laid again, a few times at
    // most, rather than give up the layer everywhere for a few elements.
    const auto after_by_type = by_type(out, q_after);
    // The type whose worst the layer lowers too far (the check below), if any.
    const auto lowered = std::find_if(after_by_type.begin(), after_by_type.end(), [&](const auto& tq) {
      return tq.second < std::min(worst_before(tq.first) - 0.01, opt.floor);
    });
    const bool rescued = r.rescue_rounds > 0;
    if ((lowered != after_by_type.end() || rescued) && r.rescue_rounds < opt.max_rescue_rounds) {
      for (std::size_t e = 0; e < q_after.size(); ++e) {
        if (q_after[e] >= std::min(worst_before(out.type(refs[e])), opt.floor) - 0.001) continue;
        const std::int64_t lf = layer_face(refs[e]);
        const std::size_t owner = lf >= 0 ? gid(faces[static_cast<std::size_t>(lf)].elem) : static_cast<std::size_t>(old_id(refs[e]));
        if (!left_out[owner]) left_out[owner] = 1, changed = true;
      }
      if (changed) {
        ++r.rescue_rounds;
        continue;
      }
    }
    r.min_sj_after = q_after.empty() ? 0 : *std::min_element(q_after.begin(), q_after.end());
    if (r.min_sj_after <= 0)
      throw Error(ErrorKind::Internal, "pillowing the boundary would invert an element", {}, "mesh without the boundary layer (--pillow 0)");
    // The layer is there to raise the worst elements: it may not lower the worst of any type (by
    // more than 0.01, the noise of the optimisation), nor put one below the floor that was above it.
    if (lowered != after_by_type.end())
      throw Error(ErrorKind::Internal,
                  fmt::format("the boundary layer would lower the worst {} scaled Jacobian from {:.3g} to {:.3g}",
                              to_string(lowered->first), worst_before(lowered->first), lowered->second),
                  {}, "the mesh without the layer is used");
    // A rescued layer has elements left out: it must be worth that, by raising some type's worst.
    bool raises = false;
    for (const auto& [t, q] : after_by_type) raises |= q > worst_before(t) + 0.001;
    if (rescued && !raises)
      throw Error(ErrorKind::Internal, "the boundary layer, with the elements that lowered a type's worst left out, raises no type's worst",
                  {}, "the mesh without the layer is used");
    m = std::move(out);
    if (report) *report = r;
    return;
  }
}

}  // namespace hc
