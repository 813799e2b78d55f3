#pragma once
// CPU seconds, beside wall time: on a shared machine the work a stage did, where its wall time also
// counts the others' load. Process time counts every thread; thread time only the caller.
#include <time.h>

namespace ptp {
inline double cpu_seconds_of(clockid_t clock) {
  timespec ts{};
  clock_gettime(clock, &ts);
  return double(ts.tv_sec) + 1e-9 * double(ts.tv_nsec);
}
inline double process_cpu_seconds() { return cpu_seconds_of(CLOCK_PROCESS_CPUTIME_ID); }
inline double thread_cpu_seconds() { return cpu_seconds_of(CLOCK_THREAD_CPUTIME_ID); }
}  // namespace ptp
