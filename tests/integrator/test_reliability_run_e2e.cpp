// Reliability of `cairn run` as a process (issue 20): a full disk (a file-size limit or a
// small tmpfs) is one clear line with no HDF5 trace, no crash at exit and no temporary
// file left; one writer per run folder; SIGHUP/SIGQUIT/SIGUSR1 stop like SIGTERM (final
// snapshot, 128 + signal); SIGTERM during the cloud set-up is honoured; an out-of-range
// particle count is reported as such; the command line is recorded in the snapshots.
#include <chrono>
#include <csignal>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <sys/mount.h>
#include <sys/wait.h>
#include <unistd.h>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "core/folder_lock.hpp"
#include "core/snapshot.hpp"
#include "integrator/simulation.hpp"
#include "testing/run_binary.hpp"
#include "testing/temp_dir.hpp"
#include "testing/text_file.hpp"

namespace cairn {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;
using ::testing::Not;
using testing::read_text;
using testing::wait_for_file;
using testing::wait_until;

// 200 particles, gravity only: a snapshot is ~35 kB; 2e6 steps, always stopped here.
const char* kLongScene =
    "[run]\nt_end_s = 1.0e9\ndt_s = 500.0\noutput_every_s = 5.0e4\nseed = 2\ndiagnostics_every_steps = 50\n"
    "[cloud]\nn_particles = 200\n[gravity]\ntheta = 0.5\n[tides]\nenabled = true\n";

int count_lines(const std::string& s) {
  int n = 0;
  for (char c : s) n += c == '\n';
  return n;
}

bool has_temporaries(const std::string& dir) {
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(dir, ec))
    if (e.path().filename().string().find(".tmp.") != std::string::npos) return true;
  return false;
}

// `cairn args...` started in the background, standard output discarded, standard error to `err_file`.
pid_t spawn_cairn(const std::vector<std::string>& args, const std::string& err_file) {
  return testing::spawn_cairn(args, "/dev/null", err_file);
}

// Waits up to timeout_s for pid; kills it (and reports -2) past that. Exit code, or
// 1000 + signal when killed by a signal.
int wait_exit(pid_t pid, double timeout_s) {
  const auto t0 = std::chrono::steady_clock::now();
  int status = 0;
  while (waitpid(pid, &status, WNOHANG) == 0) {
    if (std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() > timeout_s) {
      kill(pid, SIGKILL);
      waitpid(pid, &status, 0);
      return -2;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  return WIFEXITED(status) ? WEXITSTATUS(status) : 1000 + WTERMSIG(status);
}

// `cairn run` under `ulimit -f` (1 kB blocks), with SIGXFSZ at its default action or ignored.
cairn::testing::CommandResult run_with_file_limit(int blocks, bool ignore_xfsz, const std::string& scene,
                                           const std::string& dir) {
  const std::string inner = std::string(ignore_xfsz ? "trap '' XFSZ; " : "") + "ulimit -f " +
                            std::to_string(blocks) + "; exec " + CAIRN_BINARY + " run " + scene + " --out " + dir +
                            " --progress quiet";
  const std::string cmd = "bash -c \"" + inner + "\" 2>" + dir + ".err; echo $?";
  cairn::testing::CommandResult r;
  FILE* pipe = ::popen(cmd.c_str(), "r");
  char buf[64] = {0};
  if (pipe && std::fgets(buf, sizeof buf, pipe)) r.exit_code = std::atoi(buf);
  if (pipe) ::pclose(pipe);
  r.err = read_text(dir + ".err");
  return r;
}

void expect_one_clear_disk_full_line(const cairn::testing::CommandResult& r, const std::string& dir,
                                     const std::string& reason) {
  EXPECT_EQ(r.exit_code, 1) << r.err;  // not 139 (segfault) nor 153 (SIGXFSZ)
  EXPECT_THAT(r.err, HasSubstr("cairn: " + dir + "/")) << r.err;
  EXPECT_THAT(r.err, HasSubstr(": cannot write: " + reason + " (disk full?)")) << r.err;
  EXPECT_THAT(r.err, Not(HasSubstr("HDF5-DIAG")));
  EXPECT_THAT(r.err, Not(HasSubstr("#000")));
  EXPECT_LE(count_lines(r.err), 4) << r.err;  // the set-up lines and the one error
  EXPECT_FALSE(has_temporaries(dir));
}

TEST(RunReliabilityE2E, FileSizeLimitIsOneClearLineWithoutCrash) {
  cairn::testing::TempDir tmp("rel_e2e_fsize");
  const std::string scene = tmp.file("long.toml");
  std::ofstream(scene) << kLongScene;
  for (const bool ignore : {false, true}) {
    // 20 kB: scene.toml and diagnostics.csv fit, snapshot 0 does not.
    const std::string dir = tmp.file(ignore ? "trapped" : "default");
    expect_one_clear_disk_full_line(run_with_file_limit(20, ignore, scene, dir), dir, "File too large");
    EXPECT_TRUE(list_run_snapshots(dir).empty());
  }
}

TEST(RunReliabilityE2E, SmallTmpfsFillsUpWithOneClearLine) {
  cairn::testing::TempDir tmp("rel_e2e_tmpfs");
  const std::string mnt = tmp.file("small");
  fs::create_directories(mnt);
  if (::mount("tmpfs", mnt.c_str(), "tmpfs", 0, "size=160k") != 0) GTEST_SKIP() << "cannot mount a tmpfs (not root?)";
  struct Unmount {
    std::string path;
    ~Unmount() { ::umount(path.c_str()); }
  } unmount{mnt};
  const std::string scene = tmp.file("long.toml");
  std::ofstream(scene) << kLongScene;
  const std::string dir = mnt + "/run";
  const auto r = cairn::testing::run_cairn("run " + scene + " --out " + dir + " --progress quiet");
  expect_one_clear_disk_full_line(r, dir, "No space left on device");
  // The snapshots written before the disk filled read back and resume would start there.
  for (const auto& [step, path] : list_run_snapshots(dir)) EXPECT_NO_THROW(read_snapshot(path)) << path;
}

TEST(RunReliabilityE2E, SecondRunIntoTheSameFolderIsRefused) {
  cairn::testing::TempDir tmp("rel_e2e_lock");
  const std::string scene = tmp.file("long.toml");
  std::ofstream(scene) << kLongScene;
  const std::string dir = tmp.file("run");
  const pid_t first = spawn_cairn({"run", scene, "--out", dir, "--progress", "quiet"}, tmp.file("err1"));
  ASSERT_GT(first, 0);
  ASSERT_TRUE(wait_for_file(dir + "/" + snapshot_file_name(0), 120.0));
  for (const std::string& args : {"run " + scene + " --out " + dir, "run " + scene + " --out " + dir + " --force",
                                  "run --resume " + dir}) {
    const auto second = cairn::testing::run_cairn(args);
    EXPECT_EQ(second.exit_code, 1) << args;
    EXPECT_THAT(second.err, HasSubstr("cairn: " + dir + " is in use by another writer (pid " + std::to_string(first)))
        << args;
  }
  EXPECT_TRUE(fs::exists(dir + "/" + snapshot_file_name(0)));  // --force deleted nothing
  kill(first, SIGTERM);
  EXPECT_EQ(wait_exit(first, 120.0), 128 + SIGTERM);
  // A writer killed with -9 leaves its lock file; the kernel dropped the lock, so its
  // successor takes over.
  const pid_t next = spawn_cairn({"run", "--resume", dir, "--progress", "quiet"}, tmp.file("err2"));
  ASSERT_GT(next, 0);
  // Once the lock file names it, the resume holds the lock.
  const std::string lock_file = dir + "/" + kFolderLockFile;
  wait_until([&] { return read_text(lock_file).rfind("pid " + std::to_string(next) + ":", 0) == 0; }, 120.0);
  kill(next, SIGKILL);
  EXPECT_EQ(wait_exit(next, 60.0), 1000 + SIGKILL);
  EXPECT_TRUE(fs::exists(dir + "/" + kFolderLockFile));
  const FolderLock successor(dir, "test");
  EXPECT_THAT(successor.previous_holder(), HasSubstr("pid " + std::to_string(next) + ": cairn run --resume"));
}

TEST(RunReliabilityE2E, HangupQuitAndUsr1StopWithAFinalSnapshot) {
  cairn::testing::TempDir tmp("rel_e2e_signals");
  const std::string scene = tmp.file("long.toml");
  std::ofstream(scene) << kLongScene;
  for (const int sig : {SIGHUP, SIGQUIT, SIGUSR1}) {
    const std::string dir = tmp.file("run_" + std::to_string(sig));
    const std::string err = tmp.file("err_" + std::to_string(sig));
    const pid_t pid = spawn_cairn({"run", scene, "--out", dir, "--progress", "quiet"}, err);
    ASSERT_GT(pid, 0);
    ASSERT_TRUE(wait_for_file(dir + "/" + snapshot_file_name(0), 120.0));
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
    kill(pid, sig);
    EXPECT_EQ(wait_exit(pid, 120.0), 128 + sig) << read_text(err);
    EXPECT_THAT(read_text(err), HasSubstr("interrupted at step")) << sig;
    const auto snaps = list_run_snapshots(dir);
    ASSERT_GE(snaps.size(), 2u) << sig;
    EXPECT_NO_THROW(read_snapshot(snaps.back().second));
    EXPECT_FALSE(has_temporaries(dir));
  }
}

TEST(RunReliabilityE2E, SigtermDuringCloudSetUpIsHonoured) {
  cairn::testing::TempDir tmp("rel_e2e_setup");
  const std::string scene = tmp.file("big.toml");
  // Several seconds of cloud generation before the first step.
  std::ofstream(scene) << "[run]\nt_end_s = 10.0\ndt_s = 1.0\nseed = 1\n[cloud]\nn_particles = 1000000\n"
                          "[gravity]\ntheta = 0.5\n";
  const std::string dir = tmp.file("run");
  const pid_t pid = spawn_cairn({"run", scene, "--out", dir, "--progress", "plain"}, tmp.file("err"));
  ASSERT_GT(pid, 0);
  // The folder is made (handlers installed, scene read) just before the cloud is generated.
  ASSERT_TRUE(wait_for_file(dir, 120.0));
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  kill(pid, SIGTERM);
  EXPECT_EQ(wait_exit(pid, 30.0), 128 + SIGTERM) << read_text(tmp.file("err"));
  EXPECT_THAT(read_text(tmp.file("err")), HasSubstr("interrupted during set-up"));
  EXPECT_TRUE(list_run_snapshots(dir).empty());
}

TEST(RunReliabilityE2E, HugeParticleCountIsOutOfRangeNotInt64Max) {
  cairn::testing::TempDir tmp("rel_e2e_range");
  const std::string scene = tmp.file("huge.toml");
  std::ofstream(scene) << "[run]\nt_end_s = 10.0\ndt_s = 1.0\n[cloud]\nn_particles = 99999999999999999999\n";
  const auto r = cairn::testing::run_cairn("run " + scene + " --out " + tmp.file("run"));
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_THAT(r.err, HasSubstr("n_particles"));
  EXPECT_THAT(r.err, HasSubstr("out of range"));
  EXPECT_THAT(r.err, Not(HasSubstr("9223372036854775807")));
  EXPECT_EQ(count_lines(r.err), 1) << r.err;
}

TEST(RunReliabilityE2E, SnapshotsRecordTheCommandLine) {
  cairn::testing::TempDir tmp("rel_e2e_prov");
  const std::string scene = tmp.file("short.toml");
  std::ofstream(scene) << "[run]\nt_end_s = 1500.0\ndt_s = 500.0\nseed = 2\n[cloud]\nn_particles = 50\n[gravity]\ntheta = 0.5\n";
  const std::string dir = tmp.file("run");
  const auto r = cairn::testing::run_cairn("run " + scene + " --out " + dir + " --progress quiet");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const Snapshot s = read_snapshot(dir + "/" + snapshot_file_name(3));
  ASSERT_TRUE(s.scene);
  EXPECT_EQ(s.scene->command_line, std::string(CAIRN_BINARY) + " run " + scene + " --out " + dir + " --progress quiet");
  EXPECT_THAT(read_text(dir + "/provenance.txt"), HasSubstr(s.scene->command_line));
}

}  // namespace
}  // namespace cairn
