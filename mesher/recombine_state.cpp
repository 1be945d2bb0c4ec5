#include "recombine_state.h"

#include <algorithm>
#include <numeric>

namespace hc {

namespace {
// The node triples a face is indexed by: the triangle itself, or the four triples of a quad.
template <class F>
void for_each_triple(const Candidate& c, int f, F&& fn) {
  const int n = c.face_size(f);
  if (n == 3) {
    const std::int32_t t[3] = {c.face_node(f, 0), c.face_node(f, 1), c.face_node(f, 2)};
    fn(sorted_key<3>(t));
    return;
  }
  for (int skip = 0; skip < 4; ++skip) {
    std::int32_t t[3];
    int k = 0;
    for (int i = 0; i < 4; ++i)
      if (i != skip) t[k++] = c.face_node(f, i);
    fn(sorted_key<3>(t));
  }
}

NodeKey<4> quad_key(const Candidate& c, int f) {
  const std::int32_t q[4] = {c.face_node(f, 0), c.face_node(f, 1), c.face_node(f, 2), c.face_node(f, 3)};
  return sorted_key<4>(q);
}
}  // namespace

RecombineState::RecombineState(const TetAdjacency& adj)
    : adj_(adj), owner_(adj.tets.size(), -1), head_(adj.tets.size()) {}

bool RecombineState::tets_free(const Candidate& c) const {
  for (int i = 0; i < c.ntets; ++i)
    if (owner_[static_cast<std::size_t>(c.tets[static_cast<std::size_t>(i)])] != -1) return false;
  return true;
}

int RecombineState::half_of(const Candidate& c, int f, const NodeKey<3>& tri) const {
  const auto in = [&](std::int32_t n) { return n == tri[0] || n == tri[1] || n == tri[2]; };
  if (c.face_size(f) == 3) {
    for (int i = 0; i < 3; ++i)
      if (!in(c.face_node(f, i))) return -1;
    return 0;
  }
  int omitted = -1;
  for (int i = 0; i < 4; ++i)
    if (!in(c.face_node(f, i))) {
      if (omitted >= 0) return -1;
      omitted = i;
    }
  if (omitted < 0) return -1;
  // The tets split the face along diag; a triple leaving out a diagonal corner is not one of its halves.
  const int d = c.diag[static_cast<std::size_t>(f)];
  if ((omitted % 2) == d) return -1;
  return (omitted == 3 || omitted == 0) ? 0 : 1;
}

std::int32_t RecombineState::element_across(const FaceHalf& h) const {
  const std::int32_t o = outside(h);
  const std::int32_t e = owner(o);
  if (e != kAbsorbed) return e;
  const std::int32_t mine = owner(h.tet);
  for (std::int32_t nb : adj_.nbr[static_cast<std::size_t>(o)]) {
    const std::int32_t x = owner(nb);
    if (x >= 0 && x != mine && nb != h.tet) return x;
  }
  return -1;
}

std::int32_t RecombineState::sliver_between(const Candidate& c, int f, std::int32_t other) const {
  const auto fs = static_cast<std::size_t>(f);
  const std::int32_t s = outside(c.halves[2 * fs]);
  if (s < 0 || s != outside(c.halves[2 * fs + 1]) || owner(s) != -1) return -1;
  const auto& sv = adj_.tets[static_cast<std::size_t>(s)];
  for (int i = 0; i < 4; ++i) {
    const std::int32_t n = c.face_node(f, i);
    if (std::find(sv.begin(), sv.end(), n) == sv.end()) return -1;
  }
  // Its two other faces must lie on `other`.
  int far = 0;
  for (std::int32_t nb : adj_.nbr[static_cast<std::size_t>(s)]) {
    if (nb < 0) return -1;
    if (owner(nb) == other) ++far;
  }
  return far == 2 ? s : -1;
}

void RecombineState::absorb_slivers(std::int32_t e) {
  const Candidate& c = elems_[static_cast<std::size_t>(e)];
  for (int f = 0; f < c.num_faces(); ++f) {
    if (c.face_size(f) != 4) continue;
    const auto fs = static_cast<std::size_t>(f);
    const std::int32_t s = outside(c.halves[2 * fs]);
    if (s < 0 || owner(s) != -1) continue;
    for (std::int32_t nb : adj_.nbr[static_cast<std::size_t>(s)]) {
      const std::int32_t o = owner(nb);
      if (o < 0 || o == e) continue;
      if (sliver_between(c, f, o) == s) owner_[static_cast<std::size_t>(s)] = kAbsorbed;
      break;
    }
  }
}

bool RecombineState::face_compatible(const Candidate& c, int f, const NodeKey<3>& tri, const Entry& e) const {
  const Candidate& other = elems_[static_cast<std::size_t>(e.elem)];
  const int g = e.face;
  const bool cq = c.face_size(f) == 4, oq = other.face_size(g) == 4;
  const auto fs = static_cast<std::size_t>(f);
  if (cq && oq) {
    if (quad_key(c, f) == quad_key(other, g))  // shared wholly: directly, or across a free flat tet
      return (owner(outside(c.halves[2 * fs])) == e.elem && owner(outside(c.halves[2 * fs + 1])) == e.elem) ||
             sliver_between(c, f, e.elem) >= 0;
    if (c.type == ElemType::Prism6 || other.type == ElemType::Prism6) return false;
    const int h = half_of(c, f, tri);
    if (h < 0 || owner(outside(c.halves[2 * fs + static_cast<std::size_t>(h)])) != e.elem) return false;
    return c.diagonal(f) == other.diagonal(g);  // Fig. 18
  }
  if (cq) {  // a prism's triangle on this quad
    if (c.type == ElemType::Prism6) return false;
    const int h = half_of(c, f, tri);
    return h >= 0 && owner(outside(c.halves[2 * fs + static_cast<std::size_t>(h)])) == e.elem;
  }
  if (oq) {  // this prism triangle on the other's quad
    if (other.type == ElemType::Prism6) return false;
    return half_of(other, g, tri) >= 0 && owner(outside(c.halves[2 * fs])) == e.elem;
  }
  return true;  // two prisms stacked through a triangle
}

bool RecombineState::compatible(const Candidate& c) const {
  for (int f = 0; f < c.num_faces(); ++f) {
    bool ok = true;
    for_each_triple(c, f, [&](const NodeKey<3>& tri) {
      if (!ok) return;
      const std::int32_t* h = head_.find(tri);
      for (std::int32_t i = h ? *h : -1; ok && i >= 0; i = entries_[static_cast<std::size_t>(i)].next) {
        const Entry& e = entries_[static_cast<std::size_t>(i)];
        if (alive(e.elem) && !face_compatible(c, f, tri, e)) ok = false;
      }
    });
    if (!ok) return false;
  }
  return true;
}

std::int32_t RecombineState::accept(const Candidate& c) {
  const auto id = static_cast<std::int32_t>(elems_.size());
  elems_.push_back(c);
  alive_.push_back(1);
  for (int i = 0; i < c.ntets; ++i) owner_[static_cast<std::size_t>(c.tets[static_cast<std::size_t>(i)])] = id;
  for (int f = 0; f < c.num_faces(); ++f)
    for_each_triple(c, f, [&](const NodeKey<3>& tri) {
      std::int32_t& h = head_.get(tri, -1);
      entries_.push_back({id, static_cast<std::int8_t>(f), h});
      h = static_cast<std::int32_t>(entries_.size() - 1);
    });
  absorb_slivers(id);
  return id;
}

void RecombineState::kill(std::int32_t e) {
  alive_[static_cast<std::size_t>(e)] = 0;
  const Candidate& c = elems_[static_cast<std::size_t>(e)];
  for (const FaceHalf& h : c.halves)
    if (h.tet >= 0) {
      const std::int32_t o = outside(h);
      if (o >= 0 && owner_[static_cast<std::size_t>(o)] == kAbsorbed) owner_[static_cast<std::size_t>(o)] = -1;
    }
  for (int i = 0; i < c.ntets; ++i) owner_[static_cast<std::size_t>(c.tets[static_cast<std::size_t>(i)])] = -1;
}

void RecombineState::revive(std::int32_t e) {
  alive_[static_cast<std::size_t>(e)] = 1;
  const Candidate& c = elems_[static_cast<std::size_t>(e)];
  for (int i = 0; i < c.ntets; ++i) owner_[static_cast<std::size_t>(c.tets[static_cast<std::size_t>(i)])] = e;
  absorb_slivers(e);
}

std::size_t RecombineState::accept_greedy(std::vector<Candidate> cands, std::size_t* rejected) {
  std::vector<std::uint32_t> order(cands.size());
  std::iota(order.begin(), order.end(), 0u);
  std::sort(order.begin(), order.end(), [&](std::uint32_t a, std::uint32_t b) {
    return cands[a].quality != cands[b].quality ? cands[a].quality > cands[b].quality : a < b;
  });
  std::size_t n = 0;
  for (std::uint32_t i : order) {
    const Candidate& c = cands[i];
    if (!tets_free(c)) continue;
    if (!compatible(c)) {
      if (rejected) ++*rejected;
      continue;
    }
    accept(c);
    ++n;
  }
  return n;
}

}  // namespace hc
