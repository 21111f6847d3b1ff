#pragma once
// Running a child program (the cairn binary itself, the plotting script) with its
// standard output and error appended to a log file.
#include <string>
#include <vector>

namespace cairn::stats {

struct ProcessResult {
  bool started = false;     // false: the program could not be started (see error)
  int exit_code = -1;       // 128 + signal number when killed by a signal
  std::string error;
};

// argv[0] is the program path (not searched in PATH). `extra_environment` entries
// ("NAME=value") are added to, or replace, the parent's environment. An empty
// log_path leaves standard output and error to the parent's.
ProcessResult run_process(const std::vector<std::string>& argv, const std::string& log_path,
                          const std::vector<std::string>& extra_environment = {});

// The running executable (/proc/self/exe), for spawning `cairn` subcommands.
std::string current_executable_path();

}  // namespace cairn::stats

namespace cairn::stats {

// A file shipped with Cairn (e.g. "scripts/plot_figures.py", "data/suites/demo.toml"),
// looked for under $CAIRN_HOME, beside the executable (.., ../.., ../share/cairn) and
// in the source tree this binary was built from. Empty when not found.
std::string find_cairn_resource(const std::string& relative_path);

}  // namespace cairn::stats
