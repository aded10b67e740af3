#pragma once
// What the benchmark programs share: timers and order statistics (one copy each).
#include <algorithm>
#include <chrono>
#include <ctime>
#include <vector>

namespace juggler::bench {

/// The fastest of `reps` calls of f (wall clock, us): the figure least touched by the
/// other jobs of a shared machine.
template <typename F>
double min_time_us(F&& f, int reps) {
  double best = 1e300;
  for (int i = 0; i < reps; ++i) {
    const auto t0 = std::chrono::steady_clock::now();
    f();
    best = std::min(best, std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - t0).count());
  }
  return best;
}

/// This thread's CPU time (us): what a call cost it, without the time other processes
/// held the core.
inline double thread_cpu_us() {
  timespec t{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return 1e6 * static_cast<double>(t.tv_sec) + 1e-3 * static_cast<double>(t.tv_nsec);
}

/// The median (the mean of the two middle values for an even count); 0 when empty.
inline double median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

/// The upper median v[n/2] (an element of the sample); 0 when empty.
inline double upper_median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2), v.end());
  return v[v.size() / 2];
}

}  // namespace juggler::bench
