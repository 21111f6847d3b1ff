#pragma once
// Running a child program (the cairn binary itself, the plotting script) with its
// standard output and error appended to a log file, and passing SIGINT / SIGTERM / SIGHUP on
// to the children so that stopping `cairn suite` leaves no orphan behind.
#include <atomic>
#include <string>
#include <thread>
#include <vector>

#include <signal.h>

namespace cairn::suite {

struct ProcessResult {
  bool started = false;     // false: the program could not be started (see error)
  int exit_code = -1;       // 128 + signal number when killed by a signal
  std::string error;
};

// argv[0] is the program path (not searched in PATH). `extra_environment` entries
// ("NAME=value") are added to, or replace, the parent's environment. An empty
// log_path leaves standard output and error to the parent's. The child starts with
// no signal blocked and SIGINT / SIGTERM / SIGHUP at their default action. Blocks until the
// child exits; safe to call from several threads.
ProcessResult run_process(const std::vector<std::string>& argv, const std::string& log_path,
                          const std::vector<std::string>& extra_environment = {});

// The running executable (/proc/self/exe), for spawning `cairn` subcommands.
std::string current_executable_path();

// A file shipped with Cairn (e.g. "scripts/plot_figures.py", "data/suites/demo.toml"),
// looked for under $CAIRN_HOME, beside the executable (.., ../.., ../share/cairn) and
// in the source tree this binary was built from. Empty when not found.
std::string find_cairn_resource(const std::string& relative_path);

// While one of these lives, SIGINT, SIGTERM and SIGHUP do not stop this process: the first
// one received is recorded and sent on (SIGHUP as SIGTERM) to every child of run_process that is running,
// or that starts later (until destruction), so the caller can wait for its children
// and stop cleanly. Create it before starting threads (they inherit the blocked mask);
// one at a time.
class ForwardStopSignals {
 public:
  ForwardStopSignals();
  ~ForwardStopSignals();
  ForwardStopSignals(const ForwardStopSignals&) = delete;
  ForwardStopSignals& operator=(const ForwardStopSignals&) = delete;
  int received() const { return received_.load(); }  // 0, or the signal number

 private:
  std::atomic<int> received_{0};
  std::atomic<bool> done_{false};
  sigset_t old_mask_{};
  std::thread watcher_;
};

}  // namespace cairn::suite
