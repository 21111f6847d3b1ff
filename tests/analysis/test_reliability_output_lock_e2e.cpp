// One writer per catalogue and report folder (issue 20): while another process holds the
// folder's lock (core/folder_lock.hpp), `cairn analyze SNAPSHOT --out DIR`, `cairn analyze RUN`
// and `cairn report RUN` are refused with one line naming the holder and write nothing; once
// the holder is killed with -9, the next command takes the folder over and writes it whole.
#include <csignal>
#include <filesystem>
#include <string>
#include <vector>

#include <sys/wait.h>
#include <unistd.h>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "analysis/testing_clumps.hpp"
#include "core/folder_lock.hpp"
#include "core/snapshot.hpp"
#include "core/units.hpp"
#include "testing/run_binary.hpp"
#include "testing/temp_dir.hpp"
#include "testing/text_file.hpp"
#include "testing/tiny_scene.hpp"

namespace cairn {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;
using ::testing::StartsWith;

// Two 13-particle planetesimals far apart and a few single particles, with its /cloud.
Snapshot make_snapshot(double t_s) {
  Snapshot s;
  s.time_s = t_s;
  s.step = static_cast<std::uint64_t>(t_s);
  std::uint64_t id = 0;
  for (int j = 0; j < 2; ++j) testing::add_clump(s.particles, Vec3(1e6 * j, 0, 0), Vec3(0, 1.0 * j, 0), 1000.0, id);
  for (int j = 0; j < 3; ++j)
    s.particles.push_back(id++, testing::sphere_mass(1000.0), 1000.0, Vec3(0, 1e6 * (j + 1), 1e5), Vec3::Zero());
  CloudInfo c;
  c.mass_kg = 2.0 * (13.0 * 2 + 3) * testing::sphere_mass(1000.0);
  c.radius_m = 1e8;
  c.a_sun_m = units::AU_m;
  s.cloud = c;
  return s;
}

// Another process holding `dir`'s lock as an output folder, as a writer would; killed with -9
// (its lock dropped by the kernel, its lock file left behind) by kill_nine.
class Holder {
 public:
  explicit Holder(const fs::path& dir) {
    int ready[2];
    EXPECT_EQ(::pipe(ready), 0);
    pid_ = ::fork();
    if (pid_ == 0) {  // single-threaded test process: the child may run library code
      ::close(ready[0]);
      fs::create_directories(dir);
      const FolderLock lock(dir.string(), "test writer");
      [[maybe_unused]] const ssize_t n = ::write(ready[1], "1", 1);
      for (;;) ::pause();
    }
    ::close(ready[1]);
    char c = 0;
    EXPECT_EQ(::read(ready[0], &c, 1), 1) << "the holder could not take the lock of " << dir;
    ::close(ready[0]);
  }
  ~Holder() { kill_nine(); }
  pid_t pid() const { return pid_; }
  void kill_nine() {
    if (pid_ <= 0) return;
    ::kill(pid_, SIGKILL);
    int status = 0;
    ::waitpid(pid_, &status, 0);
    pid_ = -1;
  }

 private:
  pid_t pid_ = -1;
};

std::vector<std::string> names_in(const fs::path& dir) {
  std::vector<std::string> out;
  for (const auto& e : fs::recursive_directory_iterator(dir)) out.push_back(fs::relative(e.path(), dir).string());
  return out;
}

struct Case {
  std::string what;     // for the trace
  std::string args;     // the command after `cairn`
  fs::path out;         // the folder it writes
  std::string written;  // a file it writes there
};

TEST(ReliabilityOutputLock, SecondWriterIsRefusedNamingTheHolderAndASuccessorOfAKilledOneTakesOver) {
  testing::TempDir tmp("rel_output_lock");
  const fs::path run = tmp.path() / "run";
  fs::create_directories(run);
  write_snapshot((run / snapshot_file_name(100)).string(), make_snapshot(100.0));
  write_snapshot((run / snapshot_file_name(200)).string(), make_snapshot(200.0));
  testing::write_text(run / "scene.toml", testing::kTinyScene);
  const auto q = [](const fs::path& p) { return testing::shell_quoted(p); };
  const fs::path snap = run / snapshot_file_name(200);
  const std::vector<Case> cases = {
      {"analyze SNAPSHOT --out DIR", "analyze " + q(snap) + " --out " + q(tmp.path() / "one"), tmp.path() / "one",
       "catalogue.h5"},
      {"analyze RUN", "analyze " + q(run), run / "catalogue", "growth.csv"},
      {"report RUN", "report " + q(run) + " --no-plots --no-gallery --no-html", run / "report", "report.md"},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.what);
    Holder holder(c.out);
    const auto refused = testing::run_cairn(c.args);
    EXPECT_EQ(refused.exit_code, 1) << refused.err;
    // One error line (after the analysis's own notes, if any), naming the folder, the holder and the lock.
    const auto at = refused.err.rfind("cairn: ");
    const std::string line = at == std::string::npos ? refused.err : refused.err.substr(at);
    EXPECT_THAT(line, StartsWith("cairn: " + c.out.string() + " is in use by another writer (pid " +
                                 std::to_string(holder.pid()) + ": test writer since "));
    EXPECT_THAT(line, HasSubstr("(lock " + (c.out / kFolderLockFile).string() + ")\n"));
    EXPECT_EQ(testing::count_of(refused.err, "cairn: "), 1u) << refused.err;
    EXPECT_EQ(testing::count_of(line, "\n"), 1u) << refused.err;
    EXPECT_FALSE(fs::exists(c.out / c.written));
    EXPECT_EQ(names_in(c.out), std::vector<std::string>{kFolderLockFile}) << "the refused writer wrote into " << c.out;

    holder.kill_nine();  // its lock file stays, naming it; the kernel dropped the lock
    EXPECT_THAT(testing::read_text(c.out / kFolderLockFile), StartsWith("pid "));
    const auto successor = testing::run_cairn(c.args);
    EXPECT_EQ(successor.exit_code, 0) << successor.err;
    EXPECT_TRUE(fs::exists(c.out / c.written));
    EXPECT_THAT(testing::read_text(c.out / kFolderLockFile), HasSubstr(": cairn " + c.what.substr(0, 7)));
    const FolderLock free_after_exit(c.out.string(), "test");  // the successor let go when it exited
  }
}

}  // namespace
}  // namespace cairn
