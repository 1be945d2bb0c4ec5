#include "util/background.h"

#if defined(__linux__)
#include <sched.h>
#endif

namespace hc {

void lower_to_idle_priority() noexcept {
#if defined(__linux__)
  // Lowering needs no privilege; should it fail anyway, the work just runs at normal priority.
  const sched_param none{};
  sched_setscheduler(0, SCHED_IDLE, &none);
#endif
}

}  // namespace hc
