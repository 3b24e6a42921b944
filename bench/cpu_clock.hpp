#pragma once
// CPU seconds of this process (CLOCK_PROCESS_CPUTIME_ID) or thread (CLOCK_THREAD_CPUTIME_ID):
// the benchmarks' rates are per CPU second, which a shared machine disturbs less than the wall
// clock (docs/performance.md).
#include <time.h>

namespace shearcell {

inline double cpu_seconds(clockid_t clock) {
  timespec ts{};
  clock_gettime(clock, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

}  // namespace shearcell
