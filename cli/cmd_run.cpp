// `cairn run SCENE --out DIR` and `cairn run --resume DIR`: a thin front end over
// run_simulation / resume_simulation (integrator/simulation.hpp).
#include <csignal>
#include <iostream>
#include <memory>
#include <string>

#include <unistd.h>

#include "cli/commands.hpp"
#include "cli/provenance.hpp"
#include "core/error.hpp"
#include "core/scene.hpp"
#include "integrator/simulation.hpp"

namespace cairn::cli {

namespace {

// The global state: set by SIGINT/SIGTERM/SIGHUP/SIGQUIT/SIGUSR1, polled once per step.
// During the set-up (cloud generation: nothing written yet, nothing to save) a signal
// ends the process at once instead, so a huge cloud never runs on past a SIGTERM.
volatile std::sig_atomic_t g_stop_signal = 0;
volatile std::sig_atomic_t g_in_setup = 0;

extern "C" void on_stop_signal(int sig) {
  g_stop_signal = sig;
  if (g_in_setup) {
    static const char msg[] = "cairn: run: interrupted during set-up; nothing written\n";
    [[maybe_unused]] const ssize_t n = ::write(2, msg, sizeof msg - 1);
    ::_exit(128 + sig);
  }
}

constexpr int kStopSignals[] = {SIGINT, SIGTERM, SIGHUP, SIGQUIT, SIGUSR1};
constexpr std::size_t kNumStopSignals = sizeof kStopSignals / sizeof kStopSignals[0];

// Installs the handlers for the lifetime of one run and restores the old ones. SIGXFSZ
// (a file-size limit) is ignored, so an exceeded limit is a write error ("cannot write
// FILE: ... (disk full?)") with the temporary file removed, not a silent kill.
class StopSignals {
 public:
  StopSignals() {
    g_stop_signal = 0;
    g_in_setup = 1;
    struct sigaction sa {};
    sa.sa_handler = on_stop_signal;
    sigemptyset(&sa.sa_mask);
    sa.sa_flags = 0;
    for (std::size_t i = 0; i < kNumStopSignals; ++i) sigaction(kStopSignals[i], &sa, &old_[i]);
    struct sigaction ignore {};
    ignore.sa_handler = SIG_IGN;
    sigemptyset(&ignore.sa_mask);
    sigaction(SIGXFSZ, &ignore, &old_xfsz_);
  }
  ~StopSignals() {
    g_in_setup = 0;
    for (std::size_t i = 0; i < kNumStopSignals; ++i) sigaction(kStopSignals[i], &old_[i], nullptr);
    sigaction(SIGXFSZ, &old_xfsz_, nullptr);
  }
  StopSignals(const StopSignals&) = delete;
  StopSignals& operator=(const StopSignals&) = delete;

 private:
  struct sigaction old_[kNumStopSignals] {};
  struct sigaction old_xfsz_ {};
};

struct RunArgs {
  std::string scene;
  std::string out;
  std::string resume;
  int threads = 0;
  bool check_forces = false;
  bool strict = false;
  bool force = false;
  bool print_default_scene = false;
  std::string progress = "auto";
};

ProgressMode progress_mode(const std::string& s) {
  if (s == "line") return ProgressMode::line;
  if (s == "plain") return ProgressMode::plain;
  if (s == "quiet") return ProgressMode::quiet;
  return ProgressMode::automatic;
}

void run(const RunArgs& a) {
  if (a.print_default_scene) {
    std::cout << default_scene_text();
    return;
  }
  const bool resuming = !a.resume.empty();
  if (resuming && !a.scene.empty())
    throw Error("cairn run: give either SCENE --out DIR or --resume DIR, not both");
  if (!resuming && a.scene.empty()) throw Error("cairn run: missing SCENE (or --resume DIR)");
  if (!resuming && a.out.empty()) throw Error("cairn run: missing --out DIR for " + a.scene);
  if (resuming && !a.out.empty() && a.out != a.resume)
    throw Error("cairn run: --resume continues in its own folder; drop --out " + a.out);
  if (resuming && a.force) throw Error("cairn run: --force starts over and cannot be combined with --resume");

  RunOptions options;
  options.threads = a.threads;
  options.check_forces = a.check_forces;
  options.strict = a.strict;
  options.force = a.force;
  options.progress = progress_mode(a.progress);
  options.should_stop = [](std::uint64_t) { return g_stop_signal != 0; };
  options.on_setup_done = [] { g_in_setup = 0; };
  options.command_line = command_line();

  StopSignals signals;
  const RunResult result = resuming ? resume_simulation(a.resume, options)
                                    : run_simulation(parse_scene_file(a.scene), a.out, options);
  if (result.interrupted) {
    // 128 + signal, the shell's convention, so `cairn run ... && next` stops here; the
    // snapshot is complete and `cairn run --resume` continues exactly.
    throw CLI::RuntimeError(128 + static_cast<int>(g_stop_signal));
  }
}

}  // namespace

void add_run_command(CLI::App& app) {
  auto args = std::make_shared<RunArgs>();
  auto* sub = app.add_subcommand(
      "run", R"help(Run a scene: write DIR/scene.toml, DIR/snap_NNNNNN.h5 (every output_every_s and at the end)
and DIR/diagnostics.csv. `cairn run --resume DIR` continues from the newest complete snapshot,
bit for bit. SIGINT/SIGTERM/SIGHUP/SIGQUIT/SIGUSR1 write a final snapshot and exit with
128 + the signal number (during the set-up, before any file is written, they exit at once).
One writer per folder: a second run into a folder in use is refused (DIR/.cairn.lock).)help");
  sub->add_option("scene", args->scene, "scene file (TOML; every key in docs/scene.md)");
  sub->add_option("--out,-o", args->out, "run folder to create (refused if it holds an earlier run: snapshots, diagnostics.csv or another scene.toml)");
  sub->add_option("--resume", args->resume, "continue the run in this folder");
  sub->add_option("--threads,-j", args->threads, "OpenMP threads (results do not depend on it)")
      ->check(CLI::NonNegativeNumber);
  sub->add_flag("--check-forces", args->check_forces,
                "compare tree and direct gravity at the start (median and 99th percentile of |da|/|a|)");
  sub->add_flag("--strict", args->strict,
                "stop the run when a contact guard trips (energy watchdog, tunnelling) instead of warning");
  sub->add_flag("--force", args->force, "start over in a folder that already holds a run (deletes its snapshots and diagnostics.csv)");
  sub->add_option("--progress", args->progress, "auto (line on a terminal), line, plain or quiet")
      ->check(CLI::IsMember({"auto", "line", "plain", "quiet"}));
  sub->add_flag("--print-default-scene", args->print_default_scene,
                "print the scene compiled into the binary and exit");
  sub->callback([args] { run(*args); });
}

}  // namespace cairn::cli
