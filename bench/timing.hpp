#pragma once
// Clocks, quantiles and the command-line values of the benches (bench/bench_*.cpp).
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <string>
#include <vector>

namespace cairn::bench {

// Process CPU time summed over every thread, s.
inline double cpu_s() {
  timespec ts{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

// Wall-clock time from a steady clock, s.
inline double now_s() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

// Quantile q of v, linear between order statistics (q = 0.5: the median).
inline double quantile(std::vector<double> v, double q) {
  std::sort(v.begin(), v.end());
  const double pos = q * static_cast<double>(v.size() - 1);
  const std::size_t lo = static_cast<std::size_t>(std::floor(pos));
  const std::size_t hi = std::min(lo + 1, v.size() - 1);
  return v[lo] + (pos - static_cast<double>(lo)) * (v[hi] - v[lo]);
}

// The value after argv[a] (a is advanced past it); prints "<program>: <option> needs a
// value" and exits 2 when there is none.
inline const char* option_value(int argc, char** argv, int& a, const char* program) {
  if (a + 1 >= argc) {
    std::fprintf(stderr, "%s: %s needs a value\n", program, argv[a]);
    std::exit(2);
  }
  return argv[++a];
}

}  // namespace cairn::bench
