// `cairn report RUN_DIR`: the report of one run folder. Its tables and figure CSVs must be
// byte for byte those of a suite folder that holds only that run (the same code path with
// n_runs = 1), and their counts those the run's own catalogue implies (counted here
// independently of stats/); the pictures are drawn when a Python can draw.
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <string>

#include <gtest/gtest.h>

#include "testing/csv_file.hpp"
#include "testing/run_binary.hpp"
#include "testing/temp_dir.hpp"
#include "testing/tiny_scene.hpp"

namespace fs = std::filesystem;
using cairn::testing::read_csv_file;
using cairn::testing::read_text;
using cairn::testing::run_cairn;

namespace {

using cairn::testing::kTwoFreeFallScene;

std::string q(const fs::path& p) { return "'" + p.string() + "'"; }

// Every regular file under dir, relative, with its content.
std::map<std::string, std::string> csv_files_under(const fs::path& dir) {
  std::map<std::string, std::string> out;
  for (const auto& e : fs::recursive_directory_iterator(dir))
    if (e.is_regular_file() && e.path().extension() == ".csv")
      out[fs::relative(e.path(), dir).string()] = read_text(e.path());
  return out;
}

bool system_python_can_draw() {
  const std::string script = std::string(CAIRN_SOURCE_DIR) + "/scripts/plot_figures.py";
  return std::system(("/usr/bin/python3 '" + script + "' --check >/dev/null 2>&1").c_str()) == 0;
}

}  // namespace

TEST(ReportRunE2E, OneRunFolderGivesTheSuiteTablesWithOneRunAndItsFigures) {
  const cairn::testing::TempDir tmp("report_run");
  const fs::path suite = tmp.path() / "suite";
  const fs::path run = suite / "runs" / "s1-r01";
  std::ofstream(tmp.path() / "scene.toml") << kTwoFreeFallScene;
  auto r = run_cairn("run " + q(tmp.path() / "scene.toml") + " --out " + q(run) + " --progress quiet");
  ASSERT_EQ(r.exit_code, 0) << r.err;

  // Not analysed yet: one line saying what to run.
  r = run_cairn("report " + q(run) + " --no-plots");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("cairn analyze"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(run / "report" / "report.md"));

  r = run_cairn("analyze " + q(run));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  // The run folder given with a trailing slash still names the run "s1-r01".
  r = run_cairn("report " + q(run.string() + "/") + " --no-gallery");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("report: one run;"), std::string::npos) << r.out;
  r = run_cairn("report " + q(suite) + " --no-plots --no-html");
  ASSERT_EQ(r.exit_code, 0) << r.err;

  // The same tables and figure data as the suite of that one run, byte for byte.
  const auto single = csv_files_under(run / "report");
  const auto pooled = csv_files_under(suite / "report");
  EXPECT_GE(single.size(), 25u);
  for (const auto& [name, text] : pooled) {
    ASSERT_TRUE(single.count(name)) << name << " is missing from the run's report";
    EXPECT_EQ(single.at(name), text) << name;
  }
  EXPECT_EQ(single.size(), pooled.size());

  // Counted from the run's own catalogue: planetesimals (>= 10 particles) and binaries
  // (not bouncing, both members planetesimals; distinct systems).
  const auto aggregates = read_csv_file(run / "catalogue" / "aggregates.csv");
  std::map<std::string, long> n_of;
  long n_p = 0;
  for (const auto& row : aggregates.rows) {
    const long n = std::stol(row[aggregates.col("n_particles")]);
    n_of[row[aggregates.col("aggregate_id")]] = n;
    n_p += n >= 10;
  }
  ASSERT_GT(n_p, 0) << "the scene no longer forms a planetesimal; the test needs one";
  const auto binaries = read_csv_file(run / "catalogue" / "binaries.csv");
  std::set<std::string> systems;
  for (const auto& row : binaries.rows) {
    auto big = [&](const std::string& id) { return !n_of.count(id) || n_of[id] >= 10; };
    if (row[binaries.col("bouncing")] == "0" && big(row[binaries.col("primary_id")]) &&
        big(row[binaries.col("secondary_id")]))
      systems.insert(row[binaries.col("system_id")]);
  }
  const auto t2 = read_csv_file(run / "report" / "tables" / "table2_planetesimals_per_cloud.csv");
  ASSERT_EQ(t2.rows.size(), 1u);
  EXPECT_EQ(t2.rows[0][t2.col("n_runs")], "1");
  EXPECT_EQ(std::stod(t2.rows[0][t2.col("N_p_mean")]), static_cast<double>(n_p));
  EXPECT_EQ(t2.rows[0][t2.col("N_p_3sigma_se")], "") << "one run has no standard error";
  const auto t3 = read_csv_file(run / "report" / "tables" / "table3_binaries_per_cloud.csv");
  ASSERT_EQ(t3.rows.size(), 1u);
  EXPECT_EQ(t3.rows[0][t3.col("n_runs")], "1");
  EXPECT_EQ(std::stod(t3.rows[0][t3.col("N_b_mean")]), static_cast<double>(systems.size()));
  const auto runs = read_csv_file(run / "report" / "tables" / "runs.csv");
  ASSERT_EQ(runs.rows.size(), 1u);
  EXPECT_EQ(runs.rows[0][runs.col("run")], "s1-r01");
  EXPECT_EQ(runs.rows[0][runs.col("n_planetesimals")], std::to_string(n_p));

  const std::string md = read_text(run / "report" / "report.md");
  EXPECT_EQ(md.rfind("# Cairn run report\n", 0), 0u) << md.substr(0, 300);
  EXPECT_NE(md.find("Run folder: `" + fs::weakly_canonical(run).string() + "`"), std::string::npos)
      << md.substr(0, 300);
  EXPECT_EQ(read_text(suite / "report" / "report.md").rfind("# Cairn suite report\n", 0), 0u);
  EXPECT_TRUE(fs::exists(run / "report" / "report.html"));

  // Its figures: one PNG per figure when a Python can draw (report.md says which drew them).
  if (system_python_can_draw()) {
    for (const char* png : {"fig_growth_largest.png", "fig_size_distribution.png", "fig_mf_hmf_per_f.png",
                            "fig_spin_vs_diameter.png", "fig_phi_contours.png"})
      EXPECT_TRUE(fs::exists(run / "report" / "figures" / png)) << png << "\n" << read_text(run / "report" / "plot_log.txt");
    EXPECT_NE(md.find("Pictures drawn by "), std::string::npos);
    EXPECT_NE(md.find("![Growth"), std::string::npos);
  } else {
    EXPECT_NE(md.find("**Pictures not drawn:**"), std::string::npos);
  }
}

TEST(ReportRunE2E, AFolderThatIsNeitherASuiteNorARunIsRefusedByName) {
  const cairn::testing::TempDir tmp("report_neither");
  fs::create_directories(tmp.path() / "empty");
  const auto r = run_cairn("report " + q(tmp.path() / "empty"));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find((tmp.path() / "empty").string()), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("neither a suite folder"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(tmp.path() / "empty" / "report"));
}
