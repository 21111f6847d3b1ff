// End to end: `cairn analyze` on a run folder and on a single snapshot, and the error
// for a snapshot without /cloud and without the flags.
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <unistd.h>

#include <gtest/gtest.h>

#include "analysis/testing_clumps.hpp"
#include "core/snapshot.hpp"
#include "core/units.hpp"
#include "testing/run_binary.hpp"
#include "testing/csv_file.hpp"
#include "testing/temp_dir.hpp"

namespace cairn {
namespace {

namespace fs = std::filesystem;

using testing::read_text;

std::size_t n_lines(const std::string& s) {
  std::size_t n = 0;
  for (char c : s) n += c == '\n';
  return n;
}

// k touching 13-clumps far apart plus 5 loose particles; a 30 km binary of the first two.
Snapshot make_snapshot(int k, bool with_cloud) {
  Snapshot s;
  s.time_s = 1000.0 * k;
  s.step = static_cast<std::uint64_t>(10 * k);
  std::uint64_t id = 0;
  const double m = testing::clump_mass(1000.0);
  const double v = std::sqrt(units::G_SI * 2 * m / 30e3) / 2;  // circular, equal masses
  testing::add_clump(s.particles, Vec3(-15e3, 0, 0), Vec3(0, -v, 0), 1000.0, id);
  testing::add_clump(s.particles, Vec3(15e3, 0, 0), Vec3(0, v, 0), 1000.0, id);
  for (int j = 2; j < k; ++j)
    testing::add_clump(s.particles, Vec3(0, 1e7 * j, 0), Vec3(0, 0, 50.0 * j), 1000.0, id);
  for (int j = 0; j < 5; ++j)
    s.particles.push_back(id++, testing::sphere_mass(1000.0), 1000.0, Vec3(-1e7 * (j + 1), 0, 0), Vec3::Zero());
  if (with_cloud) {
    CloudInfo c;
    c.mass_kg = 100 * m;
    c.radius_m = 1e7;
    c.a_sun_m = units::AU_m;
    s.cloud = c;
  }
  return s;
}

class AnalyzeE2E : public ::testing::Test {
 protected:
  int run(const std::string& args) {
    last = testing::run_cairn("analyze " + args);
    return last.exit_code;
  }
  testing::TempDir tmp{"e2e_analyze"};
  const fs::path dir = tmp.path();
  testing::CommandResult last;  // of the latest run()
};

TEST_F(AnalyzeE2E, RunFolderGivesPerSnapshotCataloguesFinalCopyAndGrowth) {
  const fs::path run_dir = dir / "run";
  fs::create_directories(run_dir);
  for (int k : {2, 3, 4}) write_snapshot((run_dir / snapshot_file_name(10 * k)).string(), make_snapshot(k, true));
  ASSERT_EQ(run(run_dir.string()), 0) << last.err;
  const fs::path out = run_dir / "catalogue";
  for (const char* stem : {"snap_000020", "snap_000030", "snap_000040"})
    for (const char* f : {"aggregates.csv", "systems.csv", "binaries.csv", "summary.csv", "catalogue.h5"})
      EXPECT_TRUE(fs::exists(out / stem / f)) << stem << "/" << f;
  // The final snapshot's catalogue is also directly in DIR/.
  EXPECT_EQ(read_text(out / "aggregates.csv"), read_text(out / "snap_000040" / "aggregates.csv"));
  const std::string growth = read_text(out / "growth.csv");
  EXPECT_EQ(growth.rfind("time_s,step,largest_mass_kg,largest_mass_fraction,n_planetesimals,n_aggregates\n", 0), 0u);
  EXPECT_EQ(n_lines(growth), 4u);  // header + one row per snapshot
  // Row 2 (k = 3): 3 clumps (planetesimals) + 5 loose particles = 8 aggregates.
  EXPECT_NE(growth.find("\n3000,30,"), std::string::npos) << growth;
  EXPECT_NE(growth.find(",3,8\n"), std::string::npos) << growth;
  // Progress: one line per snapshot.
  const std::string err = last.err;
  EXPECT_NE(err.find("[1/3]"), std::string::npos);
  EXPECT_NE(err.find("[3/3]"), std::string::npos);
  // The binary is found (bouncing = 0).
  const std::string bin = read_text(out / "binaries.csv");
  EXPECT_EQ(n_lines(bin), 2u) << bin;
}

TEST_F(AnalyzeE2E, SingleSnapshotDefaultsNextToItAndFlagsSupplyTheCloud) {
  const fs::path snap = dir / "one.h5";
  write_snapshot(snap.string(), make_snapshot(2, false));
  // No /cloud and no flags: a one-line error naming both flags, non-zero exit.
  EXPECT_NE(run(snap.string()), 0);
  const std::string err = last.err;
  EXPECT_NE(err.find("--cloud-mass-kg"), std::string::npos) << err;
  EXPECT_NE(err.find("--a-sun-au"), std::string::npos) << err;
  EXPECT_FALSE(fs::exists(dir / "one_catalogue" / "aggregates.csv"));
  // With the flags: catalogue next to the snapshot.
  ASSERT_EQ(run(snap.string() + " --cloud-mass-kg 1e15 --a-sun-au 1 --reference-axis 0,0,1"), 0)
      << last.err;
  EXPECT_TRUE(fs::exists(dir / "one_catalogue" / "systems.csv"));
  const std::string summary = read_text(dir / "one_catalogue" / "summary.csv");
  // cloud_mass_kg and a_sun_m (columns 11 and 12) come from the flags.
  std::stringstream ss(summary);
  std::string header, row, cell;
  std::getline(ss, header);
  std::getline(ss, row);
  std::vector<std::string> cells;
  std::stringstream rs(row);
  while (std::getline(rs, cell, ',')) cells.push_back(cell);
  ASSERT_GT(cells.size(), 11u);
  EXPECT_EQ(header.find("cloud_mass_kg,a_sun_m"), header.find("cloud_mass_kg"));
  EXPECT_EQ(std::stod(cells[10]), 1e15);
  EXPECT_EQ(std::stod(cells[11]), units::AU_m);
}

}  // namespace
}  // namespace cairn
