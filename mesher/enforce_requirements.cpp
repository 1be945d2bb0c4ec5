#include "enforce_requirements.h"

#include <algorithm>
#include <array>
#include <vector>

namespace hc {

namespace {

bool same_quad(const Candidate& a, int f, const Candidate& b, int g) {
  std::array<std::int32_t, 4> x{}, y{};
  for (int i = 0; i < 4; ++i) {
    x[static_cast<std::size_t>(i)] = a.face_node(f, i);
    y[static_cast<std::size_t>(i)] = b.face_node(g, i);
  }
  std::sort(x.begin(), x.end());
  std::sort(y.begin(), y.end());
  return x == y;
}

// A prism quad is fine when both its triangles are on the boundary, or both face one element
// that has the same quad.
bool prism_quads_conformal(const RecombineState& st, const Candidate& p) {
  for (int f = 2; f < 5; ++f) {
    const auto fs = static_cast<std::size_t>(f);
    const std::int32_t o0 = st.outside(p.halves[2 * fs]), o1 = st.outside(p.halves[2 * fs + 1]);
    if (o0 < 0 && o1 < 0) continue;
    if (o0 < 0 || o1 < 0) return false;
    const std::int32_t e = st.element_across(p.halves[2 * fs]);
    if (e < 0 || e != st.element_across(p.halves[2 * fs + 1])) return false;
    const Candidate& q = st.elems()[static_cast<std::size_t>(e)];
    bool found = false;
    for (int g = 0; g < q.num_faces() && !found; ++g) found = q.face_size(g) == 4 && same_quad(p, f, q, g);
    if (!found) return false;
  }
  return true;
}

// Breaks prisms with a non-conformal quad until none is left; neighbours of a broken prism are
// checked again. Returns the number broken.
std::size_t break_nonconformal(RecombineState& st, std::vector<std::int32_t> work) {
  std::size_t broken = 0;
  while (!work.empty()) {
    const std::int32_t e = work.back();
    work.pop_back();
    if (!st.alive(e)) continue;
    const Candidate& p = st.elems()[static_cast<std::size_t>(e)];
    if (p.type != ElemType::Prism6 || prism_quads_conformal(st, p)) continue;
    st.kill(e);
    ++broken;
    for (int h = 0; h < 10; ++h) {
      if (p.halves[static_cast<std::size_t>(h)].tet < 0) continue;
      const std::int32_t o = st.element_across(p.halves[static_cast<std::size_t>(h)]);
      if (o >= 0) work.push_back(o);
    }
  }
  return broken;
}

// The diagonal a hex quad carries into the prism cap that covers half of it, or {-1,-1}.
std::array<std::int32_t, 2> carried_at_end(const RecombineState& st, const Candidate& p, int cap) {
  const std::int32_t o = st.outside(p.halves[2 * static_cast<std::size_t>(cap)]);
  const std::int32_t e = st.owner(o);
  if (e < 0) return {-1, -1};
  const Candidate& h = st.elems()[static_cast<std::size_t>(e)];
  if (h.type != ElemType::Hex8) return {-1, -1};
  const std::int32_t* cv = p.v.data() + 3 * cap;
  for (int g = 0; g < 6; ++g) {
    int in = 0;
    for (int i = 0; i < 4; ++i) in += std::count(cv, cv + 3, h.face_node(g, i)) ? 1 : 0;
    if (in == 3) return h.diagonal(g);
  }
  return {-1, -1};
}

}  // namespace

std::size_t enforce_prism_requirements(RecombineState& st) {
  const auto n = static_cast<std::int32_t>(st.elems().size());
  std::vector<std::int32_t> all;
  for (std::int32_t e = 0; e < n; ++e)
    if (st.alive(e) && st.elems()[static_cast<std::size_t>(e)].type == ElemType::Prism6) all.push_back(e);
  std::size_t broken = break_nonconformal(st, all);

  // Prism chains: walk from each end through the caps, carrying the end's diagonal (bottom edge
  // (i, j) <-> top edge (i+3, j+3)); break the first prism of a chain whose ends disagree.
  for (bool changed = true; changed;) {
    changed = false;
    std::vector<char> seen(static_cast<std::size_t>(n), 0);
    std::vector<std::int32_t> broke;
    const auto next_prism = [&](std::int32_t e, int cap) {
      const Candidate& p = st.elems()[static_cast<std::size_t>(e)];
      const std::int32_t o = st.owner(st.outside(p.halves[2 * static_cast<std::size_t>(cap)]));
      return o >= 0 && st.elems()[static_cast<std::size_t>(o)].type == ElemType::Prism6 ? o : -1;
    };
    for (std::int32_t e0 = 0; e0 < n; ++e0) {
      if (!st.alive(e0) || seen[static_cast<std::size_t>(e0)] || st.elems()[static_cast<std::size_t>(e0)].type != ElemType::Prism6)
        continue;
      int start_cap = next_prism(e0, 0) < 0 ? 0 : (next_prism(e0, 1) < 0 ? 1 : -1);
      if (start_cap < 0) continue;  // not an end (a chain's inside or a cycle)
      std::array<std::int32_t, 2> edge = carried_at_end(st, st.elems()[static_cast<std::size_t>(e0)], start_cap);
      std::int32_t e = e0;
      int cap = start_cap;
      for (;;) {
        seen[static_cast<std::size_t>(e)] = 1;
        const Candidate& p = st.elems()[static_cast<std::size_t>(e)];
        if (edge[0] >= 0) {  // move the edge to the other cap through the laterals
          for (auto& x : edge) {
            int i = 0;
            while (p.v[static_cast<std::size_t>(i)] != x) ++i;
            x = p.v[static_cast<std::size_t>(cap == 0 ? i + 3 : i - 3)];
          }
          std::sort(edge.begin(), edge.end());
        }
        const int out_cap = 1 - cap;
        const std::int32_t nx = next_prism(e, out_cap);
        if (nx < 0 || seen[static_cast<std::size_t>(nx)]) {
          const auto far = carried_at_end(st, p, out_cap);
          if (edge[0] >= 0 && far[0] >= 0 && far != edge) {
            st.kill(e0);
            broke.push_back(e0);
            ++broken;
          }
          break;
        }
        // Which cap of the next prism faces this one.
        const Candidate& q = st.elems()[static_cast<std::size_t>(nx)];
        cap = st.owner(st.outside(q.halves[0])) == e ? 0 : 1;
        e = nx;
      }
    }
    if (!broke.empty()) {
      changed = true;
      std::vector<std::int32_t> work;
      for (std::int32_t b : broke) {
        const Candidate& p = st.elems()[static_cast<std::size_t>(b)];
        for (int h = 0; h < 10; ++h)
          if (p.halves[static_cast<std::size_t>(h)].tet >= 0) {
            const std::int32_t o = st.element_across(p.halves[static_cast<std::size_t>(h)]);
            if (o >= 0) work.push_back(o);
          }
      }
      broken += break_nonconformal(st, work);
    }
  }
  return broken;
}

}  // namespace hc
