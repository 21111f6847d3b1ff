// Reliability of core I/O (issue 20): the rename error keeps its real reason, a write
// that hits a file-size limit is one clear error with the temporary file gone, FIFOs
// are refused at open instead of blocking, a (sparse) file larger than the memory is
// refused before it is read, and one writer per folder (core/folder_lock.hpp).
#include <chrono>
#include <csignal>
#include <filesystem>
#include <fstream>
#include <future>
#include <string>

#include <fcntl.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "core/atomic_file.hpp"
#include "core/error.hpp"
#include "core/file_checks.hpp"
#include "core/folder_lock.hpp"
#include "core/formats.hpp"
#include "core/snapshot.hpp"
#include "format_fixtures.hpp"
#include "testing/errors.hpp"
#include "testing/temp_dir.hpp"

namespace fs = std::filesystem;
using namespace cairn;
using ::testing::HasSubstr;
using ::testing::Not;
using cairn::testing::error_of;

namespace {

bool has_temporaries(const fs::path& dir) {
  for (const auto& e : fs::directory_iterator(dir))
    if (e.path().filename().string().find(".tmp.") != std::string::npos) return true;
  return false;
}

TEST(AtomicWriteReliability, RenameErrorKeepsItsReason) {
  cairn::testing::TempDir tmp("reliability_rename");
  const std::string target = tmp.file("occupied");
  fs::create_directories(target + "/inside");  // a non-empty folder: rename onto it fails
  const std::string e = error_of([&] { write_text_file_atomically(target, "text"); });
  EXPECT_THAT(e, HasSubstr("cannot rename the temporary file into place"));
  EXPECT_THAT(e, Not(HasSubstr("Success")));
  EXPECT_FALSE(has_temporaries(tmp.path()));
}

// In a child process with RLIMIT_FSIZE (as `ulimit -f`) and SIGXFSZ at its default
// action: the write must fail with one clear error, not kill the process.
TEST(AtomicWriteReliability, FileSizeLimitIsAClearErrorAndCleansUp) {
  cairn::testing::TempDir tmp("reliability_fsize");
  const std::string target = tmp.file("snap.h5");
  const std::string msg_file = tmp.file("msg");
  const pid_t pid = ::fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    std::signal(SIGXFSZ, SIG_DFL);
    rlimit lim{8192, 8192};
    ::setrlimit(RLIMIT_FSIZE, &lim);
    Snapshot s;
    for (int i = 0; i < 2000; ++i) s.particles.push_back(i, 1.0, 1.0, Vec3(i, 0, 0), Vec3::Zero(), Vec3::Zero());
    int code = 0;
    std::string text = "(no error)";
    try {
      write_snapshot(target, s);
    } catch (const Error& e) {
      text = e.what();
      code = 7;
    }
    rlimit big{RLIM_INFINITY, RLIM_INFINITY};
    ::setrlimit(RLIMIT_FSIZE, &big);  // may fail (hard limit lowered): the message is short
    std::ofstream(msg_file) << text;
    ::_exit(code);
  }
  int status = 0;
  ::waitpid(pid, &status, 0);
  ASSERT_TRUE(WIFEXITED(status)) << "killed by signal " << (WIFSIGNALED(status) ? WTERMSIG(status) : 0);
  EXPECT_EQ(WEXITSTATUS(status), 7);
  std::ifstream in(msg_file);
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_THAT(text, HasSubstr(target + ": cannot write: File too large (disk full?)"));
  EXPECT_FALSE(fs::exists(target));
  EXPECT_FALSE(has_temporaries(tmp.path()));
}

TEST(ReaderReliability, FifoIsRefusedAtOpenWithoutBlocking) {
  cairn::testing::TempDir tmp("reliability_fifo");
  const std::string fifo = tmp.file("pipe.ss");
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0644), 0);
  for (int which = 0; which < 3; ++which) {
    auto result = std::async(std::launch::async, [&] {
      return error_of([&] {
        if (which == 0) load_snapshot_any(fifo);
        else if (which == 1) count_snapshots_any(fifo);
        else read_snapshot(fifo);
      });
    });
    if (result.wait_for(std::chrono::seconds(10)) != std::future_status::ready) {
      const int fd = ::open(fifo.c_str(), O_WRONLY | O_NONBLOCK);  // unblock the reader
      if (fd >= 0) ::close(fd);
      ADD_FAILURE() << "reader " << which << " blocked on a FIFO";
    }
    const std::string e = result.get();
    EXPECT_THAT(e, HasSubstr(fifo)) << which;
    EXPECT_THAT(e, HasSubstr("not a regular file")) << which;
  }
}

TEST(ReaderReliability, SparseFileLargerThanMemoryIsRefusedBeforeReading) {
  cairn::testing::TempDir tmp("reliability_sparse");
  const auto available = available_memory_bytes();
  if (!available) GTEST_SKIP() << "no /proc/meminfo";
  // A tipsy header claiming as many star particles as fill 2x the available memory, and a
  // sparse file of exactly the size those records need.
  const std::uint64_t record = 44;  // tipsy star record, bytes
  const std::uint64_t n = static_cast<std::uint64_t>(2.0 * *available / static_cast<double>(record));
  if (n > 0x7fffffffULL) GTEST_SKIP() << "the memory is too large for a 32-bit tipsy count";
  fixtures::Bytes b;
  b.endian = fixtures::Endian::big;
  b.f64(0.0);
  b.i32(static_cast<std::int32_t>(n));
  b.i32(3);
  b.i32(0);
  b.i32(0);
  b.i32(static_cast<std::int32_t>(n));
  b.i32(0);
  const std::string path = tmp.file("huge.bin");
  fixtures::save(path, b.data);
  std::error_code ec;
  fs::resize_file(path, b.size() + n * record, ec);
  if (ec) GTEST_SKIP() << "cannot make a sparse file here: " << ec.message();
  const std::string e = error_of([&] { load_snapshot_any(path); });
  EXPECT_THAT(e, HasSubstr(path));
  EXPECT_THAT(e, HasSubstr("more than the"));
  EXPECT_THAT(e, Not(HasSubstr("bad_alloc")));
}

TEST(FolderLockReliability, OneHolderAtATimeAndASuccessorTakesOver) {
  cairn::testing::TempDir tmp("reliability_lock");
  const std::string dir = tmp.path().string();
  {
    FolderLock first(dir, "cairn run");
    EXPECT_TRUE(fs::exists(tmp.file(kFolderLockFile)));
    const std::string e = error_of([&] { FolderLock second(dir, "cairn run"); });
    EXPECT_THAT(e, HasSubstr(dir + " is in use by another writer (pid " + std::to_string(::getpid()) + ": cairn run"));
  }
  // Released: the next writer gets it.
  EXPECT_EQ(error_of([&] { FolderLock again(dir, "cairn run"); }), "(no error)");
  // A crashed writer's file (its pid, no lock held): taken over, the old holder reported.
  std::ofstream(tmp.file(kFolderLockFile)) << "pid 999999999: cairn run since 2026-01-01T00:00:00Z\n";
  FolderLock successor(dir, "cairn run --resume");
  EXPECT_EQ(successor.previous_holder(), "pid 999999999: cairn run since 2026-01-01T00:00:00Z");
  // A child process (another writer) is refused while this one holds the lock.
  const pid_t pid = ::fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    try {
      FolderLock other(dir, "child");
    } catch (const Error&) {
      ::_exit(3);
    }
    ::_exit(0);
  }
  int status = 0;
  ::waitpid(pid, &status, 0);
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 3);
}

TEST(FolderLockReliability, KilledHolderReleasesTheLock) {
  cairn::testing::TempDir tmp("reliability_lock_kill");
  const std::string dir = tmp.path().string();
  int ready[2];
  ASSERT_EQ(::pipe(ready), 0);
  const pid_t pid = ::fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    FolderLock lock(dir, "holder");
    [[maybe_unused]] const ssize_t n = ::write(ready[1], "x", 1);
    for (;;) ::pause();
  }
  char c = 0;
  ASSERT_EQ(::read(ready[0], &c, 1), 1);
  EXPECT_THAT(error_of([&] { FolderLock l(dir, "second"); }), HasSubstr("in use by another writer (pid " + std::to_string(pid)));
  ::kill(pid, SIGKILL);
  int status = 0;
  ::waitpid(pid, &status, 0);
  FolderLock successor(dir, "successor");
  EXPECT_THAT(successor.previous_holder(), HasSubstr("pid " + std::to_string(pid) + ": holder"));
  ::close(ready[0]);
  ::close(ready[1]);
}

}  // namespace
