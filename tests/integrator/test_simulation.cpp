// The run loop (integrator/simulation.hpp): exact restarts, thread independence, the
// output folder's contents, and scene-level errors.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <string>

#include <gtest/gtest.h>

#include "core/error.hpp"
#include "core/scene.hpp"
#include "core/snapshot.hpp"
#include "core/units.hpp"
#include "integrator/initial_conditions.hpp"
#include "integrator/simulation.hpp"
#include "run_testing.hpp"
#include "testing/snapshot_checks.hpp"
#include "testing/temp_dir.hpp"
#include "testing/text_file.hpp"

namespace cairn {
namespace {

namespace fs = std::filesystem;

using ::cairn::testing::read_text;
using ::cairn::testing::TempDir;

using ::cairn::test::quiet;

// 100 spheres (1 km, 1000 kg/m^3) on a jittered lattice, falling inward with random
// velocities: contacts start within a few tens of steps.
std::string write_clump(const std::string& path) {
  Snapshot snap;
  std::mt19937_64 rng(2024);
  const double r = 1000.0, m = 4.0 / 3.0 * units::pi * r * r * r * 1000.0;
  std::uint64_t id = 100;
  for (int i = 0; i < 5; ++i)
    for (int j = 0; j < 5; ++j)
      for (int k = 0; k < 4; ++k) {
        const Vec3 x = 2300.0 * Vec3(i - 2.0, j - 2.0, k - 1.5) +
                       100.0 * Vec3(uniform_01(rng) - 0.5, uniform_01(rng) - 0.5, uniform_01(rng) - 0.5);
        const Vec3 v = -x / 3000.0 + Vec3(uniform_01(rng) - 0.5, uniform_01(rng) - 0.5, uniform_01(rng) - 0.5);
        const Vec3 w = 1e-3 * Vec3(uniform_01(rng) - 0.5, uniform_01(rng) - 0.5, uniform_01(rng) - 0.5);
        snap.particles.push_back(id++, m, r, x, v, w);
      }
  write_snapshot(path, snap);
  return path;
}

// Contacts with friction on every channel, tree gravity, a fixed step of 7 s
// (tau ~ 147 s for k_n = 1e9), 100 steps, snapshots every 50, rows every 10.
std::string clump_scene(const std::string& initial) {
  return "initial = \"" + initial + "\"\n"
         "[run]\nt_end_s = 700.0\ndt_s = 7.0\noutput_every_s = 350.0\nseed = 3\ndiagnostics_every_steps = 10\n"
         "[gravity]\ntheta = 0.5\n"
         "[contacts]\nk_n = 1.0e9\neps_n = 0.5\neps_t = 0.5\nmu_s = 0.5\nmu_r = 0.5\nmu_t = 0.5\n";
}

// A small rotating cloud in the Hill frame, gravity only.
std::string tidal_cloud_scene() {
  return "[run]\nt_end_s = 2.0e4\ndt_s = 500.0\noutput_every_s = 1.0e4\nseed = 5\ndiagnostics_every_steps = 10\n"
         "[cloud]\nn_particles = 300\nf_rotation = 0.8\n"
         "[gravity]\ntheta = 0.5\n"
         "[tides]\nenabled = true\n";
}

void expect_identical(const Snapshot& a, const Snapshot& b) {
  EXPECT_EQ(a.step, b.step);
  EXPECT_EQ(a.time_s, b.time_s);
  ::cairn::testing::expect_same_particles(a.particles, b.particles);
  ASSERT_EQ(a.integrator.has_value(), b.integrator.has_value());
  if (a.integrator) ::cairn::testing::expect_same_integrator(*a.integrator, *b.integrator);
  ASSERT_EQ(a.contacts.has_value(), b.contacts.has_value());
  if (a.contacts) ::cairn::testing::expect_same_contacts(*a.contacts, *b.contacts);
}

Snapshot snap_at(const std::string& dir, std::uint64_t step) {
  return read_snapshot((fs::path(dir) / snapshot_file_name(step)).string());
}

TEST(Simulation, InterruptAndResumeEqualsContinuousRunWithFrictionalContacts) {
  TempDir tmp("restart");
  const std::string ics = write_clump(tmp.file("clump.h5"));
  const Scene scene = parse_scene_text(clump_scene(ics), "clump.toml");

  const RunResult full = run_simulation(scene, tmp.file("full"), quiet());
  ASSERT_EQ(full.final_step, 100u);
  ASSERT_FALSE(full.interrupted);

  RunOptions stop = quiet();
  stop.should_stop = [](std::uint64_t step) { return step == 37; };  // mid-interval, as a signal
  const RunResult first = run_simulation(scene, tmp.file("split"), stop);
  EXPECT_TRUE(first.interrupted);
  EXPECT_EQ(first.final_step, 37u);
  const Snapshot at_stop = snap_at(tmp.file("split"), 37);
  // The test is only meaningful with persistent frictional contacts at the split.
  ASSERT_TRUE(at_stop.contacts.has_value());
  ASSERT_GT(at_stop.contacts->size(), 0u) << "no contacts at the restart point";
  double shear = 0.0;
  for (const Vec3& s : at_stop.contacts->shear_m) shear += s.norm();
  EXPECT_GT(shear, 0.0);

  const RunResult second = resume_simulation(tmp.file("split"), quiet());
  EXPECT_EQ(second.start_step, 37u);
  EXPECT_EQ(second.final_step, 100u);
  expect_identical(snap_at(tmp.file("full"), 50), snap_at(tmp.file("split"), 50));
  expect_identical(snap_at(tmp.file("full"), 100), snap_at(tmp.file("split"), 100));

  // diagnostics.csv of the resumed run: every step once, in order, as in the full run.
  const auto steps_of = [](const std::string& csv) {
    std::vector<std::uint64_t> steps;
    std::istringstream in(csv);
    std::string line;
    std::getline(in, line);
    while (std::getline(in, line)) steps.push_back(parse_diagnostics_csv_row(line).step);
    return steps;
  };
  const auto full_steps = steps_of(read_text(tmp.file("full/diagnostics.csv")));
  auto split_steps = steps_of(read_text(tmp.file("split/diagnostics.csv")));
  split_steps.erase(std::remove(split_steps.begin(), split_steps.end(), 37u), split_steps.end());
  EXPECT_EQ(full_steps, split_steps);
}

TEST(Simulation, HillFrameRunResumesExactlyAndRecordsTheFrame) {
  TempDir tmp("hill");
  const Scene scene = parse_scene_text(tidal_cloud_scene(), "hill.toml");
  run_simulation(scene, tmp.file("full"), quiet());
  RunOptions stop = quiet();
  stop.should_stop = [](std::uint64_t step) { return step == 20; };  // a snapshot step
  run_simulation(scene, tmp.file("split"), stop);
  resume_simulation(tmp.file("split"), quiet());
  const Snapshot a = snap_at(tmp.file("full"), 40), b = snap_at(tmp.file("split"), 40);
  expect_identical(a, b);
  ASSERT_TRUE(a.frame.has_value());
  EXPECT_DOUBLE_EQ(a.frame->orbital_frequency_rad_s, orbital_frequency_rad_s(units::G_SI, units::AU_m));
}

TEST(Simulation, ResultsDoNotDependOnTheThreadCount) {
  TempDir tmp("threads");
  const std::string ics = write_clump(tmp.file("clump.h5"));
  const Scene scene = parse_scene_text(clump_scene(ics), "clump.toml");
  run_simulation(scene, tmp.file("one"), quiet(1));
  run_simulation(scene, tmp.file("two"), quiet(2));
  expect_identical(snap_at(tmp.file("one"), 100), snap_at(tmp.file("two"), 100));
}

TEST(Simulation, OutputFolderHoldsSceneSnapshotsAndDiagnostics) {
  TempDir tmp("folder");
  const Scene scene = parse_scene_text(tidal_cloud_scene(), "hill.toml");
  const RunResult r = run_simulation(scene, tmp.file("run"), quiet());
  EXPECT_EQ(r.end_step, 40u);
  EXPECT_EQ(r.dt_s, 500.0);
  EXPECT_EQ(read_text(tmp.file("run/scene.toml")), tidal_cloud_scene());
  const auto snaps = list_run_snapshots(tmp.file("run"));
  ASSERT_EQ(snaps.size(), 3u);  // steps 0, 20, 40
  EXPECT_EQ(snaps[0].first, 0u);
  EXPECT_EQ(snaps[1].first, 20u);
  EXPECT_EQ(snaps[2].first, 40u);
  const Snapshot last = read_snapshot(snaps[2].second);
  EXPECT_DOUBLE_EQ(last.time_s, 2.0e4);
  ASSERT_TRUE(last.scene.has_value());
  EXPECT_EQ(last.scene->toml, tidal_cloud_scene());
  EXPECT_EQ(last.scene->seed, 5u);
  EXPECT_FALSE(last.scene->code_version.empty());
  ASSERT_TRUE(last.cloud.has_value());
  EXPECT_DOUBLE_EQ(last.cloud->mass_kg, 4.19e18);
  EXPECT_DOUBLE_EQ(last.cloud->a_sun_m, units::AU_m);
  EXPECT_DOUBLE_EQ(last.cloud->f_rotation, 0.8);
  EXPECT_DOUBLE_EQ(last.cloud->radius_m, 0.6 * hill_radius_m(4.19e18, units::AU_m));
  ASSERT_TRUE(last.integrator.has_value());
  EXPECT_EQ(last.integrator->acceleration_m_s2.size(), 300u);
  EXPECT_FALSE(last.contacts.has_value());  // no [contacts]

  const std::string csv = read_text(tmp.file("run/diagnostics.csv"));
  const std::string contract =
      "time_s,step,wall_s,kinetic_J,spin_J,potential_J,total_J,momentum_x_kg_m_s,momentum_y_kg_m_s,"
      "momentum_z_kg_m_s,angular_momentum_x_kg_m2_s,angular_momentum_y_kg_m2_s,"
      "angular_momentum_z_kg_m2_s,n_contacts,max_overlap_fraction";
  EXPECT_EQ(csv.substr(0, contract.size()), contract);
  std::istringstream in(csv);
  std::string line;
  std::getline(in, line);
  std::vector<std::uint64_t> steps;
  std::vector<Diagnostics> rows;
  while (std::getline(in, line)) {
    rows.push_back(parse_diagnostics_csv_row(line));
    steps.push_back(rows.back().step);
  }
  EXPECT_EQ(steps, (std::vector<std::uint64_t>{0, 10, 20, 30, 40}));
  EXPECT_DOUBLE_EQ(rows[2].time_s, 1.0e4);
  EXPECT_LT(rows.front().potential_J, 0.0);  // a bound cloud (tidal part included)
  // The Jacobi integral of a gravity-only cloud is conserved to the leapfrog's bound: here
  // h sqrt(G M / R^3) ~ 4e-4 so (h omega)^2 ~ 1e-7; the tree's force errors (not exactly
  // conservative) dominate, and 1e-4 bounds them at theta = 0.5 over 40 steps.
  ASSERT_TRUE(r.errors.has_value());
  EXPECT_LT(r.errors->energy, 1e-4);
}

TEST(Simulation, SceneWithoutGravityBuildsNoTree) {
  TempDir tmp("nogravity");
  const std::string ics = write_clump(tmp.file("clump.h5"));
  std::string text = clump_scene(ics);
  const std::string with = text;
  text.erase(text.find("[gravity]"), std::string("[gravity]\ntheta = 0.5\n").size());
  const RunResult off = run_simulation(parse_scene_text(text, "off.toml"), tmp.file("off"), quiet());
  EXPECT_EQ(off.gravity_counters.evaluations, 0u);
  EXPECT_EQ(off.gravity_counters.tree_builds, 0u);
  EXPECT_EQ(off.times.tree_build_s, 0.0);
  EXPECT_EQ(off.times.gravity_s, 0.0);
  // The counter can fail: with [gravity] one evaluation per step plus the initial one.
  const RunResult on = run_simulation(parse_scene_text(with, "on.toml"), tmp.file("on"), quiet());
  EXPECT_EQ(on.gravity_counters.evaluations, 101u);
  EXPECT_GE(on.gravity_counters.tree_builds, 1u);
  // Without gravity the potential column is zero.
  std::istringstream in(read_text(tmp.file("off/diagnostics.csv")));
  std::string line;
  std::getline(in, line);
  std::getline(in, line);
  EXPECT_EQ(parse_diagnostics_csv_row(line).potential_J, 0.0);
}

TEST(Simulation, RefusesToOverwriteARunUnlessForced) {
  TempDir tmp("overwrite");
  const Scene scene = parse_scene_text(tidal_cloud_scene(), "hill.toml");
  run_simulation(scene, tmp.file("run"), quiet());
  try {
    run_simulation(scene, tmp.file("run"), quiet());
    FAIL() << "expected an Error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("--resume"), std::string::npos) << e.what();
  }
  RunOptions force = quiet();
  force.force = true;
  EXPECT_EQ(run_simulation(scene, tmp.file("run"), force).final_step, 40u);
}

TEST(Simulation, ResumingAFinishedRunSaysSoAndSkipsACorruptSnapshot) {
  TempDir tmp("finished");
  const Scene scene = parse_scene_text(tidal_cloud_scene(), "hill.toml");
  run_simulation(scene, tmp.file("run"), quiet());
  const Snapshot reference = snap_at(tmp.file("run"), 40);
  const RunResult again = resume_simulation(tmp.file("run"), quiet());
  EXPECT_TRUE(again.already_finished);
  EXPECT_EQ(again.final_step, 40u);

  // A truncated newest snapshot (as a foreign copy tool might leave) is skipped: the run
  // continues from step 20 and reproduces step 40 exactly.
  const std::string last = (fs::path(tmp.file("run")) / snapshot_file_name(40)).string();
  const std::string bytes = read_text(last);
  std::ofstream(last, std::ios::binary | std::ios::trunc) << bytes.substr(0, bytes.size() / 3);
  std::ostringstream log;
  RunOptions o = quiet();
  o.log = &log;
  const RunResult redo = resume_simulation(tmp.file("run"), o);
  EXPECT_FALSE(redo.already_finished);
  EXPECT_EQ(redo.start_step, 20u);
  EXPECT_NE(log.str().find("skipping unreadable snapshot"), std::string::npos) << log.str();
  expect_identical(reference, snap_at(tmp.file("run"), 40));
}

TEST(Simulation, SceneLevelErrorsNameTheKey) {
  TempDir tmp("errors");
  // Tides need the heliocentric distance: an initial file without /cloud and no [cloud].
  const std::string ics = write_clump(tmp.file("clump.h5"));
  const std::string text = "initial = \"" + ics + "\"\n[run]\nt_end_s = 10.0\ndt_s = 1.0\n[tides]\nenabled = true\n";
  try {
    run_simulation(parse_scene_text(text, "t.toml"), tmp.file("t"), quiet());
    FAIL() << "expected a SceneError";
  } catch (const SceneError& e) {
    EXPECT_NE(std::string(e.what()).find("a_sun_au"), std::string::npos) << e.what();
  }
  // A misspelt key is named by the parser.
  try {
    parse_scene_text("[run]\nt_end_s = 1.0\ndt_s = 1.0\n[cloud]\n[gravity]\nthta = 0.5\n", "bad.toml");
    FAIL() << "expected a SceneError";
  } catch (const SceneError& e) {
    EXPECT_NE(std::string(e.what()).find("thta"), std::string::npos) << e.what();
  }
  // Overlapping initial spheres are refused when contacts are on.
  Snapshot overlapping;
  overlapping.particles.push_back(1, 1.0e12, 1000.0, Vec3(0, 0, 0), Vec3::Zero());
  overlapping.particles.push_back(2, 1.0e12, 1000.0, Vec3(1500, 0, 0), Vec3::Zero());
  write_snapshot(tmp.file("overlap.h5"), overlapping);
  try {
    run_simulation(parse_scene_text("initial = \"" + tmp.file("overlap.h5") +
                                        "\"\n[run]\nt_end_s = 10.0\ndt_s = 1.0\n[contacts]\nk_n = 1.0e9\n",
                                    "o.toml"),
                   tmp.file("o"), quiet());
    FAIL() << "expected an Error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("overlap.h5"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("overlap"), std::string::npos) << e.what();
    EXPECT_FALSE(fs::exists(tmp.file("o/scene.toml")));  // refused before writing anything
  }
}

// Two 1 km spheres meeting head-on at 4 m/s with k_n = 1e9: peak overlap
// v sqrt(mu / k_n) / r = 4 * 45.8 / 1000 = 18% of the radius (linear spring, eps_n = 1
// bound), reached ~10 steps into a ~21-step contact.
std::string write_head_on(const std::string& path) {
  Snapshot snap;
  const double r = 1000.0, m = 4.0 / 3.0 * units::pi * r * r * r * 1000.0;
  snap.particles.push_back(1, m, r, Vec3(-1005.0, 0, 0), Vec3(2.0, 0, 0));
  snap.particles.push_back(2, m, r, Vec3(1005.0, 0, 0), Vec3(-2.0, 0, 0));
  write_snapshot(path, snap);
  return path;
}

std::string head_on_scene(const std::string& initial, const std::string& extra) {
  return "initial = \"" + initial + "\"\n[run]\nt_end_s = 700.0\ndt_s = 7.0\ndiagnostics_every_steps = 1\n"
         "[contacts]\nk_n = 1.0e9\neps_n = 0.5\n" + extra;
}

TEST(Simulation, OverlapWarningsAreRateLimitedAndTheStopFractionEndsTheRun) {
  TempDir tmp("overlap");
  const std::string ics = write_head_on(tmp.file("pair.h5"));
  std::ostringstream log;
  RunOptions o = quiet();
  o.log = &log;
  run_simulation(parse_scene_text(head_on_scene(ics, "overlap_warn_fraction = 0.05\n"), "w.toml"), tmp.file("w"), o);
  // Several consecutive steps pass 5%, but within 1000 steps only the first is printed.
  const std::string text = log.str();
  std::size_t count = 0;
  for (std::size_t at = text.find("warning: step"); at != std::string::npos; at = text.find("warning: step", at + 1))
    ++count;
  EXPECT_EQ(count, 1u) << text;
  EXPECT_NE(text.find("between particles 1 and 2"), std::string::npos) << text;
  // The CSV saw the overlap too: its maximum lies between the warning level and the
  // elastic bound of 18%.
  std::istringstream in(read_text(tmp.file("w/diagnostics.csv")));
  std::string line;
  std::getline(in, line);
  double max_overlap = 0.0;
  while (std::getline(in, line)) max_overlap = std::max(max_overlap, parse_diagnostics_csv_row(line).max_overlap_fraction);
  EXPECT_GT(max_overlap, 0.05);
  EXPECT_LT(max_overlap, 0.184);

  // Past overlap_stop_fraction the solver throws; the rows up to there are on disk.
  try {
    run_simulation(parse_scene_text(head_on_scene(ics, "overlap_warn_fraction = 0.05\noverlap_stop_fraction = 0.08\n"),
                                    "s.toml"),
                   tmp.file("s"), quiet());
    FAIL() << "expected an Error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("overlap"), std::string::npos) << e.what();
  }
  EXPECT_GT(read_text(tmp.file("s/diagnostics.csv")).size(), diagnostics_csv_header().size() + 20);
}

TEST(Simulation, CheckForcesComparesWithTheDirectSum) {
  TempDir tmp("check");
  std::string text = tidal_cloud_scene();
  RunOptions o = quiet();
  o.check_forces = true;
  const RunResult tree = run_simulation(parse_scene_text(text, "tree.toml"), tmp.file("tree"), o);
  ASSERT_TRUE(tree.check_forces_median && tree.check_forces_p99);
  // Quadrupole tree at theta = 0.5: errors well below a percent but not zero.
  EXPECT_GT(*tree.check_forces_median, 0.0);
  EXPECT_LT(*tree.check_forces_median, 1e-2);
  EXPECT_GE(*tree.check_forces_p99, *tree.check_forces_median);
  // The direct method against the oracle: the same sum, so exactly zero.
  text.replace(text.find("theta = 0.5"), std::string("theta = 0.5").size(), "method = \"direct\"");
  const RunResult direct = run_simulation(parse_scene_text(text, "direct.toml"), tmp.file("direct"), o);
  ASSERT_TRUE(direct.check_forces_p99);
  EXPECT_EQ(*direct.check_forces_p99, 0.0);
}

TEST(Simulation, StepCountsFromTimes) {
  EXPECT_EQ(end_step_for(700.0, 7.0), 100u);
  EXPECT_EQ(end_step_for(0.1 * 3, 0.1), 3u);  // 0.30000000000000004 / 0.1: round-off tolerated
  EXPECT_EQ(end_step_for(701.0, 7.0), 101u);  // never stop short of t_end
  EXPECT_EQ(output_every_steps_for(350.0, 7.0), 50u);
  EXPECT_EQ(output_every_steps_for(1.0, 7.0), 1u);
}

}  // namespace
}  // namespace cairn
