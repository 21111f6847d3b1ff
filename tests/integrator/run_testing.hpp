#pragma once
// Options for run_simulation / resume_simulation in the integrator tests.
#include <sstream>

#include "integrator/simulation.hpp"

namespace cairn::test {

// No progress line, and the run log into a sink (keeps the test output readable);
// `threads` as in RunOptions (0: the OpenMP default).
inline RunOptions quiet(int threads = 0) {
  static std::ostringstream sink;
  RunOptions o;
  o.progress = ProgressMode::quiet;
  o.log = &sink;
  o.threads = threads;
  return o;
}

}  // namespace cairn::test
