#pragma once
// The suite folder and its run folders: laying them out, telling what each run still
// needs, recording failures, and the state of every run (`cairn suite DIR --status`).
// Layout and rules: suite/SUITE.md.
#include <optional>
#include <string>
#include <vector>

#include "stats/suite.hpp"

namespace cairn::suite {

enum class RunStage {
  fresh,      // no snapshot yet: `cairn run SCENE --out RUN`
  started,    // snapshots but no catalogue: `cairn run --resume RUN`, then analyze
  analysed    // catalogue/ holds aggregates.csv, systems.csv, binaries.csv: finished
};
RunStage run_stage(const std::string& run_directory);

// SUITE/runs/NAME
std::string run_directory(const std::string& suite_directory, const std::string& run_name);

// Writes SUITE/suite.toml (the suite text as run), SUITE/runs.txt (every run name, one
// a line, in expansion order) and, for every run of `runs` not yet started,
// SUITE/runs/NAME/scene.toml and suite_scene.toml (the same text, kept because
// `cairn run` rewrites scene.toml). A started run whose suite_scene.toml differs from
// the suite's scene is an error naming the run, so results never mix. `all_runs` is
// the whole suite (for runs.txt); `runs` the ones to lay out (all, or a selection).
void lay_out_suite_folder(const stats::Suite& suite, const std::vector<stats::SuiteRun>& all_runs,
                          const std::vector<stats::SuiteRun>& runs, const std::string& suite_directory);
// SUITE/suite.toml and SUITE/runs.txt only (no run folder).
void write_suite_record(const stats::Suite& suite, const std::vector<stats::SuiteRun>& all_runs,
                        const std::string& suite_directory);
// The run names of SUITE/runs.txt (for a folder laid out before runs.txt existed: the
// folders under SUITE/runs/, sorted); throws FileError when there is neither.
std::vector<std::string> read_run_list(const std::string& suite_directory);

// A failed attempt leaves RUN/failed.txt: what failed (e.g. "cairn run exited 1") and
// the log holding its output. Cleared when the run is attempted again.
void record_run_failure(const std::string& run_directory, const std::string& what, const std::string& log_path);
void clear_run_failure(const std::string& run_directory);

enum class RunState { not_started, running, finished, failed };
const char* run_state_name(RunState s);  // "not started", "running", "finished", "failed"

struct RunStatus {
  std::string name;
  RunState state = RunState::not_started;
  std::optional<double> time_s;        // newest readable snapshot (running, failed)
  std::optional<double> t_end_s;       // from RUN/scene.toml
  std::string failure;                 // failed: what failed
  std::string log_last_line;           // failed: the last non-empty line of its log
};
// A run is finished when analysed, failed when failed.txt is present (and it is not
// finished), running when it has a snapshot (it may be between two attempts), not
// started otherwise.
RunStatus run_status(const std::string& suite_directory, const std::string& run_name);

// One line per run, then the totals ("4 runs: 1 finished, 1 running, ...").
std::string format_status(const std::vector<RunStatus>& runs);

}  // namespace cairn::suite
