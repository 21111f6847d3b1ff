#pragma once
// The run loop behind `cairn run`: a run is a pure function of its scene (seed
// included). Output folder (docs/cli.md, `cairn run`):
//   DIR/scene.toml        the scene text as run
//   DIR/snap_NNNNNN.h5    every output_every_s and at the end; each carries /integrator
//                         (a_n, dw_n) and /contacts, so a resume continues bit for bit
//   DIR/diagnostics.csv   every diagnostics_every_steps steps and at each snapshot
//   DIR/provenance.txt    one line per invocation: UTC time, first step, cairn version and
//                         commit, command line (snapshots carry /scene command_line too)
//   DIR/.cairn.lock       held while a run writes (core/folder_lock.hpp): one writer per folder
// Every file is written to a temporary name and renamed. The last step is shortened so
// that the run ends exactly at t_end_s, with one final snapshot there.
#include <cstdint>
#include <functional>
#include <iosfwd>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "core/scene.hpp"
#include "integrator/diagnostics.hpp"
#include "integrator/gravity.hpp"
#include "integrator/leapfrog.hpp"

namespace cairn {

// Where a run stands, handed to RunOptions::on_progress after every step.
struct RunProgress {
  std::uint64_t step = 0;          // the step just reached
  std::uint64_t first_step = 0;    // the step this invocation started from
  std::uint64_t end_step = 0;      // the step at which t_end_s is reached
  double time_s = 0.0;             // simulated time at `step`
  double elapsed_s = 0.0;          // wall time of this invocation so far
  bool snapshot_written = false;   // a snapshot of `step` was just written
};

enum class ProgressMode {
  automatic,  // a progress line on a terminal (isatty(stderr)), plain log lines otherwise
  line,       // one self-overwriting line with ETA
  plain,      // periodic log lines
  quiet       // only warnings and the final summary
};

struct RunOptions {
  int threads = 0;                 // OpenMP threads; 0 leaves the default
  bool check_forces = false;       // compare tree and direct gravity at the start
  bool strict = false;             // contact guard warnings stop the run (contact_guards.hpp)
  bool force = false;              // start over in a folder that already has snapshots
  ProgressMode progress = ProgressMode::automatic;
  std::ostream* log = nullptr;     // messages and summary; nullptr = std::cerr
  double log_interval_s = 30.0;    // wall time between plain log lines
  // Called after every step; empty: the built-in reporter chosen by `progress` writes
  // to `log` (a rate-limited line or log lines).
  std::function<void(const RunProgress&)> on_progress;
  // Polled after every step (e.g. a signal flag); true stops the run after writing a
  // final snapshot of the current step.
  std::function<bool(std::uint64_t step)> should_stop;
  // Called once the set-up (cloud generation, checks) is done, just before the first file
  // of the run is written: e.g. to switch a signal handler from "exit now" to "stop after
  // this step".
  std::function<void()> on_setup_done;
  // Recorded in DIR/provenance.txt and each snapshot's /scene (empty: "(library call)").
  std::string command_line;
};

// Wall time per phase of one invocation (s).
struct RunTimes {
  double tree_build_s = 0.0;
  double gravity_s = 0.0;          // tree walk or direct sum (multi-rate: and the near part)
  double tides_s = 0.0;
  double contact_search_s = 0.0;
  double contact_forces_s = 0.0;
  double kick_drift_s = 0.0;
  double io_s = 0.0;               // snapshots, diagnostics.csv, scene.toml
  double total_s = 0.0;
};

struct RunResult {
  double dt_s = 0.0;
  std::uint64_t start_step = 0;
  std::uint64_t final_step = 0;
  std::uint64_t end_step = 0;            // the step at which t_end_s is reached
  bool already_finished = false;          // resume of a completed run: nothing done
  bool interrupted = false;               // stopped by should_stop
  std::string final_snapshot;             // path of the last snapshot written or found
  std::uint64_t n_snapshots_written = 0;
  std::optional<ConservationErrors> errors;  // first diagnostics row vs the last
  RunTimes times;
  GravityCounters gravity_counters;       // zero without [gravity]
  std::optional<double> check_forces_median, check_forces_p99;  // |da|/|a|
};

// Starts a run of `scene` in out_dir (created if needed). Throws Error when another
// process writes in out_dir (its lock is held), when out_dir already holds snapshots, an
// earlier run's diagnostics.csv (rows past step 0) or a scene.toml with another text and
// !options.force (with force they are removed or replaced),
// and when the particles would not fit in the machine's available memory.
RunResult run_simulation(const Scene& scene, const std::string& out_dir, const RunOptions& options);

// Continues the run in out_dir from its newest snapshot that reads back (corrupt or
// partial ones are skipped with a warning), using out_dir/scene.toml. A run that has
// already reached t_end_s returns already_finished. Temporary files a crashed writer left
// are removed. Throws Error when the step in scene.toml no longer gives the snapshot's
// time (dt_s changed: time would not be continuous) and when a diagnostics.csv row up to
// the snapshot does not parse (naming the line), rather than dropping rows.
RunResult resume_simulation(const std::string& out_dir, const RunOptions& options);

// Snapshot files snap_NNNNNN.h5 in dir, as (step, path), sorted by step.
std::vector<std::pair<std::uint64_t, std::string>> list_run_snapshots(const std::string& dir);

// Number of steps to reach t_end_s with step dt_s (ceil, tolerant of round-off), and
// the snapshot interval in steps (nearest, at least one).
std::uint64_t end_step_for(double t_end_s, double dt_s);
// Simulated time at `step`: step * dt_s, and exactly t_end_s at the end step (the last
// step is shortened to t_end_s - (end_step - 1) dt_s).
double time_at_step(std::uint64_t step, double t_end_s, double dt_s);

// A rough upper estimate of the memory a run of n particles needs (bytes); a fresh run
// refuses a cloud whose estimate exceeds core/file_checks.hpp available_memory_bytes().
double estimated_run_memory_bytes(double n_particles);
std::uint64_t output_every_steps_for(double output_every_s, double dt_s);

}  // namespace cairn
