#pragma once
// `cairn suite`: everything behind the command line, in one call.
#include <iosfwd>
#include <string>
#include <vector>

#include "suite/slurm.hpp"

namespace cairn::suite {

struct SuiteCommandOptions {
  std::string suite = "demo";       // a file, or the name of a suite shipped in data/suites/;
                                    // with status: the suite folder
  std::string out;                  // the suite folder
  std::vector<std::string> only;    // run just these runs (names); empty: all
  int jobs = 0;                     // 0: one per hardware thread
  bool dry_run = false;             // print the run list and what each run needs; write nothing
  bool status = false;              // print the state of every run of the folder
  bool check = false;               // with status: throw unless every run is finished
  bool emit_slurm = false;
  bool no_report = false;
  std::string run_log;              // see LocalRunOptions::run_log
  SlurmOptions slurm;
};

// A suite file given by path, or by the name of a shipped suite ("demo", "paper").
std::string resolve_suite_path(const std::string& suite);

// Runs the command, printing to `out`. Returns the exit status: 0, or 128 + the signal
// when stopped by SIGINT / SIGTERM (the runs were stopped cleanly and resume). Throws
// cairn::Error for bad input, failed runs (after the others finished) and, with
// check, unfinished runs.
int run_suite_command(const SuiteCommandOptions& options, std::ostream& out);

}  // namespace cairn::suite
