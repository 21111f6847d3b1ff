// The report job of `cairn suite --emit-slurm` (suite/slurm.cpp, report.sh) run by bash
// with stand-ins for `cairn` and `sbatch` on PATH: Slurm may start it while a task is
// between its requeue and its next attempt (the task counts as ended for a moment), so a
// task whose last outcome line says "requeued" must make the report wait for the array
// again instead of giving up; a finished suite gets its report; a failed run is named and
// nothing is resubmitted; the waiting is bounded.
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include <sys/wait.h>

#include <gtest/gtest.h>

#include "stats/suite.hpp"
#include "suite/slurm.hpp"
#include "testing/temp_dir.hpp"

namespace fs = std::filesystem;

namespace {

std::string slurp(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

void write_executable(const fs::path& p, const std::string& text) {
  std::ofstream(p) << text;
  fs::permissions(p, fs::perms::owner_all);
}

struct Outcome {
  int exit_code = -1;
  std::string out;
  std::string sbatch_calls;  // one line of arguments per call of the fake sbatch
  std::string cairn_calls;   // likewise for the fake cairn
};

// A suite folder whose report.sh uses a fake cairn (`--status --check` exits
// `status_exit`) and a fake sbatch (records its arguments, prints job id 77).
class ReportScript : public ::testing::Test {
 protected:
  void SetUp() override {
    const std::string suite_text =
        "name = \"r\"\nseed_base = 1\n[base.run]\nt_end_s = 1.0\ndt_s = 0.1\n"
        "[base.cloud]\nn_particles = 10\n[[group]]\nsuite = \"1\"\nruns_per_point = 2\n";
    const auto suite = cairn::stats::parse_suite_text(suite_text, "r.toml", tmp.path().string());
    const auto runs = cairn::stats::expand_suite(suite);
    scripts = cairn::suite::write_slurm_scripts(suite, runs, tmp.file("r.toml"), tmp.file("suite"),
                                                tmp.file("bin/cairn"), {});
    fs::create_directories(tmp.path() / "bin");
    fs::create_directories(scripts.log_directory);
  }

  Outcome run_report(int status_exit, const std::string& extra_args) {
    const fs::path bin = tmp.path() / "bin";
    write_executable(bin / "cairn", "#!/bin/bash\necho \"$*\" >> '" + (bin / "cairn_calls").string() +
                                        "'\n[ \"$3\" = --status ] && exit " + std::to_string(status_exit) +
                                        "\nexit 0\n");
    write_executable(bin / "sbatch", "#!/bin/bash\necho \"$*\" >> '" + (bin / "sbatch_calls").string() +
                                         "'\necho 77\n");
    fs::remove(bin / "cairn_calls");
    fs::remove(bin / "sbatch_calls");
    Outcome o;
    const std::string cmd = "PATH='" + bin.string() + "':/usr/bin:/bin bash '" + scripts.report_script_path + "' " +
                            extra_args + " 2>&1";
    FILE* p = ::popen(cmd.c_str(), "r");
    char buf[4096];
    for (std::size_t n; (n = std::fread(buf, 1, sizeof buf, p)) > 0;) o.out.append(buf, n);
    const int status = ::pclose(p);
    o.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    o.sbatch_calls = slurp(bin / "sbatch_calls");
    o.cairn_calls = slurp(bin / "cairn_calls");
    return o;
  }

  void task_log(int task, const std::string& text) {
    std::ofstream(fs::path(scripts.log_directory) / ("run_5_" + std::to_string(task) + ".log")) << text;
  }

  cairn::testing::TempDir tmp{"report_job"};
  cairn::suite::SlurmScripts scripts;
};

const std::string kFinished =
    "2026-01-01 00:00:00 s1-r01: attempt 0 on n1, output in x\n2026-01-01 00:01:00 s1-r01: finished\n";
const std::string kRequeued =
    "2026-01-01 00:00:00 s1-r02: attempt 0 on n1, output in x\n"
    "2026-01-01 00:01:00 s1-r02: stopped before the time limit (final snapshot written); requeued\n"
    "slurmstepd: error: *** JOB 5 ON n1 CANCELLED AT 2026-01-01T00:01:00 DUE TO JOB REQUEUE ***\n";

}  // namespace

TEST_F(ReportScript, EveryRunFinishedWritesTheReport) {
  task_log(0, kFinished);
  const Outcome o = run_report(0, "5");
  EXPECT_EQ(o.exit_code, 0) << o.out;
  EXPECT_NE(o.cairn_calls.find("report "), std::string::npos) << o.cairn_calls;
  EXPECT_TRUE(o.sbatch_calls.empty()) << o.sbatch_calls;
}

TEST_F(ReportScript, ARequeuedTaskMakesTheReportWaitForTheArrayAgain) {
  task_log(0, kFinished);
  task_log(1, kRequeued);
  const Outcome o = run_report(1, "5");
  EXPECT_EQ(o.exit_code, 0) << o.out;
  EXPECT_EQ(o.cairn_calls.find("report "), std::string::npos) << "no report before every run is finished";
  EXPECT_NE(o.sbatch_calls.find("--dependency=afterany:5"), std::string::npos) << o.sbatch_calls;
  EXPECT_NE(o.sbatch_calls.find("--begin=now+30"), std::string::npos) << o.sbatch_calls;
  EXPECT_NE(o.sbatch_calls.find(scripts.report_script_path + " 5 1"), std::string::npos) << o.sbatch_calls;
  EXPECT_NE(o.out.find("run_5_1.log"), std::string::npos) << o.out;
  EXPECT_NE(o.out.find("job 77"), std::string::npos) << o.out;
}

TEST_F(ReportScript, AFailedRunIsNamedAndNothingIsResubmitted) {
  task_log(0, kFinished);
  task_log(1, kRequeued + "2026-01-01 00:04:00 s1-r02: attempt 1 on n1, output in y\n"
                          "2026-01-01 00:05:00 s1-r02: stopped or failed (exit 2), not requeued; see y\n");
  const Outcome o = run_report(1, "5");
  EXPECT_EQ(o.exit_code, 1) << o.out;
  EXPECT_TRUE(o.sbatch_calls.empty()) << o.sbatch_calls;
  EXPECT_NE(o.out.find("report: not written"), std::string::npos) << o.out;
}

TEST_F(ReportScript, AFailedRequeueIsNotWaitedFor) {
  task_log(1, kRequeued + "s1-r02: scontrol requeue 5_1 failed; resubmit with: bash submit.sh\n");
  const Outcome o = run_report(1, "5");
  EXPECT_EQ(o.exit_code, 1) << o.out;
  EXPECT_TRUE(o.sbatch_calls.empty()) << o.sbatch_calls;
}

TEST_F(ReportScript, TheWaitingIsBounded) {
  task_log(1, kRequeued);
  const Outcome o = run_report(1, "5 10");
  EXPECT_EQ(o.exit_code, 1) << o.out;
  EXPECT_TRUE(o.sbatch_calls.empty()) << o.sbatch_calls;
}

TEST_F(ReportScript, SubmitPassesTheArrayIdToTheReportJob) {
  const std::string submit = slurp(scripts.submit_script_path);
  EXPECT_NE(submit.find("--dependency=afterany:$ARRAY report.sh \"$ARRAY\""), std::string::npos) << submit;
}
