// `cairn run` as a subprocess: exit codes, one-line errors, signals and resume.
#include <chrono>
#include <csignal>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>

#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include "core/snapshot.hpp"
#include "integrator/simulation.hpp"

extern char** environ;

namespace cairn {
namespace {

namespace fs = std::filesystem;

struct TempDir {
  fs::path path;
  explicit TempDir(const std::string& name) {
    path = fs::temp_directory_path() / ("cairn_test_e2e_" + name + "_" + std::to_string(::getpid()));
    fs::remove_all(path);
    fs::create_directories(path);
  }
  ~TempDir() { fs::remove_all(path); }
  std::string sub(const std::string& s) const { return (path / s).string(); }
};

std::string read_text(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

void write_text(const std::string& path, const std::string& text) { std::ofstream(path) << text; }

// Runs the binary synchronously; returns the exit code, stderr into *err.
int run_cairn(const std::string& args, const std::string& err_file, std::string* err) {
  const std::string cmd = std::string(CAIRN_BINARY) + " " + args + " > /dev/null 2> " + err_file;
  const int status = std::system(cmd.c_str());
  if (err) *err = read_text(err_file);
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

// Starts the binary with stderr to err_file; returns its pid.
pid_t spawn_cairn(const std::vector<std::string>& args, const std::string& err_file) {
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, 1, "/dev/null", O_WRONLY, 0);
  posix_spawn_file_actions_addopen(&actions, 2, err_file.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  std::vector<std::string> all = {CAIRN_BINARY};
  all.insert(all.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (std::string& a : all) argv.push_back(a.data());
  argv.push_back(nullptr);
  pid_t pid = -1;
  const int rc = posix_spawn(&pid, CAIRN_BINARY, &actions, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  return rc == 0 ? pid : -1;
}

bool wait_for_file(const std::string& path, double timeout_s) {
  const auto t0 = std::chrono::steady_clock::now();
  while (!fs::exists(path)) {
    if (std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() > timeout_s) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  return true;
}

int wait_exit_code(pid_t pid) {
  int status = 0;
  waitpid(pid, &status, 0);
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

// A long gravity-only run (2e6 steps): it is always stopped by a signal here.
const char* kLongScene =
    "[run]\nt_end_s = 1.0e9\ndt_s = 500.0\noutput_every_s = 1.0e8\nseed = 2\ndiagnostics_every_steps = 50\n"
    "[cloud]\nn_particles = 200\n[gravity]\ntheta = 0.5\n[tides]\nenabled = true\n";

TEST(RunE2E, SigtermWritesAFinalSnapshotAndResumeContinues) {
  TempDir tmp("signal");
  write_text(tmp.sub("long.toml"), kLongScene);
  const std::string dir = tmp.sub("run");
  const pid_t pid = spawn_cairn({"run", tmp.sub("long.toml"), "--out", dir, "--progress", "plain"}, tmp.sub("err1"));
  ASSERT_GT(pid, 0);
  ASSERT_TRUE(wait_for_file(dir + "/" + snapshot_file_name(0), 60.0));
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  ::kill(pid, SIGTERM);
  EXPECT_EQ(wait_exit_code(pid), 128 + SIGTERM);
  const std::string err = read_text(tmp.sub("err1"));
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
  const pid_t pid2 = spawn_cairn({"run", "--resume", dir, "--progress", "plain"}, tmp.sub("err2"));
  ASSERT_GT(pid2, 0);
  // The handlers are installed before "resuming" is printed.
  const auto t0 = std::chrono::steady_clock::now();
  while (read_text(tmp.sub("err2")).find("resuming") == std::string::npos &&
         std::chrono::steady_clock::now() - t0 < std::chrono::seconds(60))
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  ::kill(pid2, SIGINT);
  EXPECT_EQ(wait_exit_code(pid2), 128 + SIGINT);
  const std::string err2 = read_text(tmp.sub("err2"));
  EXPECT_NE(err2.find("resuming"), std::string::npos) << err2;
  const auto snaps2 = list_run_snapshots(dir);
  EXPECT_GT(snaps2.back().first, stopped) << err2;
}

TEST(RunE2E, FinishedRunsBadScenesAndOccupiedFolders) {
  TempDir tmp("cli");
  write_text(tmp.sub("short.toml"),
             "[run]\nt_end_s = 5000.0\ndt_s = 500.0\n[cloud]\nn_particles = 50\n[gravity]\ntheta = 0.5\n");
  std::string err;
  ASSERT_EQ(run_cairn("run " + tmp.sub("short.toml") + " --out " + tmp.sub("run"), tmp.sub("e"), &err), 0) << err;
  EXPECT_TRUE(fs::exists(tmp.sub("run/scene.toml")));
  EXPECT_TRUE(fs::exists(tmp.sub("run/diagnostics.csv")));
  EXPECT_TRUE(fs::exists(tmp.sub("run/") + snapshot_file_name(10)));
  EXPECT_NE(err.find("dt = 500 s"), std::string::npos) << err;  // the step is announced

  // Resuming a finished run: says so, exits 0.
  EXPECT_EQ(run_cairn("run --resume " + tmp.sub("run"), tmp.sub("e"), &err), 0) << err;
  EXPECT_NE(err.find("already finished"), std::string::npos) << err;

  // The same folder again without --resume: refused, one line naming the remedy.
  EXPECT_EQ(run_cairn("run " + tmp.sub("short.toml") + " --out " + tmp.sub("run"), tmp.sub("e"), &err), 1);
  EXPECT_NE(err.find("--resume"), std::string::npos) << err;
  EXPECT_EQ(std::count(err.begin(), err.end(), '\n'), 1) << err;

  // A misspelt key: non-zero, one line naming it.
  write_text(tmp.sub("bad.toml"), "[run]\nt_end_s = 1.0\ndt_s = 1.0\n[cloud]\nn_particle = 5\n");
  EXPECT_EQ(run_cairn("run " + tmp.sub("bad.toml") + " --out " + tmp.sub("bad"), tmp.sub("e"), &err), 1);
  EXPECT_NE(err.find("n_particle"), std::string::npos) << err;
  EXPECT_EQ(std::count(err.begin(), err.end(), '\n'), 1) << err;
  EXPECT_FALSE(fs::exists(tmp.sub("bad/scene.toml")));
}

}  // namespace
}  // namespace cairn
