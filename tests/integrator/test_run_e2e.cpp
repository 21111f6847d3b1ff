// `cairn run` as a subprocess: exit codes, one-line errors, signals and resume.
#include <algorithm>
#include <chrono>
#include <csignal>
#include <filesystem>
#include <string>
#include <thread>

#include <gtest/gtest.h>

#include "core/snapshot.hpp"
#include "integrator/simulation.hpp"
#include "testing/run_binary.hpp"
#include "testing/temp_dir.hpp"
#include "testing/text_file.hpp"

namespace cairn {
namespace {

namespace fs = std::filesystem;

using namespace ::cairn::testing;  // run_cairn, spawn_cairn, TempDir, read_text, ...

// A long gravity-only run (2e6 steps): it is always stopped by a signal here.
const char* kLongScene =
    "[run]\nt_end_s = 1.0e9\ndt_s = 500.0\noutput_every_s = 1.0e8\nseed = 2\ndiagnostics_every_steps = 50\n"
    "[cloud]\nn_particles = 200\n[gravity]\ntheta = 0.5\n[tides]\nenabled = true\n";

TEST(RunE2E, SigtermWritesAFinalSnapshotAndResumeContinues) {
  TempDir tmp("signal");
  write_text(tmp.file("long.toml"), kLongScene);
  const std::string dir = tmp.file("run");
  const pid_t pid = spawn_cairn({"run", tmp.file("long.toml"), "--out", dir, "--progress", "plain"}, "/dev/null",
                                  tmp.file("err1"));
  ASSERT_GT(pid, 0);
  ASSERT_TRUE(wait_for_file(dir + "/" + snapshot_file_name(0), 60.0));
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  ::kill(pid, SIGTERM);
  EXPECT_EQ(wait_exit_code(pid), 128 + SIGTERM);
  const std::string err = read_text(tmp.file("err1"));
  EXPECT_NE(err.find("interrupted at step"), std::string::npos) << err;
  EXPECT_NE(err.find("--resume"), std::string::npos) << err;

  // Every snapshot under a final name reads back; the last one is the interruption's.
  const auto snaps = list_run_snapshots(dir);
  ASSERT_EQ(snaps.size(), 2u);
  for (const auto& [step, path] : snaps) EXPECT_NO_THROW(read_snapshot(path)) << path;
  const std::uint64_t stopped = snaps.back().first;
  EXPECT_GT(stopped, 0u);
  EXPECT_NE(err.find(snapshot_file_name(stopped)), std::string::npos) << err;
  EXPECT_TRUE(read_snapshot(snaps.back().second).integrator.has_value());

  // Resume, interrupt again (SIGINT this time): it continues from where it stopped.
  const pid_t pid2 = spawn_cairn({"run", "--resume", dir, "--progress", "plain"}, "/dev/null", tmp.file("err2"));
  ASSERT_GT(pid2, 0);
  // The handlers are installed before "resuming" is printed.
  wait_until([&] { return read_text(tmp.file("err2")).find("resuming") != std::string::npos; }, 60.0);
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  ::kill(pid2, SIGINT);
  EXPECT_EQ(wait_exit_code(pid2), 128 + SIGINT);
  const std::string err2 = read_text(tmp.file("err2"));
  EXPECT_NE(err2.find("resuming"), std::string::npos) << err2;
  const auto snaps2 = list_run_snapshots(dir);
  EXPECT_GT(snaps2.back().first, stopped) << err2;
}

TEST(RunE2E, FinishedRunsBadScenesAndOccupiedFolders) {
  TempDir tmp("cli");
  write_text(tmp.file("short.toml"),
             "[run]\nt_end_s = 5000.0\ndt_s = 500.0\n[cloud]\nn_particles = 50\n[gravity]\ntheta = 0.5\n");
  auto r = run_cairn("run " + tmp.file("short.toml") + " --out " + tmp.file("run"));
  std::string err = r.err;
  ASSERT_EQ(r.exit_code, 0) << err;
  EXPECT_TRUE(fs::exists(tmp.file("run/scene.toml")));
  EXPECT_TRUE(fs::exists(tmp.file("run/diagnostics.csv")));
  EXPECT_TRUE(fs::exists(tmp.file("run/") + snapshot_file_name(10)));
  EXPECT_NE(err.find("dt = 500 s"), std::string::npos) << err;  // the step is announced

  // Resuming a finished run: says so, exits 0.
  r = run_cairn("run --resume " + tmp.file("run"));
  err = r.err;
  EXPECT_EQ(r.exit_code, 0) << err;
  EXPECT_NE(err.find("already finished"), std::string::npos) << err;

  // The same folder again without --resume: refused, one line naming the remedy.
  r = run_cairn("run " + tmp.file("short.toml") + " --out " + tmp.file("run"));
  err = r.err;
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(err.find("--resume"), std::string::npos) << err;
  EXPECT_EQ(std::count(err.begin(), err.end(), '\n'), 1) << err;

  // A misspelt key: non-zero, one line naming it.
  write_text(tmp.file("bad.toml"), "[run]\nt_end_s = 1.0\ndt_s = 1.0\n[cloud]\nn_particle = 5\n");
  r = run_cairn("run " + tmp.file("bad.toml") + " --out " + tmp.file("bad"));
  err = r.err;
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(err.find("n_particle"), std::string::npos) << err;
  EXPECT_EQ(std::count(err.begin(), err.end(), '\n'), 1) << err;
  EXPECT_FALSE(fs::exists(tmp.file("bad/scene.toml")));
}

}  // namespace
}  // namespace cairn
