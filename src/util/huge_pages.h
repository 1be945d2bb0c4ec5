// Transparent huge pages for big fresh arrays: on Linux, touching freshly allocated memory costs
// a page fault per 4 KB page (on the virtual machines we measure, a quarter of the conversion
// time); marked before the first touch, the kernel backs the array with 2 MB pages instead.
#pragma once

#include <cstddef>
#include <vector>

namespace hc {

// A hint for [p, p + bytes): the whole 2 MB pages inside it. No effect where unsupported.
void advise_huge_pages(const void* p, std::size_t bytes);

// v.reserve(n) with the new storage marked before anything touches it (v is expected empty).
template <class T>
void reserve_huge(std::vector<T>& v, std::size_t n) {
  v.reserve(n);
  advise_huge_pages(v.data(), v.capacity() * sizeof(T));
}

}  // namespace hc
