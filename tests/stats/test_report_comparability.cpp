// Issue 21 items 3-4: the report quotes the suite file's `caveat` above the tables, and table 5
// says beside each a/R_Hill class whether these runs can hold a binary of that class at all
// (two members of >= 10 particles touching as solid spheres: a closed form checked here by hand).
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include <gtest/gtest.h>

#include "core/units.hpp"
#include "stats/report.hpp"
#include "stats/report_sections.hpp"
#include "stats/suite.hpp"
#include "testing/temp_dir.hpp"

namespace fs = std::filesystem;
using namespace cairn::stats;
using namespace cairn::stats::report_detail;

namespace {

void put(const fs::path& p, const std::string& text) {
  fs::create_directories(p.parent_path());
  std::ofstream(p) << text;
}

std::string read_text(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

const std::string demo_path = std::string(CAIRN_SOURCE_DIR) + "/data/suites/demo.toml";

// The table-5 row of `cls` in report.md.
std::string table5_row(const std::string& md, const std::string& cls) {
  const auto t5 = md.find("## Table 5");
  const auto at = md.find("\n| " + cls + " |", t5);
  if (t5 == std::string::npos || at == std::string::npos) return "";
  return md.substr(at + 1, md.find('\n', at + 1) - at - 1);
}

// A suite folder with the demo suite file and one analysed run of the demo's first grid point
// (its scene as the suite expands it: N = 1000, 0.2 AU), holding one binary at a/R_H = 0.08.
class DemoSuiteFolder : public ::testing::Test {
 protected:
  cairn::testing::TempDir tmp{"report_comparability"};
  const fs::path dir = tmp.path();
  void SetUp() override {
    put(dir / "suite.toml", read_text(demo_path));
    const auto runs = expand_suite(parse_suite_file(demo_path));
    const fs::path r = dir / "runs" / runs.front().name;
    put(r / "scene.toml", runs.front().scene_text);
    put(r / "catalogue" / "aggregates.csv",
        "aggregate_id,n_particles,mass_kg,diameter_km,period_h,rotation_mode,a_km,b_km,c_km,beta,gamma,Omega,"
        "phi_min_deg,shape_class\n1,300,1.26e18,160,9,SAM,1,1,1,0.1,0.1,0.2,3,spherical\n"
        "2,40,1.68e17,80,11,SAM,1,1,1,,,,,\n");
    put(r / "catalogue" / "systems.csv",
        "system_id,multiplicity,primary_id,member_ids,primary_mass_fraction\n1,2,1,1;2,0.3\n");
    put(r / "catalogue" / "binaries.csv",
        "system_id,primary_id,secondary_id,m1_kg,m2_kg,a_km,e,i_deg,a_over_RHill,periapsis_km,bouncing,category\n"
        "1,1,2,1.26e18,1.68e17,900,0.3,10,0.08,630,0,observable\n");
  }
  std::string report() {
    ReportOptions o;
    o.paper_tables_directory = std::string(CAIRN_SOURCE_DIR) + "/data/paper";
    write_report(dir.string(), o);
    return read_text(dir / "report" / "report.md");
  }
};

}  // namespace

TEST_F(DemoSuiteFolder, ReportCarriesTheSuitesCaveatAboveTheTables) {
  const std::string caveat = parse_suite_file(demo_path).caveat;
  ASSERT_FALSE(caveat.empty()) << "data/suites/demo.toml has no caveat";
  EXPECT_NE(caveat.find("0.2 AU"), std::string::npos);  // it names the set-up it warns about
  const std::string md = report();
  const auto heading = md.find("## What these numbers can be compared with");
  const auto quoted = md.find("> " + caveat + "\n");
  ASSERT_NE(heading, std::string::npos);
  ASSERT_NE(quoted, std::string::npos);
  EXPECT_LT(heading, quoted);
  const auto table2 = md.find("## Table 2");
  ASSERT_NE(table2, std::string::npos);
  EXPECT_LT(quoted, table2);
}

TEST_F(DemoSuiteFolder, Table5SaysWhichClassesTheseRunsCannotHold) {
  const std::string md = report();
  // N = 1000 at 0.2 AU: equal members touch at a/R_H = 0.0597 (closed form below), and no pair
  // at all fits below 0.0453 (10 particles beside 990): ultra-tight [0, 0.03) cannot be held,
  // tight [0.03, 0.05) and wide [0.05, 0.07) only partly, ultra-wide is comparable.
  EXPECT_NE(table5_row(md, "ultra-tight").find("**not comparable**"), std::string::npos) << md;
  EXPECT_NE(table5_row(md, "tight").find("**partly**"), std::string::npos);
  EXPECT_NE(table5_row(md, "wide").find("**partly**"), std::string::npos);
  EXPECT_NE(table5_row(md, "ultra-wide").find("| yes |"), std::string::npos) << table5_row(md, "ultra-wide");
  EXPECT_NE(md.find("Smallest a/R_Hill these runs can hold"), std::string::npos);
}

TEST(OrbitFloor, ContactSeparationOverHillRadiusByHand) {
  // Two equal solid spheres of density rho touching: a = 2 r, R_H = a_sun (2 m / 3 M_sun)^(1/3),
  // m = 4/3 pi rho r^3, so a / R_H = 2 (9 M_sun / (8 pi rho))^(1/3) / a_sun, whatever m.
  const double rho = 1000.0, expected_1au =
                                 2.0 * std::cbrt(9.0 * cairn::units::M_sun_kg / (8.0 * cairn::units::pi * rho)) /
                                 cairn::units::AU_m;
  EXPECT_NEAR(expected_1au, 0.01194, 1e-5);
  for (double m_p : {4.19e13, 4.19e15}) {
    EXPECT_NEAR(contact_a_over_rhill(10, 10, m_p, rho, 1.0), expected_1au, 1e-12);
    EXPECT_NEAR(contact_a_over_rhill(10, 10, m_p, rho, 0.2), 5.0 * expected_1au, 1e-12);
    EXPECT_NEAR(contact_a_over_rhill(500, 500, m_p, rho, 1.0), expected_1au, 1e-12);
  }
  // Unequal members: (1 + q^(1/3)) / (1 + q)^(1/3) of the single-sphere value, below the equal one.
  const double single = expected_1au / (2.0 / std::cbrt(2.0));
  EXPECT_NEAR(contact_a_over_rhill(10, 990, 4.19e15, rho, 1.0),
              single * (1.0 + std::cbrt(10.0 / 990.0)) / std::cbrt(1.0 + 10.0 / 990.0), 1e-12);
}

TEST(OrbitFloor, ThePapersOwnSetUpIsComparableEverywhere) {
  ResolvableOrbits r;
  r.known = true;
  r.a_sun_au = 1.0;
  r.equal_pair = contact_a_over_rhill(10, 10, 4.19e13, 1000.0, 1.0);
  r.any_pair = contact_a_over_rhill(10, 99990, 4.19e13, 1000.0, 1.0);
  for (auto [lo, hi] : {std::pair{0.0, 0.03}, {0.03, 0.05}, {0.05, 0.07}, {0.07, HUGE_VAL}})
    EXPECT_EQ(orbit_class_comparability(r, lo, hi), "yes") << lo;
  EXPECT_EQ(orbit_class_comparability(ResolvableOrbits{}, 0.0, 0.03), "–");
}
