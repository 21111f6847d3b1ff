// `write_report` on a hand-made suite folder of catalogue CSVs (no simulation):
// every table and figure file exists, parses, and holds the counts the
// catalogues imply (worked out by hand in the comments).
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include <unistd.h>

#include <gtest/gtest.h>

#include "core/error.hpp"
#include "stats/report.hpp"
#include "testing/csv_file.hpp"
#include "testing/temp_dir.hpp"

namespace fs = std::filesystem;
using cairn::stats::ReportOptions;
using cairn::stats::write_report;

namespace {

void put(const fs::path& p, const std::string& text) {
  fs::create_directories(p.parent_path());
  std::ofstream(p) << text;
}

using Table = cairn::testing::CsvFile;  // a plain reader, independent of stats/csv_table
Table read(const fs::path& p) { return cairn::testing::read_csv_file(p); }
double d(const std::string& s) { return std::stod(s); }

const char* scene_f04 = R"(
[run]
t_end_s = 1000.0
dt_s = 10.0
seed = %SEED%
[cloud]
n_particles = 1000
mass_kg = 1.0e18
f_rotation = 0.4
[contacts]
k_n = 1.0e11
eps_n = 0.5
eps_t = 1.0
)";

std::string with_seed(const char* text, int seed) {
  std::string s = text;
  s.replace(s.find("%SEED%"), 6, std::to_string(seed));
  return s;
}

const std::string agg_header =
    "aggregate_id,n_particles,mass_kg,diameter_km,period_h,rotation_mode,a_km,b_km,c_km,beta,gamma,Omega,"
    "phi_min_deg,shape_class\n";
const std::string sys_header = "system_id,multiplicity,primary_id,member_ids,primary_mass_fraction\n";
const std::string bin_header =
    "system_id,primary_id,secondary_id,m1_kg,m2_kg,a_km,e,i_deg,a_over_RHill,periapsis_km,bouncing,category\n";

// A run folder: its scene and the three catalogue tables (rows below the headers above).
void put_run(const fs::path& run, const std::string& scene, const std::string& aggregates,
             const std::string& systems, const std::string& binaries) {
  put(run / "scene.toml", scene);
  put(run / "catalogue" / "aggregates.csv", agg_header + aggregates);
  put(run / "catalogue" / "systems.csv", sys_header + systems);
  put(run / "catalogue" / "binaries.csv", bin_header + binaries);
}

class ReportOnHandMadeSuite : public ::testing::Test {
 protected:
  cairn::testing::TempDir tmp{"report_test"};  // CAIRN_KEEP_TEMP=1 keeps it
  const fs::path dir = tmp.path();
  void SetUp() override {
    // Run 1 (suite 1, f = 0.4): five aggregates, a triple (1, 2, 3), a single (4) and a
    // below-cut single (5); one true binary (1-2, a/R_H = 0.02) and a bouncing pair.
    const fs::path r1 = dir / "runs" / "s1-f0.4-r01";
    put_run(r1, with_seed(scene_f04, 1),
            "1,500,5e17,100,10,SAM,1,1,1,0.1,0.2,0.3,5,spherical\n"
            "2,60,6e16,40,20,SAM,1,1,1,0.05,0.3,0.2,,oblate\n"
            "3,20,2e16,25,8,SAM,1,1,1,,,,,\n"
            "4,12,1.2e16,20,12,LAM,1,1,1,,,,,\n"
            "5,5,5e15,15,,SAM,1,1,1,,,,,\n",
            "1,3,1,1;2;3,0.5\n2,1,4,4,0.012\n3,1,5,5,0.005\n",
            "1,1,2,5e17,6e16,300,0.1,10,0.02,270,0,observable\n"
            "9,4,5,1.2e16,5e15,50,0.9,100,0.5,5,1,satellite\n");
    put(r1 / "catalogue" / "growth.csv",
        "time_s,step,largest_mass_fraction,largest_mass_kg,n_planetesimals,n_aggregates\n0,0,0.001,1e15,0,1000\n"
        "1000,100,0.5,5e17,4,5\n");
    put(r1 / "diagnostics.csv",
        "time_s,step,wall_s,kinetic_J,spin_J,potential_J,total_J,momentum_x_kg_m_s,momentum_y_kg_m_s,"
        "momentum_z_kg_m_s,angular_momentum_x_kg_m2_s,angular_momentum_y_kg_m2_s,angular_momentum_z_kg_m2_s,"
        "n_contacts,max_overlap_fraction,running_max_overlap_fraction\n"
        "0,0,0,1,0,-2,-1.0,0,0,0,0,0,2,0,0.1,0.1\n"
        "1000,100,12,1,0,-2.001,-1.001,0,0,0,0,0,2.002,10,0.15,0.18\n");
    // Run 2 (same point): three aggregates, a pair (1, 2) and a single (3); binary a/R_H = 0.06.
    const fs::path r2 = dir / "runs" / "s1-f0.4-r02";
    put_run(r2, with_seed(scene_f04, 2),
            "1,300,3e17,80,9,SAM,1,1,1,0.1,0.1,0.2,3,spherical\n"
            "2,100,1e17,55,11,SAM,1,1,1,0.1,0.1,0.2,2,spherical\n"
            "3,10,1e16,20,30,SAM,1,1,1,,,,,\n",
            "1,2,1,1;2,0.3\n2,1,3,3,0.01\n", "1,1,2,3e17,1e17,900,0.3,170,0.06,630,0,observable\n");
    // Run 3 (suite 2, f = 0.4, eps 0.9, mu 0.5): one prolate single of 50 particles.
    const fs::path r3 = dir / "runs" / "s2-f0.4-eps0.9-mu0.5-r01";
    put_run(r3,
            "[run]\nt_end_s = 1000.0\nseed = 3\n[cloud]\nn_particles = 1000\nmass_kg = 1.0e18\nf_rotation = 0.4\n"
            "[contacts]\nk_n = 1.0e11\neps_n = 0.9\neps_t = 0.9\nmu_s = 0.5\nmu_r = 0.5\nmu_t = 0.5\n",
            "1,50,5e16,30,5,SAM,1,1,1,0.4,0.5,0.1,1,prolate\n", "1,1,1,1,0.05\n", "");
    // Run 4: never analysed.
    put(dir / "runs" / "s1-f0.4-r03" / "scene.toml", with_seed(scene_f04, 4));
  }

  ReportOptions options() const {
    ReportOptions o;
    o.paper_tables_directory = std::string(CAIRN_SOURCE_DIR) + "/data/paper";
    return o;
  }
};

}  // namespace

TEST_F(ReportOnHandMadeSuite, TablesHoldTheCountsTheCataloguesImply) {
  const auto summary = write_report(dir.string(), options());
  EXPECT_EQ(summary.n_runs, 4u);
  EXPECT_EQ(summary.n_analysed, 3u);
  const fs::path t = dir / "report" / "tables";

  // Table 2: planetesimals (>= 10 particles): run 1 -> 4, run 2 -> 3: mean 3.5; the paper's
  // ddof = 0: sd = 0.5, SE = 0.5/sqrt(2), 3 SE = 1.0607 (ddof = 1 below gives 1.5).
  // Suite 2: one run -> SE undefined (empty).
  const Table t2 = read(t / "table2_planetesimals_per_cloud.csv");
  ASSERT_EQ(t2.rows.size(), 2u);
  const auto s1 = t2.where("suite", "1");
  ASSERT_EQ(s1.size(), 1u);
  EXPECT_DOUBLE_EQ(d(s1[0][t2.col("f")]), 0.4);
  EXPECT_DOUBLE_EQ(d(s1[0][t2.col("N_p_mean")]), 3.5);
  EXPECT_NEAR(d(s1[0][t2.col("N_p_3sigma_se")]), 1.5 / std::sqrt(2.0), 1e-12);
  EXPECT_EQ(s1[0][t2.col("n_runs")], "2");
  const auto s2 = t2.where("suite", "2");
  ASSERT_EQ(s2.size(), 1u);
  EXPECT_DOUBLE_EQ(d(s2[0][t2.col("N_p_mean")]), 1.0);
  EXPECT_EQ(s2[0][t2.col("N_p_3sigma_se")], "");
  EXPECT_DOUBLE_EQ(d(s2[0][t2.col("eps")]), 0.9);
  EXPECT_DOUBLE_EQ(d(s2[0][t2.col("mu")]), 0.5);

  // Table 3: one non-bouncing binary in each suite-1 run (the bouncing 4-5 pair is not one).
  const Table t3 = read(t / "table3_binaries_per_cloud.csv");
  const auto b1 = t3.where("suite", "1");
  EXPECT_DOUBLE_EQ(d(b1[0][t3.col("N_b_mean")]), 1.0);
  EXPECT_DOUBLE_EQ(d(b1[0][t3.col("N_b_3sigma_se")]), 0.0);
  EXPECT_DOUBLE_EQ(d(t3.where("suite", "2")[0][t3.col("N_b_mean")]), 0.0);

  // Table 4: bodies >= 50 particles: spherical 3 (500, 300, 100), oblate 1 (60), prolate 1 (50).
  // Wilson z = 1, k = 3, n = 5: centre 3.5/6, half sqrt(5)/6 sqrt(0.24 + 0.05).
  const Table t4 = read(t / "table4_shape_frequency.csv");
  const auto sph = t4.where("shape", "spherical");
  ASSERT_EQ(sph.size(), 1u);
  EXPECT_DOUBLE_EQ(d(sph[0][t4.col("percent")]), 60.0);
  EXPECT_NEAR(d(sph[0][t4.col("percent_1sigma")]), 100.0 * std::sqrt(5.0) / 6.0 * std::sqrt(0.29), 1e-9);
  EXPECT_EQ(sph[0][t4.col("n_in_class")], "3");
  EXPECT_EQ(sph[0][t4.col("n_classified")], "5");
  EXPECT_DOUBLE_EQ(d(t4.where("shape", "oblate")[0][t4.col("percent")]), 20.0);
  EXPECT_DOUBLE_EQ(d(t4.where("shape", "prolate")[0][t4.col("percent")]), 20.0);
  EXPECT_DOUBLE_EQ(d(t4.where("shape", "flattened")[0][t4.col("percent")]), 0.0);

  // Table 5: binaries at a/R_H 0.02 (ultra-tight) and 0.06 (wide), each its run's most massive.
  const Table t5 = read(t / "table5_orbit_classes.csv");
  ASSERT_EQ(t5.rows.size(), 4u);
  EXPECT_DOUBLE_EQ(d(t5.where("class", "ultra-tight")[0][t5.col("f_total")]), 0.5);
  EXPECT_DOUBLE_EQ(d(t5.where("class", "wide")[0][t5.col("f_mm")]), 0.5);
  EXPECT_DOUBLE_EQ(d(t5.where("class", "tight")[0][t5.col("f_total")]), 0.0);
  EXPECT_EQ(t5.where("class", "ultra-wide")[0][t5.col("a_over_RHill_max")], "inf");

  // Per-run accuracy: |dE/E0| = 0.001, |dL|/|L0| = 0.001, max overlap 0.15, wall 12 s.
  const Table runs = read(t / "runs.csv");
  ASSERT_EQ(runs.rows.size(), 4u);
  const auto r1 = runs.where("run", "s1-f0.4-r01")[0];
  EXPECT_NEAR(d(r1[runs.col("relative_energy_error")]), 1e-3, 1e-12);
  EXPECT_NEAR(d(r1[runs.col("relative_angular_momentum_error")]), 1e-3, 1e-12);
  // The peak overlap is the running maximum of every step (0.18), not the rows' samples (0.15).
  EXPECT_DOUBLE_EQ(d(r1[runs.col("max_overlap_fraction")]), 0.18);
  EXPECT_DOUBLE_EQ(d(r1[runs.col("wall_s")]), 12.0);
  EXPECT_DOUBLE_EQ(d(r1[runs.col("dt_used_s")]), 10.0);  // t = 1000 s at step 100
  EXPECT_EQ(runs.where("run", "s1-f0.4-r03")[0][runs.col("analysed")], "0");
}

TEST_F(ReportOnHandMadeSuite, FiguresHoldTheCountsTheCataloguesImply) {
  write_report(dir.string(), options());
  const fs::path f = dir / "report" / "figures";
  for (const char* name :
       {"fig_growth_largest.csv", "fig_size_distribution.csv", "fig_mf_hmf_per_f.csv", "fig_mf_hmf_per_mass_cut.csv",
        "fig_accretion_vs_mass_ratio.csv", "fig_orbits_vs_a_over_rhill.csv", "fig_radius_ratio_cdf.csv",
        "fig_inclination_cdf.csv", "fig_period_vs_accretion_largest.csv", "fig_spin_vs_diameter.csv",
        "fig_spin_moving_average.csv", "fig_period_distribution.csv", "fig_shape_frequency_per_f.csv",
        "fig_shape_frequency_per_contact.csv", "fig_beta_gamma_by_shape.csv", "fig_phi_bodies.csv"})
    EXPECT_TRUE(fs::exists(f / name)) << name;

  EXPECT_EQ(read(f / "fig_growth_largest.csv").rows.size(), 2u);

  // Size distribution of the suite-1 point: D = 100, 40, 25, 20 and 80, 55, 20 -> N(>= 20) = 7, N(>= 100) = 1.
  const Table sd = read(f / "fig_size_distribution.csv");
  std::map<double, std::string> n_at;
  for (const auto& r : sd.where("suite", "1")) n_at[d(r[sd.col("diameter_km")])] = r[sd.col("n_at_least")];
  EXPECT_EQ(n_at[20.0], "7");
  EXPECT_EQ(n_at[100.0], "1");
  EXPECT_EQ(n_at.size(), 6u);

  // MF/HMF at the 10-particle cut for the suite-1 point: systems (0.5, triple), (0.3, pair),
  // (0.012, single), (0.01, single); aggregate 5 (5 particles) is cut.
  const Table mf = read(f / "fig_mf_hmf_per_f.csv");
  const auto rows = mf.where("suite", "1");
  ASSERT_EQ(rows.size(), 4u);
  std::map<double, std::vector<std::string>> at;
  for (const auto& r : rows) at[d(r[mf.col("primary_mass_fraction_min")])] = r;
  EXPECT_EQ(at[0.01][mf.col("n_systems")], "4");
  EXPECT_DOUBLE_EQ(d(at[0.01][mf.col("MF")]), 0.5);
  EXPECT_DOUBLE_EQ(d(at[0.01][mf.col("HMF")]), 0.25);
  EXPECT_DOUBLE_EQ(d(at[0.3][mf.col("MF")]), 1.0);
  EXPECT_DOUBLE_EQ(d(at[0.3][mf.col("HMF")]), 0.5);
  for (const auto& r : mf.rows) EXPECT_LE(d(r[mf.col("HMF")]), d(r[mf.col("MF")]));

  // Mass cuts pooled over all runs (no f = 0.8 / 1.0 here). Cut 100: (0.5, single: 500 only),
  // (0.3, pair: 300 and 100, inclusive) -> at 0.3 MF = 1/2, HMF = 0. Cut 300: two singles.
  const Table cut = read(f / "fig_mf_hmf_per_mass_cut.csv");
  std::map<std::string, std::map<double, std::vector<std::string>>> by_cut;
  for (const auto& r : cut.rows) by_cut[r[cut.col("mass_cut_particles")]][d(r[cut.col("primary_mass_fraction_min")])] = r;
  ASSERT_EQ(by_cut["100"].size(), 2u);
  EXPECT_DOUBLE_EQ(d(by_cut["100"][0.3][cut.col("MF")]), 0.5);
  EXPECT_DOUBLE_EQ(d(by_cut["100"][0.3][cut.col("HMF")]), 0.0);
  EXPECT_DOUBLE_EQ(d(by_cut["300"][0.3][cut.col("MF")]), 0.0);
  EXPECT_EQ(by_cut["300"][0.3][cut.col("n_systems")], "2");
  // Cut 10: systems 0.5, 0.3, 0.05, 0.012, 0.01 -> 5 distinct thresholds.
  EXPECT_EQ(by_cut["10"].size(), 5u);

  // Binaries: accretion efficiency of run 1's binary (5e17 + 6e16)/1e18 = 0.56.
  const Table acc = read(f / "fig_accretion_vs_mass_ratio.csv");
  ASSERT_EQ(acc.rows.size(), 2u);
  const auto a1 = acc.where("run", "s1-f0.4-r01")[0];
  EXPECT_NEAR(d(a1[acc.col("accretion_efficiency")]), 0.56, 1e-12);
  EXPECT_NEAR(d(a1[acc.col("m2_over_m1")]), 0.12, 1e-12);
  EXPECT_EQ(a1[acc.col("most_massive")], "1");
  EXPECT_EQ(read(f / "fig_orbits_vs_a_over_rhill.csv").rows.size(), 2u);
  const Table rr = read(f / "fig_radius_ratio_cdf.csv");
  ASSERT_EQ(rr.rows.size(), 2u);
  EXPECT_NEAR(d(rr.rows[0][rr.col("r2_over_r1")]), std::cbrt(0.12), 1e-12);
  EXPECT_DOUBLE_EQ(d(rr.rows[1][rr.col("cdf")]), 1.0);
  // Inclinations 10 and 170 deg; both binaries have a/R_H <= 0.1.
  const Table inc = read(f / "fig_inclination_cdf.csv");
  EXPECT_EQ(inc.where("sample", "all").size(), 2u);
  EXPECT_DOUBLE_EQ(d(inc.where("sample", "all")[0][inc.col("fraction_above")]), 0.5);

  // Spins: planetesimals with a period: 4 + 3 + 1 = 8.
  EXPECT_EQ(read(f / "fig_spin_vs_diameter.csv").rows.size(), 8u);
  const Table ma = read(f / "fig_spin_moving_average.csv");
  EXPECT_EQ(ma.rows.size(), 7u);  // distinct diameters 20, 25, 30, 40, 55, 80, 100
  // Period distribution (2-h bins below 30 h): members of multiple systems 10, 20, 8 (the
  // triple's third member) and 9, 11 h; singles 12, 5 h (30 h is out).
  const Table pd = read(f / "fig_period_distribution.csv");
  std::size_t members = 0, singles = 0;
  for (const auto& r : pd.rows) (r[pd.col("population")] == "binary_member" ? members : singles) += std::stoul(r[pd.col("n")]);
  EXPECT_EQ(members, 5u);
  EXPECT_EQ(singles, 2u);
  const Table largest = read(f / "fig_period_vs_accretion_largest.csv");
  EXPECT_EQ(largest.rows.size(), 3u);
  EXPECT_DOUBLE_EQ(d(largest.where("run", "s1-f0.4-r02")[0][largest.col("m1_over_Mcloud")]), 0.3);

  // Shapes per f: suite 1 f = 0.4 has 4 classified bodies (3 spherical, 1 oblate).
  const Table sf = read(f / "fig_shape_frequency_per_f.csv");
  for (const auto& r : sf.where("suite", "1"))
    if (r[sf.col("shape")] == "spherical") EXPECT_DOUBLE_EQ(d(r[sf.col("fraction")]), 0.75);
  EXPECT_EQ(read(f / "fig_beta_gamma_by_shape.csv").rows.size(), 5u);
  EXPECT_EQ(read(f / "fig_phi_bodies.csv").rows.size(), 5u);

  // report.md: every table, the published value beside ours, the missing-plot note.
  std::ifstream in(dir / "report" / "report.md");
  std::stringstream md;
  md << in.rdbuf();
  for (const char* s : {"Table 2", "Table 3", "Table 4", "Table 5", "31 ± 6", "Pictures not drawn", "wall"})
    EXPECT_NE(md.str().find(s), std::string::npos) << s;
}

TEST_F(ReportOnHandMadeSuite, PictureHookAndPhiGridsAreUsed) {
  ReportOptions o = options();
  o.write_phi_grids = [](const std::string& figures) {
    std::ofstream(fs::path(figures) / "phi_grid_omega_gamma_beta0.1.csv") << "Omega,gamma,phi_min_deg\n0,0,0\n";
  };
  o.make_pictures = [](const std::string& figures) {
    std::ofstream(fs::path(figures) / "fig_growth_largest.png") << "png";
    return std::string();
  };
  const auto summary = write_report(dir.string(), o);
  std::ifstream in(summary.report_path);
  std::stringstream md;
  md << in.rdbuf();
  EXPECT_NE(md.str().find("](figures/fig_growth_largest.png)"), std::string::npos);
  EXPECT_NE(md.str().find("phi_grid_omega_gamma_beta0.1.csv"), std::string::npos);
  EXPECT_EQ(md.str().find("Pictures not drawn"), std::string::npos);

  // A later report without pictures must not show the earlier picture.
  o.make_pictures = [](const std::string&) { return std::string("no python here"); };
  write_report(dir.string(), o);
  std::ifstream again(summary.report_path);
  std::stringstream md2;
  md2 << again.rdbuf();
  EXPECT_EQ(md2.str().find("](figures/fig_growth_largest.png)"), std::string::npos);
  EXPECT_NE(md2.str().find("no python here"), std::string::npos);
}

TEST_F(ReportOnHandMadeSuite, MissingColumnIsNamed) {
  put(dir / "runs" / "s1-f0.4-r02" / "catalogue" / "aggregates.csv", "aggregate_id,n_particles,diameter_km\n1,10,5\n");
  try {
    write_report(dir.string(), options());
    FAIL() << "expected an error";
  } catch (const cairn::FileError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("aggregates.csv"), std::string::npos) << what;
    EXPECT_NE(what.find("mass_kg"), std::string::npos) << what;
  }
}

TEST(Report, NoAnalysedRunIsAnError) {
  const cairn::testing::TempDir tmp("report_empty");
  const fs::path dir = tmp.path();
  fs::create_directories(dir / "runs" / "a");
  EXPECT_THROW(write_report(dir.string(), ReportOptions{}), cairn::Error);
}

TEST_F(ReportOnHandMadeSuite, SampleDdofIsAnOptionAndThePaperConventionIsPrinted) {
  ReportOptions o = options();
  o.standard_error_ddof = 1;
  write_report(dir.string(), o);
  const Table t2 = read(dir / "report" / "tables" / "table2_planetesimals_per_cloud.csv");
  EXPECT_NEAR(d(t2.where("suite", "1")[0][t2.col("N_p_3sigma_se")]), 1.5, 1e-12);  // s = sqrt(0.5), SE = 0.5
  std::ifstream in(dir / "report" / "report.md");
  std::stringstream md;
  md << in.rdbuf();
  EXPECT_NE(md.str().find("ddof = 1"), std::string::npos);
  write_report(dir.string(), options());
  std::ifstream in0(dir / "report" / "report.md");
  std::stringstream md0;
  md0 << in0.rdbuf();
  EXPECT_NE(md0.str().find("ddof = 0, the paper's convention"), std::string::npos);
  // The missing numbers and the errata notes are in report.md beside the paper's.
  for (const char* s : {"prograde fraction, observable binaries", "0.50 (1 of 2)", "0.96", "rotation modes of planetesimals",
                        "LAM 1", "mean rotation period (σ), suite 1", "12.9 (σ 8.8)", "sum of the six per-f means",
                        "4.07 per cloud", "Minimum friction angle per shape class", "not 1-sigma as captioned"})
    EXPECT_NE(md0.str().find(s), std::string::npos) << s;
}

// Runs that differ in a key the paper does not vary (gravity.theta) are never pooled:
// separate rows in tables 2-3 with the key as a column, and the key in runs.csv. Fig. 5's
// pool is suite 1 at f = 0.8 and 1.0 only (a suite-2 run at f = 0.8 stays out).
TEST(ReportPooling, ThetaCrossedSuiteGivesSeparateRowsAndFig5PoolsSuiteOne) {
  const cairn::testing::TempDir tmp("report_theta");
  const fs::path dir = tmp.path();
  auto scene = [](int seed, double theta) {
    return "[run]\nt_end_s = 1000.0\nseed = " + std::to_string(seed) +
           "\n[cloud]\nn_particles = 1000\nmass_kg = 1.0e18\nf_rotation = 0.8\n[contacts]\nk_n = 1.0e11\neps_n = 0.5\n"
           "[gravity]\ntheta = " + std::to_string(theta) + "\n";
  };
  const struct { const char* name; int seed; double theta; int n_planetesimals; } runs[] = {
      {"s1-eps0.5-theta0.3-r01", 1, 0.3, 2}, {"s1-eps0.5-theta0.7-r01", 2, 0.7, 4}, {"s1-eps0.5-theta0.7-r02", 3, 0.7, 6}};
  for (const auto& r : runs) {
    const fs::path rd = dir / "runs" / r.name;
    std::string aggs, systems;
    for (int k = 1; k <= r.n_planetesimals; ++k) {
      aggs += std::to_string(k) + ",20,2e16,20,10,SAM,1,1,1,,,,,\n";
      systems += std::to_string(k) + ",1," + std::to_string(k) + "," + std::to_string(k) + ",0.02\n";
    }
    put_run(rd, scene(r.seed, r.theta), aggs, systems, "");
  }
  // A suite-2 run at f = 0.8: not in Fig. 5's pool.
  const fs::path r2 = dir / "runs" / "s2-f0.8-r01";
  put_run(r2,
          "[run]\nt_end_s = 1000.0\nseed = 9\n[cloud]\nn_particles = 1000\nmass_kg = 1.0e18\nf_rotation = 0.8\n"
          "[contacts]\nk_n = 1.0e11\neps_n = 0.9\n[gravity]\ntheta = 0.7\n",
          "1,20,2e16,20,10,SAM,1,1,1,,,,,\n", "1,1,1,1,0.02\n", "");
  ReportOptions o;
  write_report(dir.string(), o);
  const Table t2 = read(dir / "report" / "tables" / "table2_planetesimals_per_cloud.csv");
  const auto s1 = t2.where("suite", "1");
  ASSERT_EQ(s1.size(), 2u);  // theta 0.3 and 0.7 apart, not one row of n_runs = 3
  std::map<std::string, std::vector<std::string>> by_theta;
  for (const auto& r : s1) by_theta[r[t2.col("gravity.theta")]] = r;
  ASSERT_EQ(by_theta.size(), 2u);
  const auto& lo = by_theta.begin()->second;
  const auto& hi = by_theta.rbegin()->second;
  EXPECT_NEAR(d(lo[t2.col("gravity.theta")]), 0.3, 1e-12);
  EXPECT_EQ(lo[t2.col("n_runs")], "1");
  EXPECT_DOUBLE_EQ(d(lo[t2.col("N_p_mean")]), 2.0);
  EXPECT_EQ(hi[t2.col("n_runs")], "2");
  EXPECT_DOUBLE_EQ(d(hi[t2.col("N_p_mean")]), 5.0);
  const Table t3 = read(dir / "report" / "tables" / "table3_binaries_per_cloud.csv");
  EXPECT_EQ(t3.where("suite", "1").size(), 2u);
  const Table rc = read(dir / "report" / "tables" / "runs.csv");
  EXPECT_NEAR(d(rc.where("run", "s1-eps0.5-theta0.3-r01")[0][rc.col("gravity.theta")]), 0.3, 1e-12);
  const Table cut = read(dir / "report" / "figures" / "fig_mf_hmf_per_mass_cut.csv");
  ASSERT_FALSE(cut.rows.empty());
  EXPECT_EQ(cut.rows[0][cut.col("pool")], "suite 1 at f = 0.8 and 1.0");
  EXPECT_EQ(cut.rows[0][cut.col("n_runs")], "3");
}

// The resolution table says when a run's gravity was multi-rate ([gravity] every_steps > 1),
// with the scheme (the default "spread" where the scene leaves it), beside the step; k = 1 says
// nothing more.
TEST(ReportResolution, MultiRateGravityIsNamedBesideTheStep) {
  const cairn::testing::TempDir tmp("report_multirate");
  const fs::path dir = tmp.path();
  const std::string base = "[run]\nt_end_s = 1000.0\ndt_s = 10.0\nseed = %SEED%\n[cloud]\nn_particles = 1000\n"
                           "mass_kg = 1.0e18\nf_rotation = 0.8\n[contacts]\nk_n = 1.0e11\neps_n = 0.5\n[gravity]\n";
  const struct { const char* name; int seed; const char* gravity; } runs[] = {
      {"s1-k-r01", 1, "every_steps = 1\n"},
      {"s1-k-r02", 2, "every_steps = 5\nmultirate = \"impulse\"\n"},
      {"s1-k-r03", 3, "every_steps = 2\n"}};
  for (const auto& r : runs)
    put_run(dir / "runs" / r.name, with_seed((base + r.gravity).c_str(), r.seed), "1,20,2e16,20,10,SAM,1,1,1,,,,,\n",
            "1,1,1,1,0.02\n", "");
  write_report(dir.string(), ReportOptions{});
  std::ifstream in(dir / "report" / "report.md");
  std::stringstream text;
  text << in.rdbuf();
  const std::string md = text.str();
  const auto section = md.find("## Resolution behind every number");
  ASSERT_NE(section, std::string::npos);
  const std::string table = md.substr(section, md.find("\n\n", md.find("|", section)) - section);
  EXPECT_NE(table.find("| 10, gravity every 5 steps (multirate \"impulse\") |"), std::string::npos) << table;
  EXPECT_NE(table.find("| 10, gravity every 2 steps (multirate \"spread\") |"), std::string::npos) << table;
  EXPECT_NE(table.find("| 10 |"), std::string::npos) << table;  // k = 1
}
