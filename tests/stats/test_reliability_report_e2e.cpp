// `cairn report` on damaged suite folders (issue 20): duplicated, negative or dangling
// catalogue rows are refused naming file, row and column; a run folder listed in runs.txt
// but gone is reported as missing; a missing --paper-tables folder is an error; a read-only
// suite folder gives one clear line, not an internal error.
#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "core/error.hpp"
#include "stats/report.hpp"
#include "stats/suite_data.hpp"
#include "testing/run_binary.hpp"
#include "testing/temp_dir.hpp"

namespace cairn {
namespace {

namespace fs = std::filesystem;

void put(const fs::path& p, const std::string& text) {
  fs::create_directories(p.parent_path());
  std::ofstream(p, std::ios::binary) << text;
}

const std::string scene =
    "[run]\nt_end_s = 1000.0\ndt_s = 10.0\nseed = 1\n[cloud]\nn_particles = 1000\nmass_kg = 1.0e18\nf_rotation = 0.4\n";
const std::string aggregates =
    "aggregate_id,n_particles,mass_kg,diameter_km,period_h\n"
    "1,500,5e17,100,10\n"
    "2,60,6e16,40,20\n"
    "3,20,2e16,25,\n";
const std::string systems =
    "system_id,multiplicity,primary_id,member_ids,primary_mass_fraction\n"
    "1,2,1,1;2,0.5\n"
    "2,1,3,3,0.02\n";
const std::string binaries =
    "system_id,primary_id,secondary_id,m1_kg,m2_kg,a_km,e,i_deg,a_over_RHill,bouncing,category\n"
    "1,1,2,5e17,6e16,300,0.1,10,0.02,0,observable\n";

class ReliabilityReport : public ::testing::Test {
 protected:
  void SetUp() override {
    for (const char* name : {"s1-f0.4-r01", "s1-f0.4-r02", "s1-f0.4-r03"}) {
      const fs::path r = dir / "runs" / name;
      put(r / "scene.toml", scene);
      put(r / "catalogue" / "aggregates.csv", aggregates);
      put(r / "catalogue" / "systems.csv", systems);
      put(r / "catalogue" / "binaries.csv", binaries);
    }
    put(dir / "runs.txt", "s1-f0.4-r01\ns1-f0.4-r02\ns1-f0.4-r03\n");
  }
  fs::path catalogue(const std::string& file) const { return dir / "runs" / "s1-f0.4-r02" / "catalogue" / file; }
  // The FileError text of loading the suite ("" when it loads).
  std::string load_error() const {
    try {
      stats::load_suite_runs(dir.string());
    } catch (const FileError& e) {
      return e.what();
    }
    return "";
  }
  void expect_refused(const std::string& file, const std::string& text, const std::string& where,
                      const std::string& why) {
    SCOPED_TRACE(file + ":\n" + text);
    put(catalogue(file), text);
    const std::string e = load_error();
    EXPECT_EQ(e.rfind(catalogue(file).string() + ": " + where, 0), 0u) << e;
    EXPECT_NE(e.find(why), std::string::npos) << e;
  }
  testing::TempDir tmp{"rel_report"};
  const fs::path dir = tmp.path();
};

TEST_F(ReliabilityReport, DamagedCatalogueRowsAreRefusedNamingFileRowAndColumn) {
  ASSERT_EQ(load_error(), "");
  // A duplicated aggregate row would double N_p.
  expect_refused("aggregates.csv", aggregates + "2,60,6e16,40,20\n", "row 5, column 'aggregate_id'", "repeats row 3");
  expect_refused("aggregates.csv", "aggregate_id,n_particles,mass_kg,diameter_km,period_h\n1,500,-5e17,100,10\n",
                 "row 2, column 'mass_kg'", "must be a finite number > 0");
  expect_refused("aggregates.csv", "aggregate_id,n_particles,mass_kg,diameter_km,period_h\n1,500,0,100,10\n",
                 "row 2, column 'mass_kg'", "> 0");
  expect_refused("aggregates.csv", "aggregate_id,n_particles,mass_kg,diameter_km,period_h\n1,0,5e17,100,10\n",
                 "row 2, column 'n_particles'", "at least one particle");
  // A dropped last cell (the row is one cell short).
  expect_refused("aggregates.csv", "aggregate_id,n_particles,mass_kg,diameter_km,period_h\n1,500,5e17,100\n", "line 2",
                 "has 4 cells but the header has 5");
  put(catalogue("aggregates.csv"), aggregates);
  expect_refused("systems.csv", systems + "1,2,1,1;2,0.5\n", "row 4, column 'system_id'", "repeats row 2");
  expect_refused("systems.csv", "system_id,multiplicity,primary_id,member_ids,primary_mass_fraction\n1,2,1,1;7,0.5\n",
                 "row 2, column 'member_ids'", "member 7 is not an aggregate_id of aggregates.csv");
  expect_refused("systems.csv", "system_id,multiplicity,primary_id,member_ids,primary_mass_fraction\n1,2,3,1;2,0.5\n",
                 "row 2, column 'primary_id'", "primary 3 is not one of the system's member_ids");
  put(catalogue("systems.csv"), systems);
  const std::string bin_header =
      "system_id,primary_id,secondary_id,m1_kg,m2_kg,a_km,e,i_deg,a_over_RHill,bouncing,category\n";
  expect_refused("binaries.csv", bin_header + "1,9,2,5e17,6e16,300,0.1,10,0.02,0,observable\n",
                 "row 2, column 'primary_id'", "9 is not an aggregate_id of aggregates.csv");
  expect_refused("binaries.csv", bin_header + "1,1,-4,5e17,6e16,300,0.1,10,0.02,0,observable\n",
                 "row 2, column 'secondary_id'", "-4 is not an aggregate_id");
  expect_refused("binaries.csv", bin_header + "1,1,2,5e17,-6e16,300,0.1,10,0.02,0,observable\n",
                 "row 2, column 'm2_kg'", "> 0");
  put(catalogue("binaries.csv"), binaries);
  EXPECT_EQ(load_error(), "");
}

TEST_F(ReliabilityReport, ARunFolderListedButGoneIsReportedAsMissing) {
  fs::remove_all(dir / "runs" / "s1-f0.4-r02");
  const auto runs = stats::load_suite_runs(dir.string());
  ASSERT_EQ(runs.size(), 3u);
  EXPECT_EQ(runs[1].name, "s1-f0.4-r02");
  EXPECT_FALSE(runs[1].analysed);
  EXPECT_NE(runs[1].problem.find("run folder missing"), std::string::npos) << runs[1].problem;
  // The command counts the suite's three runs and names the missing one in runs.csv.
  const auto r = testing::run_cairn("report '" + dir.string() + "' --no-plots --no-gallery --no-html");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("2 of 3 runs analysed"), std::string::npos) << r.out;
  std::ifstream in(dir / "report" / "tables" / "runs.csv");
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_NE(text.find("s1-f0.4-r02"), std::string::npos) << text;
  EXPECT_NE(text.find("run folder missing"), std::string::npos) << text;
}

TEST_F(ReliabilityReport, AMissingPaperTablesFolderIsAnError) {
  const auto r = testing::run_cairn("report '" + dir.string() + "' --no-plots --no-gallery --no-html --paper-tables '" +
                                    (dir / "no-such-folder").string() + "'");
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_NE(r.err.find((dir / "no-such-folder").string() + ": --paper-tables: no such folder"), std::string::npos)
      << r.err;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  EXPECT_FALSE(fs::exists(dir / "report" / "report.md"));
}

TEST_F(ReliabilityReport, AReadOnlySuiteFolderGivesOneClearLine) {
  // Root ignores file permissions, so the folder is put on a tmpfs mounted read-only.
  const fs::path mnt = tmp.path() / "ro";
  fs::create_directories(mnt);
  if (std::system(("mount -t tmpfs -o size=4m tmpfs '" + mnt.string() + "' 2>/dev/null").c_str()) != 0)
    GTEST_SKIP() << "cannot mount a tmpfs here (not root, or no mount permission)";
  struct Unmount {  // whatever happens below
    fs::path at;
    ~Unmount() {
      if (std::system(("umount '" + at.string() + "'").c_str()) != 0) ADD_FAILURE() << "cannot unmount " << at;
    }
  } unmount{mnt};
  fs::create_directories(mnt / "suite");
  fs::copy(dir / "runs", mnt / "suite" / "runs", fs::copy_options::recursive);
  fs::copy(dir / "runs.txt", mnt / "suite" / "runs.txt");
  if (std::system(("mount -o remount,ro '" + mnt.string() + "'").c_str()) != 0)
    GTEST_SKIP() << "cannot remount the tmpfs read-only";
  const auto r = testing::run_cairn("report '" + (mnt / "suite").string() + "' --no-plots --no-gallery --no-html");
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  EXPECT_EQ(r.err.rfind("cairn: " + (mnt / "suite" / "report").string(), 0), 0u) << r.err;
  EXPECT_NE(r.err.find("Read-only file system"), std::string::npos) << r.err;
  EXPECT_EQ(r.err.find("internal error"), std::string::npos) << r.err;
}

}  // namespace
}  // namespace cairn
