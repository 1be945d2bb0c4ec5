// The recombination in progress: which tets each accepted hex or prism replaced, and an index of
// the accepted faces by node triple, so that every new element is checked against the
// conversion's input rules (paper section 4) before it is accepted.
#pragma once

#include <cstdint>
#include <vector>

#include "flat_hash.h"
#include "recombine_candidate.h"
#include "tet_adjacency.h"

namespace hc {

class RecombineState {
 public:
  explicit RecombineState(const TetAdjacency& adj);

  const TetAdjacency& adj() const { return adj_; }
  const std::vector<Candidate>& elems() const { return elems_; }
  bool alive(std::int32_t e) const { return alive_[static_cast<std::size_t>(e)] != 0; }
  // Owner of a flat tet whose four nodes are a quad shared by two elements (hex or prism) on its
  // two sides: both take its volume through their common bilinear face, so it is dropped.
  static constexpr std::int32_t kAbsorbed = -2;
  // The accepted element that replaced tet t, kAbsorbed, or -1 while t is still a tet.
  std::int32_t owner(std::int32_t t) const { return t < 0 ? -1 : owner_[static_cast<std::size_t>(t)]; }
  // The element on the other side of a face half: the owner of the tet outside it, or, when that
  // tet is absorbed, the element beyond it. -1 for a tet or the boundary.
  std::int32_t element_across(const FaceHalf& h) const;
  // The tet on the other side of a face half (-1 on the boundary).
  std::int32_t outside(const FaceHalf& h) const {
    return adj_.nbr[static_cast<std::size_t>(h.tet)][static_cast<std::size_t>(h.local)];
  }

  bool tets_free(const Candidate& c) const;
  // True when c (whose tets are free) can join the alive elements without breaking a section-4
  // rule: quads shared wholly or through one triangle with the same diagonal (hex-hex only),
  // prism quads never touching a triangle or sharing three nodes, no element across a sliver.
  bool compatible(const Candidate& c) const;
  std::int32_t accept(const Candidate& c);
  // Gives the element's tets back (kill) or takes them again (revive, only if still free).
  void kill(std::int32_t e);
  void revive(std::int32_t e);

  // Greedy best-first: accepts candidates by decreasing quality when their tets are free and they
  // are compatible. Returns the number accepted; adds the rule rejections to *rejected.
  std::size_t accept_greedy(std::vector<Candidate> cands, std::size_t* rejected);

 private:
  struct Entry {
    std::int32_t elem;
    std::int8_t face;
    std::int32_t next;
  };
  int half_of(const Candidate& c, int f, const NodeKey<3>& tri) const;
  // The free flat tet between quad f of c and an element `other` holding the same quad, or -1.
  std::int32_t sliver_between(const Candidate& c, int f, std::int32_t other) const;
  void absorb_slivers(std::int32_t e);
  bool face_compatible(const Candidate& c, int f, const NodeKey<3>& tri, const Entry& e) const;

  const TetAdjacency& adj_;
  std::vector<Candidate> elems_;
  std::vector<char> alive_;
  std::vector<std::int32_t> owner_;
  FlatIndex<3> head_;  // node triple -> first entry of the accepted faces holding it
  std::vector<Entry> entries_;
};

}  // namespace hc
