// End to end: a reduced convergence ladder (2 N values with [cloud] scale_contacts_with_n,
// 2 seeds, short t_end) through `cairn suite`; the report's Convergence section must exist
// and its numbers must be those of the run folders' own files (recomputed here from
// catalogue/aggregates.csv and diagnostics.csv, independently of stats/).
#include <algorithm>
#include <cmath>
#include <fstream>
#include <map>
#include <string>

#include <gtest/gtest.h>

#include "testing/csv_file.hpp"
#include "testing/run_binary.hpp"
#include "testing/temp_dir.hpp"

namespace fs = std::filesystem;
using namespace cairn::testing;

namespace {

const char* kReducedLadder = R"(
name = "ladder-e2e"
seed_base = 3

[base.run]
t_end_s = 1.0e5
dt_s = "auto"
output_every_s = 5.0e4

[base.cloud]
n_particles = 100
mass_kg = 4.19e18
particle_density_kg_m3 = 1000.0
a_sun_au = 0.2
radius_over_rhill = 0.3
f_rotation = 0.8
scale_contacts_with_n = true

[base.gravity]
theta = 0.5

[base.contacts]
eps_n = 0.5
eps_t = 1.0
steps_per_collision = 10

[[group]]
suite = "N"
runs_per_point = 2

[[group.axis]]
keys = ["cloud.n_particles"]
label = "N"
values = [60, 120]
)";

constexpr double kCloudMass_kg = 4.19e18;

double max_of_column(const CsvFile& t, const std::string& column) {
  double m = -1.0;
  for (const auto& r : t.rows)
    if (!r[t.col(column)].empty()) m = std::max(m, std::stod(r[t.col(column)]));
  return m;
}

}  // namespace

TEST(LadderEndToEnd, ConvergenceSectionComesFromTheRuns) {
  TempDir dir("ladder_e2e");
  std::ofstream(dir.file("ladder.toml")) << kReducedLadder;
  const fs::path out = dir.path() / "suite";
  const CommandResult r = run_cairn("suite '" + dir.file("ladder.toml") + "' --out '" + out.string() +
                                    "' --jobs 2");
  ASSERT_EQ(r.exit_code, 0) << r.out << r.err;

  // The rule reached the runs: k_n = 1e11 (1e5/N)^(1/3) is what each run's scene derives,
  // so the step (tau ~ N^(-1/3) at fixed steps per collision) is 2^(1/3) longer at N = 60.
  std::map<std::string, double> dt_used;
  for (const std::string n : {"60", "120"}) {
    const CsvFile d = read_csv_file(out / "runs" / ("sN-N" + n + "-r01") / "diagnostics.csv");
    const auto& last = d.rows.back();
    dt_used[n] = std::stod(last[d.col("time_s")]) / std::stod(last[d.col("step")]);
  }
  EXPECT_NEAR(dt_used["60"] / dt_used["120"], std::cbrt(2.0), 1e-3);

  const std::string md = read_text(out / "report" / "report.md");
  EXPECT_NE(md.find("## Convergence"), std::string::npos);
  EXPECT_NE(md.find("### Suite N: n_particles ladder"), std::string::npos);
  EXPECT_NE(md.find("Resolution N = 60, 120; 2 runs (seeds) per point."), std::string::npos) << md;
  EXPECT_NE(md.find("not justified: fewer than 3 resolutions"), std::string::npos);

  const CsvFile conv = read_csv_file(out / "report" / "tables" / "convergence.csv");
  ASSERT_EQ(conv.rows.size(), 2u * 7u);  // 2 points x 7 outcomes
  for (const std::string n : {"60", "120"}) {
    // Recomputed from the run folders.
    double largest_sum = 0.0, overlap_sum = 0.0, wall_sum = 0.0;
    for (const std::string run : {"r01", "r02"}) {
      const fs::path rd = out / "runs" / ("sN-N" + n + "-" + run);
      const CsvFile agg = read_csv_file(rd / "catalogue" / "aggregates.csv");
      ASSERT_FALSE(agg.rows.empty());
      largest_sum += max_of_column(agg, "mass_kg") / kCloudMass_kg;
      const CsvFile diag = read_csv_file(rd / "diagnostics.csv");
      overlap_sum += max_of_column(diag, "running_max_overlap_fraction");
      wall_sum += max_of_column(diag, "wall_s");
    }
    std::map<std::string, std::vector<std::string>> row_of;
    for (const auto& row : conv.rows)
      if (row[conv.col("n_particles")] == n) row_of[row[conv.col("outcome")]] = row;
    ASSERT_EQ(row_of.size(), 7u) << n;
    const auto& largest = row_of["largest_mass_fraction"];
    EXPECT_EQ(largest[conv.col("n_runs")], "2");
    EXPECT_NEAR(std::stod(largest[conv.col("mean")]), largest_sum / 2.0, 1e-12 * largest_sum);
    const auto& overlap = row_of["peak_overlap_fraction"];
    EXPECT_NEAR(std::stod(overlap[conv.col("mean")]), overlap_sum / 2.0, 1e-12 * overlap_sum + 1e-300);
    EXPECT_GT(overlap_sum, 0.0);  // the clouds collided
    EXPECT_NEAR(std::stod(largest[conv.col("wall_s_mean")]), wall_sum / 2.0, 1e-9 * wall_sum);
    EXPECT_EQ(largest[conv.col("axis")], "n_particles");
  }
  const CsvFile ext = read_csv_file(out / "report" / "tables" / "convergence_extrapolation.csv");
  ASSERT_EQ(ext.rows.size(), 7u);
  for (const auto& row : ext.rows) {
    EXPECT_EQ(row[ext.col("justified")], "0");
    EXPECT_EQ(row[ext.col("value")], "");
  }
  EXPECT_TRUE(fs::exists(out / "report" / "figures" / "fig_convergence.csv"));
}
