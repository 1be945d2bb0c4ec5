// Deterministic data parallelism: [0, n) is cut into fixed-size chunks whose boundaries do not
// depend on the thread count, so per-chunk results merged in chunk order give the same answer on
// any machine. Callers keep one result slot per chunk.
#pragma once

#include <algorithm>
#include <atomic>
#include <cstddef>
#include <exception>
#include <thread>
#include <vector>

namespace hc {

inline std::size_t num_chunks(std::size_t n, std::size_t chunk) { return (n + chunk - 1) / chunk; }

// Calls f(chunk_index, begin, end) for every chunk, on up to hardware_concurrency threads.
// The first exception thrown by f is rethrown after all threads have stopped.
template <class F>
void parallel_chunks(std::size_t n, std::size_t chunk, F&& f) {
  const std::size_t nc = num_chunks(n, chunk);
  if (nc == 0) return;
  const std::size_t nt = std::min<std::size_t>(nc, std::max(1u, std::thread::hardware_concurrency()));
  std::atomic<std::size_t> next{0};
  std::exception_ptr error;
  std::atomic<bool> failed{false};
  auto worker = [&] {
    for (std::size_t c; !failed.load(std::memory_order_relaxed) && (c = next.fetch_add(1)) < nc;) {
      try {
        f(c, c * chunk, std::min(n, (c + 1) * chunk));
      } catch (...) {
        if (!failed.exchange(true)) error = std::current_exception();
      }
    }
  };
  if (nt == 1) {
    worker();
  } else {
    std::vector<std::thread> threads;
    threads.reserve(nt - 1);
    for (std::size_t t = 1; t < nt; ++t) threads.emplace_back(worker);
    worker();
    for (auto& t : threads) t.join();
  }
  if (error) std::rethrow_exception(error);
}

}  // namespace hc
