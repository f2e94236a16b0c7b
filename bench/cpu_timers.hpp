#pragma once
// The CPU clocks the physics benchmarks time with: this thread's CPU seconds, and MuJoCo's
// own stage timers (set mjcb_time = cpu_us first, so they count CPU time too).

#include <mujoco/mujoco.h>

#include <ctime>

namespace dancerl::bench {

inline double thread_cpu_s() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

// MuJoCo's timer callback: this thread's CPU time in microseconds.
inline mjtNum cpu_us() {
  return 1e6 * thread_cpu_s();
}

// MuJoCo's stage timers of one mjData (microseconds), read before a reset clears them.
inline double mujoco_us(const mjData* d) {
  double sum = 0;
  for (int t : {mjTIMER_POSITION, mjTIMER_VELOCITY, mjTIMER_ACTUATION, mjTIMER_ACCELERATION,
                mjTIMER_CONSTRAINT})
    sum += d->timer[t].duration;
  return sum;
}

}  // namespace dancerl::bench
