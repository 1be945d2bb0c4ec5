#include "convert/split_tet.h"

#include <algorithm>
#include <limits>
#include <span>

#include "convert/element_measures.h"
#include "mesh/element_tables.h"
#include "mesh/geometry.h"

namespace hc::conv {

namespace {

int mid(int a, int b) { return kTetMid[a][b]; }

// Orients t positively; returns its minimum scaled Jacobian (<= 0 when flat or inverted).
double orient(LocalTet& t, const std::array<Vec3, 11>& x) {
  if (tet_volume(x[t[0]], x[t[1]], x[t[2]], x[t[3]]) < 0) std::swap(t[2], t[3]);
  const std::int32_t n[4] = {t[0], t[1], t[2], t[3]};
  return fast_min_sj(ElemType::Tet4, n, x.data());
}

// orient() memoised on the tet's node sequence (the result depends on the order, so the key
// keeps it): a split's candidates repeat most tets.
class OrientCache {
 public:
  double orient(LocalTet& t, const std::array<Vec3, 11>& x) {
    const std::uint32_t key = std::uint32_t(t[0]) | std::uint32_t(t[1]) << 8 | std::uint32_t(t[2]) << 16 | std::uint32_t(t[3]) << 24;
    for (int i = 0; i < n_; ++i)
      if (key_[i] == key) {
        if (swapped_[i]) std::swap(t[2], t[3]);
        return sj_[i];
      }
    const double sj = hc::conv::orient(t, x);
    if (n_ < kSize) {
      key_[n_] = key;
      swapped_[n_] = t[2] != static_cast<std::uint8_t>(key >> 16);
      sj_[n_++] = sj;
    }
    return sj;
  }

 private:
  static constexpr int kSize = 64;
  int n_ = 0;
  std::uint32_t key_[kSize];
  bool swapped_[kSize];
  double sj_[kSize];
};

bool has(const LocalTet& t, int v) { return std::find(t.begin(), t.end(), static_cast<std::uint8_t>(v)) != t.end(); }

// The face's corners in its outward winding, rotated so that the Fan's opposite corner y is last:
// (z, x, y) with the fan edge z-x.
std::array<int, 3> fan_corners(int f, int y) {
  const auto& v = tables::kTetFaces[static_cast<std::size_t>(f)].v;
  for (int e = 0; e < 3; ++e)
    if (v[(e + 2) % 3] == y) return {v[e], v[(e + 1) % 3], y};
  return {v[0], v[1], v[2]};
}

}  // namespace

TetSplit split_with_centre(const std::array<int, 4>& fan, const std::array<Vec3, 11>& x) {
  TetSplit s;
  s.min_sj = std::numeric_limits<double>::infinity();
  auto add = [&](int a, int b, int c) {
    LocalTet t{static_cast<std::uint8_t>(a), static_cast<std::uint8_t>(b), static_cast<std::uint8_t>(c),
               static_cast<std::uint8_t>(kTetCentroid)};
    s.min_sj = std::min(s.min_sj, orient(t, x));
    s.tets[static_cast<std::size_t>(s.count++)] = t;
  };
  for (int f = 0; f < 4; ++f) {
    if (fan[static_cast<std::size_t>(f)] < 0) {
      const auto& v = tables::kTetFaces[static_cast<std::size_t>(f)].v;
      const int m0 = mid(v[0], v[1]), m1 = mid(v[1], v[2]), m2 = mid(v[2], v[0]);
      add(v[0], m0, m2);
      add(m0, v[1], m1);
      add(m2, m1, v[2]);
      add(m0, m1, m2);
    } else {
      const auto [z, xx, y] = fan_corners(f, fan[static_cast<std::size_t>(f)]);
      const int M = mid(z, xx), mxy = mid(xx, y), myz = mid(y, z);
      add(M, xx, mxy);
      add(M, mxy, y);
      add(M, y, myz);
      add(M, myz, z);
    }
  }
  return s;
}

namespace {

// The midpoint split around octahedron diagonal o, then the flips of the fanned faces in the
// given order. False when some flip finds no pair of tets with a common apex.
bool flip_split(const int (&o)[6], const std::array<int, 4>& fan, std::span<const int> order, std::array<LocalTet, 8>& t) {
  auto u8 = [](int v) { return static_cast<std::uint8_t>(v); };
  int n = 0;
  for (int v = 0; v < 4; ++v) {
    std::array<int, 3> others{};
    int k = 0;
    for (int w = 0; w < 4; ++w)
      if (w != v) others[static_cast<std::size_t>(k++)] = mid(v, w);
    t[static_cast<std::size_t>(n++)] = {u8(v), u8(others[0]), u8(others[1]), u8(others[2])};
  }
  for (int k = 0; k < 4; ++k) t[static_cast<std::size_t>(n++)] = {u8(o[0]), u8(o[1]), u8(o[2 + k]), u8(o[2 + (k + 1) % 4])};
  auto apex = [](const LocalTet& q, int a, int b, int c) {
    for (auto v : q)
      if (v != a && v != b && v != c) return static_cast<int>(v);
    return -1;
  };
  for (const int f : order) {
    const auto [z, xx, y] = fan_corners(f, fan[static_cast<std::size_t>(f)]);
    const int M = mid(z, xx), mxy = mid(xx, y), myz = mid(y, z);
    // The tets on the face's corner triangle at y and on its middle triangle.
    int i1 = -1, i2 = -1;
    for (int i = 0; i < 8; ++i) {
      const auto& q = t[static_cast<std::size_t>(i)];
      if (!has(q, mxy) || !has(q, myz)) continue;
      if (has(q, y)) i1 = i;
      else if (has(q, M)) i2 = i;
    }
    if (i1 < 0 || i2 < 0) return false;
    const int X = apex(t[static_cast<std::size_t>(i1)], y, mxy, myz);
    if (X != apex(t[static_cast<std::size_t>(i2)], M, mxy, myz)) return false;
    t[static_cast<std::size_t>(i1)] = {u8(M), u8(mxy), u8(y), u8(X)};
    t[static_cast<std::size_t>(i2)] = {u8(M), u8(y), u8(myz), u8(X)};
  }
  return true;
}

}  // namespace

TetSplit split_without_centre(const std::array<int, 4>& fan, const std::array<Vec3, 11>& x, double floor,
                              double with_centre_sj) {
  // The octahedron of the six midpoints around each diagonal: (axis, ring in cyclic order).
  static constexpr int kOcta[3][6] = {{4, 9, 5, 6, 8, 7}, {5, 8, 4, 6, 9, 7}, {6, 7, 4, 5, 9, 8}};
  // The fanned faces, flipped in every order (one flip can give the next its common apex).
  std::array<int, 4> order{};
  std::size_t nfan = 0;
  for (int f = 0; f < 4; ++f)
    if (fan[static_cast<std::size_t>(f)] >= 0) order[nfan++] = f;
  TetSplit best;
  best.min_sj = -std::numeric_limits<double>::infinity();
  std::array<LocalTet, 8> t;
  // The candidates share most of their tets (the four corner tets are in all of them, each
  // diagonal's ring in all its flip orders): each distinct local tet is measured once.
  OrientCache cache;
  for (const auto& o : kOcta) {
    // `order` starts sorted and next_permutation leaves it sorted again after the last order.
    do {
      if (!flip_split(o, fan, std::span<const int>(order.data(), nfan), t)) continue;
      double q = std::numeric_limits<double>::infinity();
      // A candidate is dropped as soon as it cannot beat the best one.
      for (auto& tt : t) {
        q = std::min(q, cache.orient(tt, x));
        if (!(q > best.min_sj + 1e-12)) break;
      }
      if (q > best.min_sj + 1e-12) {
        best.min_sj = q;
        best.count = 8;
        std::copy(t.begin(), t.end(), best.tets.begin());
      }
    } while (std::next_permutation(order.begin(), order.begin() + static_cast<std::ptrdiff_t>(nfan)));
  }
  if (best.count == 0 || !(best.min_sj > 0) || best.min_sj < std::min(floor, with_centre_sj)) return {};
  return best;
}

}  // namespace hc::conv
