// End to end: a tiny suite through `cairn suite` (run -> analyze -> report), then
// every table and figure file must exist, parse, and hold the counts that the
// runs' own catalogues imply (counted here independently of stats/).
#include <algorithm>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <sys/wait.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include "testing/csv_file.hpp"
#include "testing/endless_suite.hpp"
#include "testing/run_binary.hpp"
#include "testing/temp_dir.hpp"
#include "testing/text_file.hpp"
#include "testing/tiny_scene.hpp"

namespace fs = std::filesystem;

namespace {

using namespace cairn::testing;
using Table = CsvFile;

Table read(const fs::path& p) { return cairn::testing::read_csv_file(p); }

// A per-cloud table (2 and 3) has one row per suite, and each holds in `column` the mean of
// the per-run count: suite 1 holds s1-r01 and s1-r02, suite 2 only s2-r01.
void expect_per_cloud_means(const Table& t, const std::string& column, std::map<std::string, double>& per_run) {
  ASSERT_EQ(t.rows.size(), 2u);
  for (const auto& r : t.rows) {
    const bool s1 = r[t.col("suite")] == "1";
    const double expected = s1 ? (per_run["s1-r01"] + per_run["s1-r02"]) / 2.0 : per_run["s2-r01"];
    EXPECT_NEAR(std::stod(r[t.col(column)]), expected, 1e-12);
  }
}

// The two-free-fall cloud in three runs: two of it, one with faster rotation and friction.
const std::string tiny_suite = R"(
name = "tiny-e2e"
seed_base = 7

)" + suite_base(kTwoFreeFallScene) + R"(
[[group]]
suite = "1"
runs_per_point = 2

[[group]]
suite = "2"
set = { cloud = { f_rotation = 1.0 }, contacts = { eps_n = 0.9, eps_t = 0.9, mu_s = 0.5, mu_r = 0.5, mu_t = 0.5 } }
)";

}  // namespace

TEST(SuiteEndToEnd, TinySuiteGivesEveryTableAndFigure) {
  const TempDir tmp("suite_e2e");
  const fs::path& dir = tmp.path();
  cairn::testing::write_text(dir / "tiny.toml", tiny_suite);
  const fs::path out = dir / "suite";
  const std::vector<std::string> cmd = {"suite", (dir / "tiny.toml").string(), "--out", out.string(), "--jobs", "2"};
  ASSERT_EQ(wait_exit_code(spawn_cairn(cmd, dir / "suite.log")), 0) << read_text(dir / "suite.log");
  const std::string log = read_text(dir / "suite.log");
  EXPECT_NE(log.find("[3/3]"), std::string::npos) << log;  // progress lines

  // Layout: suite.toml and one folder per run with its scene and catalogue.
  EXPECT_TRUE(fs::exists(out / "suite.toml"));
  const std::vector<std::string> names = {"s1-r01", "s1-r02", "s2-r01"};
  for (const auto& n : names) {
    EXPECT_TRUE(fs::exists(out / "runs" / n / "scene.toml")) << n;
    EXPECT_TRUE(fs::exists(out / "runs" / n / "catalogue" / "aggregates.csv")) << n;
  }

  // Counts implied by the catalogues.
  std::map<std::string, double> planetesimals, binaries;  // per run
  std::size_t n_shapes = 0, n_binaries_total = 0, n_with_period = 0, n_with_aggregates = 0;
  for (const auto& n : names) {
    const fs::path cat = out / "runs" / n / "catalogue";
    const Table a = read(cat / "aggregates.csv");
    if (!a.rows.empty()) ++n_with_aggregates;  // the figure has a row per run with a largest body
    std::map<std::string, long> n_of;
    for (const auto& r : a.rows) {
      const long np = std::stol(r[a.col("n_particles")]);
      n_of[r[a.col("aggregate_id")]] = np;
      if (np >= 10) {
        planetesimals[n] += 1;
        if (!r[a.col("period_h")].empty() && std::stod(r[a.col("period_h")]) > 0) ++n_with_period;
      }
      if (np >= 50 && !r[a.col("shape_class")].empty()) ++n_shapes;
    }
    const Table b = read(cat / "binaries.csv");
    std::set<std::string> systems;
    for (const auto& r : b.rows) {
      if (r[b.col("bouncing")] != "0") continue;
      auto big = [&](const std::string& id) { return !n_of.count(id) || n_of[id] >= 10; };
      if (!big(r[b.col("primary_id")]) || !big(r[b.col("secondary_id")])) continue;
      systems.insert(r[b.col("system_id")]);
      ++n_binaries_total;
    }
    binaries[n] = static_cast<double>(systems.size());
  }

  const fs::path rep = out / "report";
  const Table t2 = read(rep / "tables" / "table2_planetesimals_per_cloud.csv");
  expect_per_cloud_means(t2, "N_p_mean", planetesimals);
  for (const auto& r : t2.rows) {
    const bool s1 = r[t2.col("suite")] == "1";
    EXPECT_EQ(r[t2.col("n_runs")], s1 ? "2" : "1");
    if (s1) {
      const double diff = planetesimals["s1-r01"] - planetesimals["s1-r02"];
      // two values, the paper's ddof = 0: sd = |diff|/2, SE = sd/sqrt(2), times 3
      EXPECT_NEAR(std::stod(r[t2.col("N_p_3sigma_se")]), 1.5 * std::abs(diff) / std::sqrt(2.0), 1e-9);
    } else {
      EXPECT_EQ(r[t2.col("N_p_3sigma_se")], "");
    }
  }
  const Table t3 = read(rep / "tables" / "table3_binaries_per_cloud.csv");
  expect_per_cloud_means(t3, "N_b_mean", binaries);
  const Table t4 = read(rep / "tables" / "table4_shape_frequency.csv");
  ASSERT_GE(t4.rows.size(), 6u);
  for (const auto& r : t4.rows) EXPECT_EQ(r[t4.col("n_classified")], std::to_string(n_shapes));
  const Table t5 = read(rep / "tables" / "table5_orbit_classes.csv");
  ASSERT_EQ(t5.rows.size(), 4u);
  std::size_t total = 0;
  for (const auto& r : t5.rows) total += std::stoul(r[t5.col("n_total")]);
  EXPECT_EQ(total, n_binaries_total);
  const Table runs = read(rep / "tables" / "runs.csv");
  ASSERT_EQ(runs.rows.size(), 3u);
  for (const auto& r : runs.rows) {
    EXPECT_EQ(r[runs.col("analysed")], "1");
    EXPECT_FALSE(r[runs.col("wall_s")].empty());
    EXPECT_FALSE(r[runs.col("relative_energy_error")].empty());
  }

  for (const char* f :
       {"fig_growth_largest.csv", "fig_size_distribution.csv", "fig_mf_hmf_per_f.csv", "fig_mf_hmf_per_mass_cut.csv",
        "fig_accretion_vs_mass_ratio.csv", "fig_orbits_vs_a_over_rhill.csv", "fig_radius_ratio_cdf.csv",
        "fig_inclination_cdf.csv", "fig_period_vs_accretion_largest.csv", "fig_spin_vs_diameter.csv",
        "fig_spin_moving_average.csv", "fig_period_distribution.csv", "fig_shape_frequency_per_f.csv",
        "fig_shape_frequency_per_contact.csv", "fig_beta_gamma_by_shape.csv", "fig_phi_bodies.csv",
        "phi_grid_omega_gamma_beta0.1.csv", "phi_grid_omega_beta_gamma0.5.csv"})
    read(rep / "figures" / f);
  EXPECT_EQ(read(rep / "figures" / "fig_accretion_vs_mass_ratio.csv").rows.size(), n_binaries_total);
  EXPECT_EQ(read(rep / "figures" / "fig_spin_vs_diameter.csv").rows.size(), n_with_period);
  EXPECT_EQ(read(rep / "figures" / "fig_period_vs_accretion_largest.csv").rows.size(), n_with_aggregates);
  EXPECT_GE(n_with_aggregates, 1u);  // the tiny suite still grows something
  EXPECT_FALSE(read(rep / "figures" / "fig_growth_largest.csv").rows.empty());

  expect_contains(read_text(rep / "report.md"), {"Table 2", "Table 3", "Table 4", "Table 5", "accuracy against cost"});

  // Resumable: the same command again skips every run.
  ASSERT_EQ(wait_exit_code(spawn_cairn(cmd, dir / "again.log")), 0) << read_text(dir / "again.log");
  const std::string again = read_text(dir / "again.log");
  EXPECT_EQ(count_of(again, "already analysed, skipped"), 3u) << again;
}

TEST(SuiteEndToEnd, SigtermAndSigintReachBothRunsAndLeaveNoOrphan) {
  const TempDir tmp("signal");
  const EndlessSuitePaths suite(tmp.path());
  int status = 0;
  signal_endless_suite(suite, SIGTERM, status);
  ASSERT_FALSE(::testing::Test::HasFatalFailure());
  const fs::path &out = suite.out, &a = suite.a, &b = suite.b;
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 128 + SIGTERM) << read_text(tmp.path() / "suite.log");
  // Once `cairn suite` has exited, no child of it is left, and each child got the signal:
  // it wrote a final snapshot (a second file) before exiting.
  const auto left = processes_naming(out.string());
  EXPECT_TRUE(left.empty()) << left.front();
  EXPECT_EQ(count_snapshots(a), 2u);
  EXPECT_EQ(count_snapshots(b), 2u);
  const std::string log = read_text(tmp.path() / "suite.log");
  EXPECT_EQ(count_of(log, "stopped by signal 15"), 2u) << log;
  EXPECT_FALSE(fs::exists(a / "failed.txt"));  // stopped, not failed
  // --status: both are part way, neither finished; --check says so and fails.
  const auto st = cairn::testing::run_cairn("suite '" + out.string() + "' --status --check");
  EXPECT_EQ(st.exit_code, 1);
  EXPECT_NE(st.out.find("s1-r01  running at t = "), std::string::npos) << st.out;
  EXPECT_NE(st.out.find("2 runs: 0 finished, 2 running, 0 failed, 0 not started"), std::string::npos) << st.out;
  EXPECT_NE(st.err.find("2 of 2 runs"), std::string::npos) << st.err;

  // The same command resumes both; SIGINT (Ctrl-C) this time.
  const pid_t again = spawn_cairn(suite.args(), tmp.path() / "again.log");
  ASSERT_GT(again, 0);
  // `cairn run` prints "resuming" once its handlers are installed.
  wait_until([&] { return count_of(read_text(a / "run.log"), "resuming") > 0 && count_of(read_text(b / "run.log"), "resuming") > 0; },
             60.0);
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  ::kill(again, SIGINT);
  ASSERT_EQ(::waitpid(again, &status, 0), again);
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 128 + SIGINT) << read_text(tmp.path() / "again.log");
  const auto left_again = processes_naming(out.string());
  EXPECT_TRUE(left_again.empty()) << left_again.front();
  EXPECT_EQ(count_snapshots(a), 3u) << read_text(a / "run.log");
  EXPECT_EQ(count_snapshots(b), 3u) << read_text(b / "run.log");
}

TEST(SuiteEndToEnd, DryRunAndEmitSlurmWriteNoRunFolder) {
  const TempDir tmp("dry");
  cairn::testing::write_text(tmp.path() / "tiny.toml", tiny_suite);
  const fs::path out = tmp.path() / "suite";
  const auto dry = cairn::testing::run_cairn("suite '" + (tmp.path() / "tiny.toml").string() + "' --out '" + out.string() +
                                             "' --dry-run");
  ASSERT_EQ(dry.exit_code, 0) << dry.err;
  for (const char* name : {"s1-r01  seed 7", "s1-r02  seed 8", "s2-r01  seed 9", "3 runs, nothing written"})
    EXPECT_NE(dry.out.find(name), std::string::npos) << name << "\n" << dry.out;
  EXPECT_NE(dry.out.find("cloud.f_rotation = 1.0"), std::string::npos) << dry.out;  // the group's settings
  EXPECT_FALSE(fs::exists(out));

  const auto emit = cairn::testing::run_cairn("suite '" + (tmp.path() / "tiny.toml").string() + "' --out '" +
                                              out.string() + "' --emit-slurm --time 2-00:00:00 --dry-run");
  ASSERT_EQ(emit.exit_code, 0) << emit.err;
  EXPECT_NE(emit.out.find("run_array.sh"), std::string::npos) << emit.out;
  EXPECT_FALSE(fs::exists(out));

  const auto real = cairn::testing::run_cairn("suite '" + (tmp.path() / "tiny.toml").string() + "' --out '" +
                                              out.string() + "' --emit-slurm --time 2-00:00:00 --sbatch-line gres=gpu:1");
  ASSERT_EQ(real.exit_code, 0) << real.err;
  EXPECT_FALSE(fs::exists(out / "runs"));
  EXPECT_TRUE(fs::exists(out / "slurm" / "run_array.sh"));
  EXPECT_NE(read_text(out / "slurm" / "run_array.sh").find("#SBATCH --time=2-00:00:00\n"), std::string::npos);
  const auto st = cairn::testing::run_cairn("suite '" + out.string() + "' --status");
  EXPECT_EQ(st.exit_code, 0) << st.err;
  EXPECT_NE(st.out.find("3 runs: 0 finished, 0 running, 0 failed, 3 not started"), std::string::npos) << st.out;

  // --only, repeated, before the suite file: just those runs.
  const auto only = cairn::testing::run_cairn("suite --only s2-r01 --only s1-r02 '" + (tmp.path() / "tiny.toml").string() +
                                              "' --out '" + out.string() + "' --dry-run");
  ASSERT_EQ(only.exit_code, 0) << only.err;
  EXPECT_NE(only.out.find("2 runs, nothing written"), std::string::npos) << only.out;
  EXPECT_EQ(only.out.find("s1-r01"), std::string::npos) << only.out;

  // Bad input: one line naming the fault.
  const auto bad = cairn::testing::run_cairn("suite '" + (tmp.path() / "tiny.toml").string() + "' --out '" +
                                             out.string() + "' --only s9-r01 --dry-run");
  EXPECT_EQ(bad.exit_code, 1);
  EXPECT_NE(bad.err.find("s9-r01"), std::string::npos) << bad.err;
  const auto no_folder = cairn::testing::run_cairn("suite '" + (tmp.path() / "nowhere").string() + "' --status");
  EXPECT_EQ(no_folder.exit_code, 1);
  EXPECT_NE(no_folder.err.find("runs.txt"), std::string::npos) << no_folder.err;
}
