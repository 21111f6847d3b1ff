#pragma once
// Running the runs of a suite on this machine: a pool of workers, each running
// `cairn run` (or `cairn run --resume`) then `cairn analyze` as child processes.
#include <iosfwd>
#include <string>
#include <vector>

#include "stats/suite.hpp"

namespace cairn::suite {

struct LocalRunOptions {
  std::string cairn_binary;        // the executable started for run / analyze
  int jobs = 0;                    // runs at a time; 0: one per hardware thread
  std::string run_log;             // empty: each run's output to RUN/run.log; else all to this file
};

struct LocalRunOutcome {
  std::size_t n_runs = 0;
  std::size_t n_finished = 0;      // analysed (now or before)
  std::vector<std::string> failures;  // "NAME (run)" / "NAME (analyze)", sorted
  int stop_signal = 0;             // SIGINT / SIGTERM received: runs were stopped, not failed
};

// The order in which a local pool starts the runs: the most expensive first (longest
// processing time first, so the last free slot does not wait alone on one long run), ties in
// suite order. The cost estimate is N log2 N per step times the steps to t_end, with the
// step that `cairn run` would choose (dt_s, or tau / steps_per_collision of a pair of the
// cloud's equal particles); a run whose scene does not give N or a step costs 0. The order
// changes no result: each run's seed and folder come from its place in the suite.
std::vector<std::size_t> start_order(const std::vector<stats::SuiteRun>& runs);

// Runs every run of `runs` that is not analysed (the suite folder must be laid out),
// in start_order, printing one progress line per event to `out`. SIGINT / SIGTERM received meanwhile are
// passed on to the running children, which write their final snapshot; no new run starts
// and the call returns once every child has exited, with stop_signal set. A failed run
// does not stop the others (failed.txt is written in its folder).
LocalRunOutcome run_suite_locally(const std::vector<stats::SuiteRun>& runs, const std::string& suite_directory,
                                  const LocalRunOptions& options, std::ostream& out);

}  // namespace cairn::suite
