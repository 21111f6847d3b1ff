// Reliability of the run folder (issues 20 and 17): the last step lands exactly on
// t_end with one final snapshot and restarts stay bit-exact across it; a resume refuses
// a changed step (time never runs backwards) and a bad diagnostics row (no row dropped
// silently); `run` never replaces an earlier run's files without force; stale
// temporaries are cleaned; a second writer is refused; a cloud too big for the memory
// is refused before allocating; every invocation is recorded (provenance).
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "core/error.hpp"
#include "core/file_checks.hpp"
#include "core/folder_lock.hpp"
#include "core/scene.hpp"
#include "core/snapshot.hpp"
#include "core/version.hpp"
#include "integrator/simulation.hpp"
#include "run_testing.hpp"
#include "testing/errors.hpp"
#include "testing/snapshot_checks.hpp"
#include "testing/temp_dir.hpp"
#include "testing/text_file.hpp"

namespace cairn {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;
using testing::error_of;
using testing::read_text;
using test::quiet;

// Gravity only, Hill frame; t_end = 10 250 s is 20.5 steps of 500 s: the last step is 250 s.
std::string scene_text(const std::string& dt = "500.0", const std::string& t_end = "10250.0") {
  return "[run]\nt_end_s = " + t_end + "\ndt_s = " + dt +
         "\noutput_every_s = 2500.0\nseed = 5\ndiagnostics_every_steps = 3\n"
         "[cloud]\nn_particles = 120\nf_rotation = 0.8\n[gravity]\ntheta = 0.5\n[tides]\nenabled = true\n";
}

// Runs scene_text() (read as `file`) into `dir` and stops it after step `stop_step`, as a
// signal would.
void run_until_stopped(std::uint64_t stop_step, const std::string& file, const std::string& dir,
                       RunOptions options = quiet()) {
  options.should_stop = [stop_step](std::uint64_t step) { return step == stop_step; };
  run_simulation(parse_scene_text(scene_text(), file), dir, options);
}

std::vector<std::uint64_t> steps_of(const std::string& dir) {
  std::vector<std::uint64_t> steps;
  for (const auto& [step, path] : list_run_snapshots(dir)) steps.push_back(step);
  return steps;
}

void expect_identical(const Snapshot& a, const Snapshot& b) {
  EXPECT_EQ(a.step, b.step);
  EXPECT_EQ(a.time_s, b.time_s);
  testing::expect_same_motion(a.particles, b.particles);
  ASSERT_TRUE(a.integrator && b.integrator);
  EXPECT_EQ(a.integrator->acceleration_m_s2, b.integrator->acceleration_m_s2);
}

TEST(RunReliability, LastStepLandsExactlyOnTEndWithOneFinalSnapshot) {
  cairn::testing::TempDir tmp("rel_end");
  const Scene scene = parse_scene_text(scene_text(), "end.toml");
  const RunResult r = run_simulation(scene, tmp.file("run"), quiet());
  EXPECT_EQ(r.end_step, 21u);
  EXPECT_EQ(r.final_step, 21u);
  EXPECT_EQ(time_at_step(21, 10250.0, 500.0), 10250.0);
  EXPECT_EQ(time_at_step(20, 10250.0, 500.0), 10000.0);
  const Snapshot last = read_snapshot(tmp.file("run/" + snapshot_file_name(21)));
  EXPECT_EQ(last.time_s, 10250.0);  // exactly, not 21 * 500 = 10 500
  // Snapshots every 5 steps; the one at step 20 is less than half an interval before the
  // end, so the final snapshot stands for it: one last snapshot, not two.
  EXPECT_EQ(steps_of(tmp.file("run")), (std::vector<std::uint64_t>{0, 5, 10, 15, 21}));
  // The last diagnostics row is at t_end too.
  const std::string csv = read_text(tmp.file("run/diagnostics.csv"));
  const auto last_line = csv.substr(csv.rfind('\n', csv.size() - 2) + 1);
  EXPECT_EQ(parse_diagnostics_csv_row(last_line.substr(0, last_line.size() - 1)).time_s, 10250.0);
}

TEST(RunReliability, RestartBeforeTheShortenedLastStepIsBitExact) {
  cairn::testing::TempDir tmp("rel_end_restart");
  const Scene scene = parse_scene_text(scene_text(), "end.toml");
  run_simulation(scene, tmp.file("full"), quiet());
  RunOptions stop = quiet();
  stop.should_stop = [](std::uint64_t step) { return step == 20; };  // just before the last step
  const RunResult first = run_simulation(scene, tmp.file("split"), stop);
  ASSERT_TRUE(first.interrupted);
  EXPECT_EQ(first.final_step, 20u);
  const RunResult second = resume_simulation(tmp.file("split"), quiet());
  EXPECT_EQ(second.final_step, 21u);
  expect_identical(read_snapshot(tmp.file("full/" + snapshot_file_name(21))),
                   read_snapshot(tmp.file("split/" + snapshot_file_name(21))));
}

TEST(RunReliability, ResumeRefusesAChangedStep) {
  cairn::testing::TempDir tmp("rel_dt");
  run_until_stopped(12, "dt.toml", tmp.file("run"));
  // Edit dt_s in the run's scene.toml, as a user might.
  std::ofstream(tmp.file("run/scene.toml")) << scene_text("250.0");
  const std::string e = error_of([&] { resume_simulation(tmp.file("run"), quiet()); });
  EXPECT_THAT(e, HasSubstr("time would not be continuous"));
  EXPECT_THAT(e, HasSubstr("at t = 6000 s"));
  EXPECT_EQ(steps_of(tmp.file("run")).back(), 12u);  // nothing written
}

TEST(RunReliability, ResumeRefusesABadDiagnosticsLineInsteadOfDroppingRows) {
  cairn::testing::TempDir tmp("rel_csv");
  run_until_stopped(12, "csv.toml", tmp.file("run"));
  const std::string csv_path = tmp.file("run/diagnostics.csv");
  std::string csv = read_text(csv_path);
  // Break the third data row (line 4 of the file).
  std::size_t at = 0;
  for (int i = 0; i < 3; ++i) at = csv.find('\n', at) + 1;
  csv.insert(at, "garbage,");
  std::ofstream(csv_path, std::ios::trunc) << csv;
  const std::string e = error_of([&] { resume_simulation(tmp.file("run"), quiet()); });
  EXPECT_THAT(e, HasSubstr(csv_path + ": line 4:"));
  EXPECT_EQ(read_text(csv_path), csv);  // untouched
}

TEST(RunReliability, RunRefusesAFolderWithAnEarlierRunsFilesWithoutForce) {
  cairn::testing::TempDir tmp("rel_force");
  const Scene scene = parse_scene_text(scene_text("500.0", "1000.0"), "f.toml");
  for (const char* name : {"diagnostics.csv", "scene.toml"}) {
    const std::string dir = tmp.file(std::string("run_") + name);
    fs::create_directories(dir);
    std::ofstream(dir + "/" + name) << "precious\n";
    const std::string e = error_of([&] { run_simulation(scene, dir, quiet()); });
    EXPECT_THAT(e, HasSubstr(dir + ": already holds " + name)) << name;
    EXPECT_THAT(e, HasSubstr("--force")) << name;
    EXPECT_EQ(read_text(dir + "/" + name), "precious\n");
    RunOptions force = quiet();
    force.force = true;
    EXPECT_EQ(run_simulation(scene, dir, force).final_step, 2u);
  }
  // The same scene text already in scene.toml (as `cairn suite` lays a run out) is no conflict.
  const std::string laid_out = tmp.file("suite_run");
  fs::create_directories(laid_out);
  std::ofstream(laid_out + "/scene.toml") << scene.source_text;
  EXPECT_EQ(run_simulation(scene, laid_out, quiet()).final_step, 2u);
}

TEST(RunReliability, ResumeRemovesStaleTemporaries) {
  cairn::testing::TempDir tmp("rel_tmp");
  run_until_stopped(4, "t.toml", tmp.file("run"));
  const std::string stale = tmp.file("run/.snap_000005.h5.tmp.4242.0");
  std::ofstream(stale) << "half a snapshot";
  const std::string stale_csv = tmp.file("run/.diagnostics.csv.tmp.4242.1");
  std::ofstream(stale_csv) << "half";
  resume_simulation(tmp.file("run"), quiet());
  EXPECT_FALSE(fs::exists(stale));
  EXPECT_FALSE(fs::exists(stale_csv));
}

TEST(RunReliability, SecondWriterIsRefused) {
  cairn::testing::TempDir tmp("rel_lock");
  const std::string dir = tmp.file("run");
  fs::create_directories(dir);
  const FolderLock held(dir, "another cairn run");
  const Scene scene = parse_scene_text(scene_text(), "l.toml");
  EXPECT_THAT(error_of([&] { run_simulation(scene, dir, quiet()); }), HasSubstr(dir + " is in use by another writer"));
  EXPECT_TRUE(list_run_snapshots(dir).empty());
}

TEST(RunReliability, CloudTooLargeForTheMemoryIsRefusedBeforeAllocating) {
  cairn::testing::TempDir tmp("rel_mem");
  const Scene scene = parse_scene_text(
      "[run]\nt_end_s = 10.0\ndt_s = 1.0\n[cloud]\nn_particles = 100000000\n[gravity]\ntheta = 0.5\n", "big.toml");
  const auto available = available_memory_bytes();
  if (!available) GTEST_SKIP() << "no /proc/meminfo";
  if (estimated_run_memory_bytes(1e8) <= *available) GTEST_SKIP() << "this machine has memory for 1e8 particles";
  const std::string e = error_of([&] { run_simulation(scene, tmp.file("run"), quiet()); });
  EXPECT_THAT(e, HasSubstr("big.toml: [cloud] n_particles = 100000000 needs about"));
  EXPECT_THAT(e, HasSubstr("available"));
}

TEST(RunReliability, EveryInvocationIsRecorded) {
  cairn::testing::TempDir tmp("rel_prov");
  RunOptions first_run = quiet();
  first_run.command_line = "cairn run p.toml --out run";
  run_until_stopped(4, "p.toml", tmp.file("run"), first_run);
  RunOptions again = quiet();
  again.command_line = "cairn run --resume run";
  resume_simulation(tmp.file("run"), again);
  const std::string prov = read_text(tmp.file("run/provenance.txt"));
  EXPECT_THAT(prov, HasSubstr("| step 0 | " + version_line() + " | cairn run p.toml --out run\n"));
  EXPECT_THAT(prov, HasSubstr("| step 4 | " + version_line() + " | cairn run --resume run\n"));
  EXPECT_THAT(git_commit(), ::testing::Not(::testing::IsEmpty()));
  const Snapshot first = read_snapshot(tmp.file("run/" + snapshot_file_name(0)));
  const Snapshot last = read_snapshot(tmp.file("run/" + snapshot_file_name(21)));
  ASSERT_TRUE(first.scene && last.scene);
  EXPECT_EQ(first.scene->command_line, "cairn run p.toml --out run");
  EXPECT_EQ(last.scene->command_line, "cairn run --resume run");
  EXPECT_EQ(last.scene->code_version, version_line());
}

}  // namespace
}  // namespace cairn
