// Suite folder layout, run stages (what a resumed suite still has to do), the state
// of every run (--status) and the Slurm scripts, on constructed folders.
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include <unistd.h>

#include <gtest/gtest.h>

#include "core/error.hpp"
#include "core/snapshot.hpp"
#include "stats/suite.hpp"
#include "suite/slurm.hpp"
#include "suite/suite_runner.hpp"
#include "testing/temp_dir.hpp"
#include "testing/text_file.hpp"

namespace fs = std::filesystem;
using cairn::testing::read_text;
using namespace cairn::stats;
using namespace cairn::suite;

namespace {

const char* three_runs = R"(
name = "three"
[base.run]
t_end_s = 10.0
[base.cloud]
n_particles = 50
[[group]]
runs_per_point = 1
[[group.axis]]
keys = ["cloud.f_rotation"]
label = "f"
values = [0.2, 0.4, 0.6]
)";

// A suite folder that does not exist yet, inside a scratch folder removed afterwards.
struct TempDir {
  cairn::testing::TempDir scratch{"runner_test"};
  fs::path path = scratch.path() / "suite";
};

}  // namespace

TEST(SuiteRunner, LaysOutOneSceneFolderPerRun) {
  TempDir tmp;
  const Suite suite = parse_suite_text(three_runs, "three.toml", ".");
  const auto runs = expand_suite(suite);
  lay_out_suite_folder(suite, runs, runs, tmp.path.string());
  EXPECT_EQ(read_text(tmp.path / "suite.toml"), std::string(three_runs));
  std::size_t n = 0;
  for (const auto& e : fs::directory_iterator(tmp.path / "runs")) {
    EXPECT_TRUE(fs::exists(e.path() / "scene.toml"));
    ++n;
  }
  EXPECT_EQ(n, 3u);
  EXPECT_EQ(read_text(tmp.path / "runs" / "s1-f0.4-r01" / "scene.toml"), runs[1].scene_text);
}

TEST(SuiteRunner, StagesFollowTheFilesPresent) {
  TempDir tmp;
  const fs::path run = tmp.path / "r";
  fs::create_directories(run);
  EXPECT_EQ(run_stage(run.string()), RunStage::fresh);
  std::ofstream(run / "diagnostics.csv") << "time_s\n";
  EXPECT_EQ(run_stage(run.string()), RunStage::fresh);  // no snapshot yet: start over
  std::ofstream(run / "snap_000100.h5") << "x";
  EXPECT_EQ(run_stage(run.string()), RunStage::started);
  fs::create_directories(run / "catalogue");
  std::ofstream(run / "catalogue" / "aggregates.csv") << "a\n";
  std::ofstream(run / "catalogue" / "systems.csv") << "a\n";
  EXPECT_EQ(run_stage(run.string()), RunStage::started);  // binaries.csv still missing
  std::ofstream(run / "catalogue" / "binaries.csv") << "a\n";
  EXPECT_EQ(run_stage(run.string()), RunStage::analysed);
}

TEST(SuiteRunner, ChangedSceneUnderAStartedRunIsAnError) {
  TempDir tmp;
  const Suite suite = parse_suite_text(three_runs, "three.toml", ".");
  const auto runs = expand_suite(suite);
  lay_out_suite_folder(suite, runs, runs, tmp.path.string());
  std::ofstream(tmp.path / "runs" / "s1-f0.2-r01" / "snap_000010.h5") << "x";
  std::string changed = three_runs;
  changed.replace(changed.find("t_end_s = 10.0"), 14, "t_end_s = 20.0");
  const Suite suite2 = parse_suite_text(changed, "three.toml", ".");
  try {
    lay_out_suite_folder(suite2, expand_suite(suite2), expand_suite(suite2), tmp.path.string());
    FAIL() << "expected an error";
  } catch (const cairn::Error& e) {
    EXPECT_NE(std::string(e.what()).find("s1-f0.2-r01"), std::string::npos) << e.what();
  }
  // The same suite again is fine (a resume).
  EXPECT_NO_THROW(lay_out_suite_folder(suite, runs, runs, tmp.path.string()));
}

TEST(SuiteRunner, RunListFollowsTheExpansionOrder) {
  TempDir tmp;
  const Suite suite = parse_suite_text(three_runs, "three.toml", ".");
  const auto runs = expand_suite(suite);
  // Laying out one run still lists them all.
  lay_out_suite_folder(suite, runs, {runs[2]}, tmp.path.string());
  const auto names = read_run_list(tmp.path.string());
  ASSERT_EQ(names.size(), 3u);
  for (std::size_t i = 0; i < 3; ++i) EXPECT_EQ(names[i], runs[i].name);
  EXPECT_TRUE(fs::exists(tmp.path / "runs" / runs[2].name / "scene.toml"));
  EXPECT_FALSE(fs::exists(tmp.path / "runs" / runs[0].name));
  EXPECT_THROW(read_run_list((tmp.path / "runs").string()), cairn::FileError);
  // An older folder without runs.txt: its run folders, sorted.
  fs::remove(tmp.path / "runs.txt");
  fs::create_directories(tmp.path / "runs" / "s0-r01");
  EXPECT_EQ(read_run_list(tmp.path.string()), (std::vector<std::string>{"s0-r01", runs[2].name}));
}

namespace {

void write_snapshot_at(const fs::path& path, double time_s, std::uint64_t step) {
  cairn::Snapshot s;
  s.time_s = time_s;
  s.step = step;
  s.particles.resize(2);
  for (std::size_t i = 0; i < 2; ++i) {
    s.particles.id[i] = i + 1;
    s.particles.mass_kg[i] = 1.0;
    s.particles.radius_m[i] = 1.0;
    s.particles.position_m[i] = cairn::Vec3(10.0 * i, 0.0, 0.0);
  }
  cairn::write_snapshot(path.string(), s);
}

}  // namespace

TEST(SuiteRunner, StatusOfAHalfFinishedSuite) {
  TempDir tmp;
  const char* four = R"(
name = "four"
[base.run]
t_end_s = 1.0e6
dt_s = 100.0
[base.cloud]
n_particles = 50
[[group]]
runs_per_point = 4
)";
  const Suite suite = parse_suite_text(four, "four.toml", ".");
  const auto runs = expand_suite(suite);
  ASSERT_EQ(runs.size(), 4u);
  lay_out_suite_folder(suite, runs, {runs[0], runs[1], runs[2]}, tmp.path.string());
  const fs::path finished = tmp.path / "runs" / runs[0].name;
  const fs::path running = tmp.path / "runs" / runs[1].name;
  const fs::path failed = tmp.path / "runs" / runs[2].name;

  // Finished: analysed (the catalogue's three tables).
  write_snapshot_at(finished / "snap_000000.h5", 0.0, 0);
  fs::create_directories(finished / "catalogue");
  for (const char* f : {"aggregates.csv", "systems.csv", "binaries.csv"}) std::ofstream(finished / "catalogue" / f) << "a\n";
  // Running: the newest snapshot that reads back gives t (a partial newest one is skipped).
  write_snapshot_at(running / "snap_000000.h5", 0.0, 0);
  write_snapshot_at(running / "snap_000100.h5", 2.5e5, 100);
  std::ofstream(running / "snap_000200.h5") << "partial";
  // Failed: failed.txt names the failure and its log.
  write_snapshot_at(failed / "snap_000000.h5", 0.0, 0);
  write_snapshot_at(failed / "snap_000040.h5", 1.0e5, 40);
  std::ofstream(failed / "run.log") << "step 1\nstep 2\ncairn: particle 7: position is not finite\n\n";
  record_run_failure(failed.string(), "cairn run exited 1", (failed / "run.log").string());
  // The fourth run has no folder: not started.

  std::vector<RunStatus> states;
  for (const auto& name : read_run_list(tmp.path.string())) states.push_back(run_status(tmp.path.string(), name));
  ASSERT_EQ(states.size(), 4u);
  EXPECT_EQ(states[0].state, RunState::finished);
  EXPECT_EQ(states[1].state, RunState::running);
  ASSERT_TRUE(states[1].time_s.has_value());
  ASSERT_TRUE(states[1].t_end_s.has_value());
  EXPECT_EQ(*states[1].time_s, 2.5e5);
  EXPECT_EQ(*states[1].t_end_s, 1.0e6);
  EXPECT_EQ(states[2].state, RunState::failed);
  EXPECT_EQ(states[2].failure, "cairn run exited 1");
  EXPECT_EQ(states[2].log_last_line, "cairn: particle 7: position is not finite");
  EXPECT_EQ(states[3].state, RunState::not_started);

  const std::string text = format_status(states);
  std::istringstream lines(text);
  std::vector<std::string> l;
  for (std::string line; std::getline(lines, line);) l.push_back(line);
  ASSERT_EQ(l.size(), 5u) << text;
  EXPECT_EQ(l[0], runs[0].name + "  finished");
  EXPECT_EQ(l[1], runs[1].name + "  running at t = 2.5e+05 s of 1e+06 s (25 %)");
  EXPECT_EQ(l[2], runs[2].name + "  failed: cairn run exited 1 at t = 1e+05 s of 1e+06 s (10 %); log: cairn: particle 7: "
                                 "position is not finite");
  EXPECT_EQ(l[3], runs[3].name + "  not started");
  EXPECT_EQ(l[4], "4 runs: 1 finished, 1 running, 1 failed, 1 not started");

  // A new attempt clears the failure: the run counts as running again.
  clear_run_failure(failed.string());
  EXPECT_EQ(run_status(tmp.path.string(), runs[2].name).state, RunState::running);
}

TEST(SuiteRunner, SlurmScriptsRequeueAtTheWarningAndLogEveryAttempt) {
  TempDir tmp;
  const Suite suite = parse_suite_text(three_runs, "three.toml", ".");
  const auto runs = expand_suite(suite);
  SlurmOptions o;
  o.cpus_per_task = 4;
  o.time = "1-00:00:00";
  o.mem = "4G";
  o.partition = "long";
  o.account = "proj42";
  o.qos = "normal";
  o.sbatch_lines = {"gres=gpu:1", "--constraint=haswell"};
  o.signal_before_s = 600;
  const auto s = write_slurm_scripts(suite, runs, "/data/three.toml", tmp.path.string(), "/opt/cairn/bin/cairn", o);
  // No run folder: the tasks lay out their own.
  EXPECT_FALSE(fs::exists(tmp.path / "runs"));
  EXPECT_EQ(read_run_list(tmp.path.string()).size(), 3u);
  EXPECT_EQ(s.run_list_path, (tmp.path / "runs.txt").string());
  const std::string array = read_text(s.array_script_path);
  for (const char* line :
       {"#SBATCH --array=0-2\n", "#SBATCH --cpus-per-task=4\n", "#SBATCH --time=1-00:00:00\n", "#SBATCH --mem=4G\n",
        "#SBATCH --partition=long\n", "#SBATCH --account=proj42\n", "#SBATCH --qos=normal\n",
        "#SBATCH --gres=gpu:1\n", "#SBATCH --constraint=haswell\n", "#SBATCH --requeue\n",
        "#SBATCH --signal=B:USR1@600\n", "#SBATCH --open-mode=append\n", "_%A_%a.log\n", "trap on_warning USR1",
        "scontrol requeue \"${SLURM_ARRAY_JOB_ID}_${SLURM_ARRAY_TASK_ID}\"", "_attempt${ATTEMPT}.log", "--only \"$NAME\"", "'/data/three.toml'",
        "'/opt/cairn/bin/cairn'"})
    EXPECT_NE(array.find(line), std::string::npos) << line << "\n" << array;
  // Only the warning requeues: scancel (TERM) must not bring a task back.
  const std::size_t stop_trap = array.find("on_stop() {");
  ASSERT_NE(stop_trap, std::string::npos);
  EXPECT_EQ(array.substr(stop_trap, array.find('\n', stop_trap) - stop_trap).find("warned"), std::string::npos);
  const std::string report = read_text(s.report_script_path);
  EXPECT_NE(report.find("suite \"$SUITE\" --status --check"), std::string::npos) << report;
  EXPECT_NE(report.find("#SBATCH --account=proj42\n"), std::string::npos) << report;
  EXPECT_NE(report.find("report_%j.log"), std::string::npos) << report;
  const std::string submit = read_text(s.submit_script_path);
  EXPECT_NE(submit.find("--dependency=afterany:$ARRAY"), std::string::npos) << submit;
  for (const auto& p : {s.array_script_path, s.report_script_path, s.submit_script_path})
    EXPECT_NE(fs::status(p).permissions() & fs::perms::owner_exec, fs::perms::none) << p;
  // The scripts run under bash: they must at least parse.
  for (const auto& p : {s.array_script_path, s.report_script_path, s.submit_script_path})
    EXPECT_EQ(std::system(("bash -n '" + p + "'").c_str()), 0) << p;
}

TEST(SuiteRunner, SlurmOptionsThatWouldBreakTheScriptAreRefused) {
  SlurmOptions o;
  o.time = "1:00\n#SBATCH --evil";
  EXPECT_THROW(check_slurm_options(o), cairn::Error);
  o = {};
  o.sbatch_lines = {"--a\nb"};
  EXPECT_THROW(check_slurm_options(o), cairn::Error);
  o = {};
  o.signal_before_s = 0;
  EXPECT_THROW(check_slurm_options(o), cairn::Error);
  EXPECT_NO_THROW(check_slurm_options(SlurmOptions{}));
}
