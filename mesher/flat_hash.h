// A small open-addressing hash index from a fixed-size key (sorted node ids) to one int32 value.
// The recombination keys millions of node sets; std::unordered_map costs an allocation per entry.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <vector>

namespace hc {

template <std::size_t N>
using NodeKey = std::array<std::int32_t, N>;

template <std::size_t N>
inline std::uint64_t hash_key(const NodeKey<N>& k) {
  std::uint64_t h = 0x9E3779B97F4A7C15ull;
  for (std::int32_t v : k) {
    h ^= static_cast<std::uint32_t>(v);
    h *= 0xBF58476D1CE4E5B9ull;
    h ^= h >> 29;
  }
  return h ^ (h >> 32);
}

// Sorted copy of the first N ids (ascending).
template <std::size_t N, class It>
inline NodeKey<N> sorted_key(It first) {
  NodeKey<N> k;
  for (std::size_t i = 0; i < N; ++i) k[i] = first[i];
  for (std::size_t i = 1; i < N; ++i)
    for (std::size_t j = i; j > 0 && k[j - 1] > k[j]; --j) std::swap(k[j - 1], k[j]);
  return k;
}

// The ids of a key of up to four nodes packed into one integer that sorts like the key.
using PackedKey = unsigned __int128;
template <std::size_t N>
inline PackedKey pack_key(const NodeKey<N>& k) {
  static_assert(N <= 4);
  PackedKey p = 0;
  for (std::int32_t v : k) p = (p << 32) | static_cast<std::uint32_t>(v);
  return p;
}

template <std::size_t N>
class FlatIndex {
 public:
  explicit FlatIndex(std::size_t expected = 16) { rehash(expected * 2 + 16); }

  // Pointer to the value of key, or nullptr.
  const std::int32_t* find(const NodeKey<N>& k) const {
    for (std::size_t i = hash_key(k) & mask_;; i = (i + 1) & mask_) {
      if (vals_[i] == kEmpty) return nullptr;
      if (keys_[i] == k) return &vals_[i];
    }
  }
  // The value of key, inserted as `init` when absent; `inserted` tells which.
  std::int32_t& get(const NodeKey<N>& k, std::int32_t init, bool* inserted = nullptr) {
    if ((size_ + 1) * 2 > keys_.size()) rehash(keys_.size() * 2);
    for (std::size_t i = hash_key(k) & mask_;; i = (i + 1) & mask_) {
      if (vals_[i] == kEmpty) {
        keys_[i] = k;
        vals_[i] = init;
        ++size_;
        if (inserted) *inserted = true;
        return vals_[i];
      }
      if (keys_[i] == k) {
        if (inserted) *inserted = false;
        return vals_[i];
      }
    }
  }
  std::size_t size() const { return size_; }

 private:
  // Values are >= -1 in use; this marks a free slot.
  static constexpr std::int32_t kEmpty = INT32_MIN;
  void rehash(std::size_t want) {
    std::size_t cap = 16;
    while (cap < want) cap *= 2;
    std::vector<NodeKey<N>> keys(cap);
    std::vector<std::int32_t> vals(cap, kEmpty);
    const std::size_t mask = cap - 1;
    for (std::size_t j = 0; j < keys_.size(); ++j) {
      if (vals_[j] == kEmpty) continue;
      std::size_t i = hash_key(keys_[j]) & mask;
      while (vals[i] != kEmpty) i = (i + 1) & mask;
      keys[i] = keys_[j];
      vals[i] = vals_[j];
    }
    keys_.swap(keys);
    vals_.swap(vals);
    mask_ = mask;
  }
  std::vector<NodeKey<N>> keys_;
  std::vector<std::int32_t> vals_;
  std::size_t mask_ = 0, size_ = 0;
};

}  // namespace hc
