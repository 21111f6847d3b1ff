// A `cairn suite` killed with -9 (which no handler sees) leaves no `cairn run` behind (issue 20):
// every child of run_process is sent SIGTERM when its parent dies, so the run writes its final
// snapshot, exits 128 + SIGTERM and frees its folder's lock, and running the suite again resumes.
// The test process is made a child subreaper, so an orphan is reparented to it and its exit
// status can be read (and a leftover killed).
#include <csignal>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "core/folder_lock.hpp"
#include "core/snapshot.hpp"
#include "suite/process.hpp"
#include "testing/endless_suite.hpp"
#include "testing/run_binary.hpp"
#include "testing/temp_dir.hpp"
#include "testing/text_file.hpp"

namespace {

namespace fs = std::filesystem;
using cairn::testing::read_text;
using cairn::testing::wait_until;
using ::testing::HasSubstr;

// The status of `pid` (a child or an orphan reparented to this subreaper) once it has exited
// within `timeout_s`; nullopt when it still runs (it is then killed, so no test leaves it behind).
std::optional<int> reap_within(pid_t pid, double timeout_s) {
  int status = 0;
  const bool reaped = wait_until([&] { return ::waitpid(pid, &status, WNOHANG) == pid; }, timeout_s);
  if (reaped) return status;
  ::kill(pid, SIGKILL);
  ::waitpid(pid, &status, 0);
  return std::nullopt;
}

// The pid named by a lock file ("pid P: WHAT since T"), when its text starts with `what_prefix`
// after the pid; 0 otherwise.
pid_t lock_holder(const fs::path& lock_file, const std::string& what_prefix) {
  const std::string text = read_text(lock_file);
  if (text.rfind("pid ", 0) != 0) return 0;
  const auto colon = text.find(": ");
  if (colon == std::string::npos || text.compare(colon + 2, what_prefix.size(), what_prefix) != 0) return 0;
  return static_cast<pid_t>(std::stol(text.substr(4, colon - 4)));
}

class ReliabilitySuiteOrphan : public ::testing::Test {
 protected:
  void SetUp() override { ASSERT_EQ(::prctl(PR_SET_CHILD_SUBREAPER, 1), 0); }
};

TEST_F(ReliabilitySuiteOrphan, RunProcessChildGetsSigtermWhenItsParentIsKilled) {
  cairn::testing::TempDir tmp("rel_orphan_unit");
  const std::string pid_file = tmp.file("grandchild.pid");
  const pid_t middle = ::fork();
  ASSERT_GE(middle, 0);
  if (middle == 0) {  // the parent of run_process's child (single-threaded: fork is safe here)
    cairn::suite::run_process({"/bin/sh", "-c", "echo $$ > '" + pid_file + "'; exec sleep 30"}, tmp.file("log"));
    ::_exit(0);
  }
  ASSERT_TRUE(wait_until([&] { return read_text(pid_file).find('\n') != std::string::npos; }, 10.0));
  const pid_t grandchild = static_cast<pid_t>(std::stol(read_text(pid_file)));
  ::kill(middle, SIGKILL);
  int status = 0;
  ASSERT_EQ(::waitpid(middle, &status, 0), middle);
  const auto orphan = reap_within(grandchild, 5.0);
  ASSERT_TRUE(orphan.has_value()) << "the child of a killed run_process caller ran on";
  EXPECT_TRUE(WIFSIGNALED(*orphan) && WTERMSIG(*orphan) == SIGTERM) << "status " << *orphan;
}

TEST_F(ReliabilitySuiteOrphan, KillNineOfTheSuiteStopsItsRunWhichASecondSuiteResumes) {
  cairn::testing::TempDir tmp("rel_orphan_suite");
  cairn::testing::write_text(tmp.path() / "endless.toml", cairn::testing::endless_suite_text(1, 5));
  const fs::path out = tmp.path() / "suite";
  const std::vector<std::string> args = {"suite", (tmp.path() / "endless.toml").string(), "--out", out.string(),
                                         "--jobs", "1", "--no-report"};
  const pid_t suite = cairn::testing::spawn_cairn(args, tmp.path() / "suite1.log");
  ASSERT_GT(suite, 0);
  // The run is alive once its first snapshot is written (it holds its folder's lock by then).
  fs::path run;
  const bool alive = wait_until(
      [&] {
        if (run.empty() && fs::is_directory(out / "runs"))
          for (const auto& e : fs::directory_iterator(out / "runs")) run = e.path();
        return !run.empty() && fs::exists(run / cairn::snapshot_file_name(0)) &&
               lock_holder(run / cairn::kFolderLockFile, "cairn run") != 0;
      },
      60.0);
  if (!alive) ::kill(suite, SIGKILL);
  ASSERT_TRUE(alive) << read_text(tmp.path() / "suite1.log");
  const pid_t child = lock_holder(run / cairn::kFolderLockFile, "cairn run");
  ::kill(suite, SIGKILL);
  int status = 0;
  ASSERT_EQ(::waitpid(suite, &status, 0), suite);

  // The orphaned run stops as on SIGTERM: final snapshot, exit 128 + SIGTERM.
  const auto orphan = reap_within(child, 10.0);
  ASSERT_TRUE(orphan.has_value()) << "cairn run (pid " << child << ") ran on after kill -9 of cairn suite";
  ASSERT_TRUE(WIFEXITED(*orphan)) << "status " << *orphan;
  EXPECT_EQ(WEXITSTATUS(*orphan), 128 + SIGTERM) << read_text(run / "run.log");
  EXPECT_THAT(read_text(run / "run.log"), HasSubstr("interrupted at step"));
  { const cairn::FolderLock free_now(run.string(), "test"); }  // nobody holds the folder

  // The same command again resumes the run (its lock is free); stopped with SIGTERM, it
  // stops the resumed run cleanly.
  const pid_t again = cairn::testing::spawn_cairn(args, tmp.path() / "suite2.log");
  ASSERT_GT(again, 0);
  const bool resumed = wait_until(
      [&] {
        const pid_t p = lock_holder(run / cairn::kFolderLockFile, "cairn run --resume");
        return p != 0 && p != child;
      },
      60.0);
  ::kill(again, SIGTERM);
  const auto second = reap_within(again, 60.0);
  ASSERT_TRUE(resumed) << read_text(tmp.path() / "suite2.log") << read_text(run / "run.log");
  ASSERT_TRUE(second.has_value());
  ASSERT_TRUE(WIFEXITED(*second));
  EXPECT_EQ(WEXITSTATUS(*second), 128 + SIGTERM);
  const std::string log = read_text(tmp.path() / "suite2.log");
  EXPECT_THAT(log, HasSubstr("1 to resume"));
  EXPECT_THAT(log, HasSubstr("stopped by signal 15"));
  EXPECT_THAT(log, ::testing::Not(HasSubstr("FAILED")));
  EXPECT_FALSE(fs::exists(run / "failed.txt"));
  EXPECT_THAT(read_text(run / "run.log"), ::testing::Not(HasSubstr("in use by another writer")));
}

}  // namespace
