// The report's Convergence section on a hand-made suite folder: the point means and seed
// scatter, the wall time from diagnostics.csv, the weighted 1/N extrapolation against the
// closed-form least-squares line, and the plain "not justified" statements.
#include <cmath>
#include <fstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "stats/report.hpp"
#include "testing/csv_file.hpp"
#include "testing/temp_dir.hpp"

namespace fs = std::filesystem;
using cairn::testing::CsvFile;
using cairn::testing::read_csv_file;

namespace {

constexpr double kMass = 4.19e18;

void put(const fs::path& p, const std::string& text) {
  fs::create_directories(p.parent_path());
  std::ofstream(p) << text;
}

std::string number(double v) {
  char b[64];
  std::snprintf(b, sizeof b, "%.17g", v);
  return b;
}

// One run folder whose only body holds `fraction` of the cloud, with wall time wall_s.
void make_run(const fs::path& suite, const std::string& name, long long n, int seed, double fraction,
              double wall_s, double overlap) {
  const fs::path r = suite / "runs" / name;
  put(r / "scene.toml", "[run]\nt_end_s = 100.0\ndt_s = 1.0\nseed = " + std::to_string(seed) +
                            "\n[cloud]\nn_particles = " + std::to_string(n) + "\nmass_kg = 4.19e18\nf_rotation = 0.8\n"
                            "[contacts]\nk_n = 1e11\n");
  put(r / "catalogue" / "aggregates.csv",
      "aggregate_id,n_particles,mass_kg,diameter_km,period_h,shape_class\n1,50," + number(fraction * kMass) +
          ",100,5,\n");
  put(r / "catalogue" / "systems.csv",
      "system_id,multiplicity,primary_id,member_ids,primary_mass_fraction\n1,1,1,1," + number(fraction) + "\n");
  put(r / "catalogue" / "binaries.csv",
      "system_id,primary_id,secondary_id,m1_kg,m2_kg,a_km,e,i_deg,a_over_RHill,periapsis_km,bouncing,category\n");
  put(r / "diagnostics.csv", "step,time_s,wall_s,max_overlap_fraction\n0,0,0,0\n100,100," + number(wall_s) + "," +
                                 number(overlap) + "\n");
}

}  // namespace

TEST(ReportConvergence, MeansScatterWallTimeAndTheExtrapolation) {
  cairn::testing::TempDir tmp("report_convergence");
  const fs::path suite = tmp.path();
  // Ladder "N": y = a + b / N exactly at the point means, seeds at y +- delta.
  const double a = 0.3, b = 200.0, delta = 0.01;
  const std::vector<long long> ns = {1000, 2000, 4000};
  for (long long n : ns) {
    const double y = a + b / static_cast<double>(n);
    make_run(suite, "sN-N" + std::to_string(n) + "-r01", n, 1, y - delta, 10.0 * n / 1000.0, 0.1);
    make_run(suite, "sN-N" + std::to_string(n) + "-r02", n, 2, y + delta, 30.0 * n / 1000.0, 0.3);
  }
  // Ladder "M": non-monotone in 1/N.
  const double ys[] = {0.5, 0.2, 0.4};
  for (std::size_t k = 0; k < ns.size(); ++k) {
    make_run(suite, "sM-N" + std::to_string(ns[k]) + "-r01", ns[k], 1, ys[k] - 0.001, 1.0, 0.1);
    make_run(suite, "sM-N" + std::to_string(ns[k]) + "-r02", ns[k], 2, ys[k] + 0.001, 1.0, 0.1);
  }
  // Suite "1": one point, no ladder.
  make_run(suite, "s1-r01", 1000, 1, 0.2, 1.0, 0.1);

  cairn::stats::write_report(suite.string(), cairn::stats::ReportOptions{});
  const fs::path rep = suite / "report";
  const CsvFile conv = read_csv_file(rep / "tables" / "convergence.csv");
  ASSERT_EQ(conv.rows.size(), 2u * 3u * 7u);  // suites N and M, 3 points, 7 outcomes; not suite 1
  for (const auto& row : conv.where("outcome", "largest_mass_fraction")) {
    if (row[conv.col("suite")] != "N") continue;
    const double n = std::stod(row[conv.col("n_particles")]);
    EXPECT_NEAR(std::stod(row[conv.col("mean")]), a + b / n, 1e-12);
    EXPECT_NEAR(std::stod(row[conv.col("sd")]), delta * std::sqrt(2.0), 1e-12);  // ddof = 1
    EXPECT_NEAR(std::stod(row[conv.col("se")]), delta, 1e-12);
    EXPECT_NEAR(std::stod(row[conv.col("wall_s_mean")]), 20.0 * n / 1000.0, 1e-9);
    EXPECT_NEAR(std::stod(row[conv.col("wall_s_total")]), 40.0 * n / 1000.0, 1e-9);
    EXPECT_EQ(row[conv.col("n_runs")], "2");
    // Distance of the row from the N = 1e5 estimate: b (1/N - 1e-5).
    EXPECT_NEAR(std::stod(row[conv.col("minus_extrapolated")]), b * (1.0 / n - 1e-5), 1e-9);
  }
  for (const auto& row : conv.where("outcome", "peak_overlap_fraction"))
    EXPECT_NEAR(std::stod(row[conv.col("mean")]), row[conv.col("suite")] == "N" ? 0.2 : 0.1, 1e-12);

  const CsvFile ext = read_csv_file(rep / "tables" / "convergence_extrapolation.csv");
  bool saw_n = false, saw_m = false;
  for (const auto& row : ext.rows) {
    if (row[ext.col("outcome")] != "largest_mass_fraction") continue;
    if (row[ext.col("suite")] == "N") {
      saw_n = true;
      EXPECT_EQ(row[ext.col("justified")], "1");
      EXPECT_NEAR(std::stod(row[ext.col("value")]), a + b * 1e-5, 1e-10);
      EXPECT_NEAR(std::stod(row[ext.col("slope_per_inverse_n")]), b, 1e-6);
      // Equal weights (SE = delta at every point): var(y0) = delta^2 (1/n + (x0 - xbar)^2 / Sxx).
      double xbar = 0.0, sxx = 0.0;
      for (long long n : ns) xbar += 1.0 / static_cast<double>(n) / 3.0;
      for (long long n : ns) sxx += std::pow(1.0 / static_cast<double>(n) - xbar, 2);
      const double expected = delta * std::sqrt(1.0 / 3.0 + std::pow(1e-5 - xbar, 2) / sxx);
      EXPECT_NEAR(std::stod(row[ext.col("uncertainty")]), expected, 1e-9 * expected);
      EXPECT_NEAR(std::stod(row[ext.col("chi2_per_dof")]), 0.0, 1e-9);
    } else if (row[ext.col("suite")] == "M") {
      saw_m = true;
      EXPECT_EQ(row[ext.col("justified")], "0");
      EXPECT_EQ(row[ext.col("value")], "");
      EXPECT_EQ(row[ext.col("reason")], "not justified: not monotone in 1/N");
    }
  }
  EXPECT_TRUE(saw_n && saw_m);
  // A count that is the same at every N (one body above 10 m_ref) is not monotone either.
  for (const auto& row : ext.where("outcome", "n_above_10_reference_particles"))
    EXPECT_EQ(row[ext.col("justified")], "0");

  const std::string md = cairn::testing::read_text(rep / "report.md");
  EXPECT_NE(md.find("## Convergence"), std::string::npos);
  EXPECT_NE(md.find("### Suite N: n_particles ladder"), std::string::npos);
  EXPECT_NE(md.find("Resolution N = 1000, 2000, 4000; 2 runs (seeds) per point."), std::string::npos);
  EXPECT_EQ(md.find("### Suite 1:"), std::string::npos);
}

TEST(ReportConvergence, ScatterLargerThanTheTrendIsNotExtrapolated) {
  cairn::testing::TempDir tmp("report_convergence_scatter");
  const fs::path suite = tmp.path();
  const std::vector<long long> ns = {1000, 2000, 4000};
  for (std::size_t k = 0; k < ns.size(); ++k) {  // trend 0.02, seed sd 0.14
    const double y = 0.30 + 0.01 * static_cast<double>(k);
    make_run(suite, "sN-N" + std::to_string(ns[k]) + "-r01", ns[k], 1, y - 0.1, 1.0, 0.1);
    make_run(suite, "sN-N" + std::to_string(ns[k]) + "-r02", ns[k], 2, y + 0.1, 1.0, 0.1);
  }
  cairn::stats::write_report(suite.string(), cairn::stats::ReportOptions{});
  const CsvFile ext = read_csv_file(suite / "report" / "tables" / "convergence_extrapolation.csv");
  const auto rows = ext.where("outcome", "largest_mass_fraction");
  ASSERT_EQ(rows.size(), 1u);
  EXPECT_EQ(rows[0][ext.col("justified")], "0");
  EXPECT_NE(rows[0][ext.col("reason")].find("exceeds the change over the ladder"), std::string::npos);
}

// Monotone in 1/N with a small seed scatter, but bent far off any line in 1/N: the
// chi² test rejects the fit (Q(chi², 2) << 0.01), and the rejected fit's chi²/dof is kept.
TEST(ReportConvergence, PointsOffTheLineInOneOverNAreNotExtrapolated) {
  cairn::testing::TempDir tmp("report_convergence_bent");
  const fs::path suite = tmp.path();
  const std::vector<long long> ns = {500, 1000, 2000, 4000};
  const double ys[] = {0.50, 0.30, 0.29, 0.28};  // a step between the first two points only
  for (std::size_t k = 0; k < ns.size(); ++k) {
    make_run(suite, "sN-N" + std::to_string(ns[k]) + "-r01", ns[k], 1, ys[k] - 0.001, 1.0, 0.1);
    make_run(suite, "sN-N" + std::to_string(ns[k]) + "-r02", ns[k], 2, ys[k] + 0.001, 1.0, 0.1);
  }
  cairn::stats::write_report(suite.string(), cairn::stats::ReportOptions{});
  const CsvFile ext = read_csv_file(suite / "report" / "tables" / "convergence_extrapolation.csv");
  const auto rows = ext.where("outcome", "largest_mass_fraction");
  ASSERT_EQ(rows.size(), 1u);
  EXPECT_EQ(rows[0][ext.col("justified")], "0");
  EXPECT_EQ(rows[0][ext.col("value")], "");
  EXPECT_NE(rows[0][ext.col("reason")].find("not on a line in 1/N"), std::string::npos) << rows[0][ext.col("reason")];
  EXPECT_GT(std::stod(rows[0][ext.col("chi2_per_dof")]), 10.0);
}
