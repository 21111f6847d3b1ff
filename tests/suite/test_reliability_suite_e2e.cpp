// `cairn suite` under faults (issue 20): a SIGHUP (closed terminal) reaches both running
// children, which stop with a final snapshot, and the suite waits for them (no orphan);
// a suite that would expand to an absurd number of runs is refused at once.
#include <algorithm>
#include <chrono>
#include <csignal>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <sys/wait.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include "core/error.hpp"
#include "stats/suite.hpp"
#include "testing/csv_file.hpp"
#include "testing/endless_suite.hpp"
#include "testing/run_binary.hpp"
#include "testing/temp_dir.hpp"

namespace {

namespace fs = std::filesystem;
using cairn::testing::count_snapshots;
using cairn::testing::processes_naming;
using cairn::testing::read_text;

TEST(ReliabilitySuite, SighupReachesBothRunsWhichStopCleanlyAndLeaveNoOrphan) {
  cairn::testing::TempDir tmp("rel_suite_hup");
  const cairn::testing::EndlessSuitePaths suite(tmp.path());
  int status = 0;
  cairn::testing::signal_endless_suite(suite, SIGHUP, status);
  ASSERT_FALSE(::testing::Test::HasFatalFailure());
  const fs::path &a = suite.a, &b = suite.b;
  const auto left = processes_naming(suite.out.string());
  for (const auto& orphan : left) ::kill(orphan.pid, SIGKILL);  // so a failing run of this test leaves nothing behind
  ASSERT_TRUE(WIFEXITED(status)) << "cairn suite was killed by SIGHUP instead of stopping its runs";
  EXPECT_EQ(WEXITSTATUS(status), 128 + SIGHUP) << read_text(tmp.path() / "suite.log");
  EXPECT_TRUE(left.empty()) << left.size() << " orphaned cairn processes";
  // Each child was stopped (as by SIGTERM) and wrote its final snapshot before exiting.
  EXPECT_EQ(count_snapshots(a), 2u) << read_text(a / "run.log");
  EXPECT_EQ(count_snapshots(b), 2u) << read_text(b / "run.log");
  const std::string log = read_text(tmp.path() / "suite.log");
  EXPECT_EQ(cairn::testing::count_of(log, "stopped by signal 1 "), 2u) << log;
  EXPECT_FALSE(fs::exists(a / "failed.txt"));
  EXPECT_FALSE(fs::exists(b / "failed.txt"));
}

TEST(ReliabilitySuite, AnAbsurdNumberOfRunsIsRefusedAtOnce) {
  const std::string base = "[base.run]\nt_end_s = 1.0\n";
  // Directly: the parser refuses before anything is expanded.
  for (const std::string& text :
       {"runs_per_point = 1000000000\n" + base + "[[group]]\n",
        base + "[[group]]\nruns_per_point = 101\n[[group.axis]]\nkeys = [\"cloud.f_rotation\"]\nlabel = \"f\"\n"
               "values = [0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 1.0, 1.1, 1.2, 1.3, 1.4, 1.5, 1.6, 1.7, 1.8, 1.9, "
               "2.0, 2.1, 2.2, 2.3, 2.4, 2.5, 2.6, 2.7, 2.8, 2.9, 3.0, 3.1, 3.2, 3.3, 3.4, 3.5, 3.6, 3.7, 3.8, 3.9, "
               "4.0, 4.1, 4.2, 4.3, 4.4, 4.5, 4.6, 4.7, 4.8, 4.9, 5.0, 5.1, 5.2, 5.3, 5.4, 5.5, 5.6, 5.7, 5.8, 5.9, "
               "6.0, 6.1, 6.2, 6.3, 6.4, 6.5, 6.6, 6.7, 6.8, 6.9, 7.0, 7.1, 7.2, 7.3, 7.4, 7.5, 7.6, 7.7, 7.8, 7.9, "
               "8.0, 8.1, 8.2, 8.3, 8.4, 8.5, 8.6, 8.7, 8.8, 8.9, 9.0, 9.1, 9.2, 9.3, 9.4, 9.5, 9.6, 9.7, 9.8, 9.9, "
               "10.0]\n"}) {
    try {
      cairn::stats::parse_suite_text(text, "big.toml", ".");
      ADD_FAILURE() << "accepted:\n" << text;
    } catch (const cairn::Error& e) {
      EXPECT_NE(std::string(e.what()).find("more than 10000 runs"), std::string::npos) << e.what();
      EXPECT_EQ(std::string(e.what()).rfind("big.toml: group 1", 0), 0u) << e.what();
    }
  }
  // At the cap exactly: accepted (100 x 100 = 10000).
  std::string values;
  for (int k = 1; k <= 100; ++k) values += (k > 1 ? ", " : "") + std::to_string(k) + ".0";
  const auto at_cap = cairn::stats::parse_suite_text(
      base + "[[group]]\nruns_per_point = 100\n[[group.axis]]\nkeys = [\"cloud.f_rotation\"]\nlabel = \"f\"\nvalues = [" +
          values + "]\n",
      "cap.toml", ".");
  EXPECT_EQ(at_cap.groups.at(0).runs_per_point, 100u);

  // The command: one line and exit 1 within the timeout (`timeout` exits 124 when it hangs).
  cairn::testing::TempDir tmp("rel_suite_cap");
  std::ofstream(tmp.path() / "big.toml") << "runs_per_point = 1000000000\n" << base << "[[group]]\n";
  const std::string cmd = "timeout 60 '" + std::string(CAIRN_BINARY) + "' suite '" + (tmp.path() / "big.toml").string() +
                          "' --out '" + (tmp.path() / "out").string() + "' --dry-run 2>'" +
                          (tmp.path() / "err.txt").string() + "' >/dev/null";
  const int status = std::system(cmd.c_str());
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 1);
  const std::string err = read_text(tmp.path() / "err.txt");
  EXPECT_NE(err.find("more than 10000 runs"), std::string::npos) << err;
  EXPECT_EQ(std::count(err.begin(), err.end(), '\n'), 1) << err;
}

}  // namespace
