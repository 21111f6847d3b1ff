#pragma once
// For the tests that signal `cairn suite`: a suite of two runs that never finish on their
// own, the processes whose command line names a folder, and the snapshots in a run folder.
#include <algorithm>
#include <cstddef>
#include <filesystem>
#include <ostream>
#include <string>
#include <vector>

#include <chrono>
#include <csignal>
#include <thread>

#include <gtest/gtest.h>
#include <sys/types.h>
#include <sys/wait.h>
#include <unistd.h>

#include "testing/run_binary.hpp"
#include "testing/text_file.hpp"

namespace cairn::testing {

// A suite of `runs` runs that never finish on their own (gravity only, 2e6 steps each).
inline std::string endless_suite_text(int runs, int seed_base) {
  return "\nname = \"endless\"\nseed_base = " + std::to_string(seed_base) + R"(
[base.run]
t_end_s = 1.0e9
dt_s = 500.0
output_every_s = 1.0e8
[base.cloud]
n_particles = 200
[base.gravity]
theta = 0.5
[[group]]
runs_per_point = )" + std::to_string(runs) + "\n";
}
// Two such runs.
inline const std::string kEndlessSuite = endless_suite_text(2, 3);

struct RunningProcess {
  pid_t pid = -1;
  std::string command_line;  // the arguments, separated by spaces
};

inline std::ostream& operator<<(std::ostream& out, const RunningProcess& p) {
  return out << p.pid << ": " << p.command_line;
}

// Processes (other than this one) whose command line names `needle`.
inline std::vector<RunningProcess> processes_naming(const std::string& needle) {
  std::vector<RunningProcess> found;
  for (const auto& e : std::filesystem::directory_iterator("/proc")) {
    const std::string pid = e.path().filename().string();
    if (pid.find_first_not_of("0123456789") != std::string::npos || pid == std::to_string(::getpid())) continue;
    std::string cmdline = read_text(e.path() / "cmdline");
    std::replace(cmdline.begin(), cmdline.end(), '\0', ' ');
    if (cmdline.find(needle) != std::string::npos) found.push_back({static_cast<pid_t>(std::stol(pid)), cmdline});
  }
  return found;
}

// The snap_* files in `dir` (0 when it is not a folder).
inline std::size_t count_snapshots(const std::filesystem::path& dir) {
  std::size_t n = 0;
  if (std::filesystem::is_directory(dir))
    for (const auto& e : std::filesystem::directory_iterator(dir)) n += e.path().filename().string().rfind("snap_", 0) == 0;
  return n;
}

// Where a test of the endless suite keeps its files, all under one scratch folder `dir`.
struct EndlessSuitePaths {
  explicit EndlessSuitePaths(const std::filesystem::path& dir)
      : suite_file(dir / "endless.toml"), out(dir / "suite"), log(dir / "suite.log"),
        a(out / "runs" / "s1-r01"), b(out / "runs" / "s1-r02") {}
  std::filesystem::path suite_file, out, log;
  std::filesystem::path a, b;  // the two run folders
  // The arguments of `cairn suite` on it, two runs at a time.
  std::vector<std::string> args() const { return {"suite", suite_file.string(), "--out", out.string(), "--jobs", "2"}; }
};

// Writes kEndlessSuite and starts `cairn suite` on it (standard output and error to the
// log); once both runs have written their first snapshot and are two `cairn run` processes
// past step 0, sends `signal` to the suite and waits for it to exit, with its wait status
// in `status`. A fatal failure when it did not start, a run wrote no snapshot or the wait
// failed (the caller goes on with ASSERT_FALSE(HasFatalFailure())).
inline void signal_endless_suite(const EndlessSuitePaths& s, int signal, int& status) {
  write_text(s.suite_file, kEndlessSuite);
  const pid_t pid = spawn_cairn(s.args(), s.log);
  ASSERT_GT(pid, 0);
  // Both runs have started (their first snapshot is written after the handlers are set).
  wait_until([&] { return count_snapshots(s.a) >= 1 && count_snapshots(s.b) >= 1; }, 60.0);
  ASSERT_EQ(count_snapshots(s.a), 1u) << read_text(s.log);
  ASSERT_EQ(count_snapshots(s.b), 1u) << read_text(s.log);
  EXPECT_EQ(processes_naming(s.out.string() + "/runs/").size(), 2u);  // the two `cairn run`
  std::this_thread::sleep_for(std::chrono::milliseconds(300));        // past step 0
  ::kill(pid, signal);
  ASSERT_EQ(::waitpid(pid, &status, 0), pid);
}

}  // namespace cairn::testing
