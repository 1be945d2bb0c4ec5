// Work whose result is needed only later (a report figure, the check of an earlier stage's
// output): it runs on a thread of its own at idle priority, so that it takes the core that the
// serial parts of the work in front leave idle instead of slowing its parallel parts. Threads it
// starts inherit the priority.
#pragma once

#include <future>
#include <utility>

namespace hc {

// Lowers the calling thread to idle priority (SCHED_IDLE on Linux; elsewhere nothing).
void lower_to_idle_priority() noexcept;

// std::async(std::launch::async, f) at idle priority. As with std::async, the future's
// destructor waits for f, and get() rethrows what f threw.
template <class F>
auto in_background(F&& f) {
  return std::async(std::launch::async, [f = std::forward<F>(f)]() mutable {
    lower_to_idle_priority();
    return f();
  });
}

}  // namespace hc
