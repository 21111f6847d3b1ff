// The cairn binary from outside: --help, --version, inspect on good and bad files.
#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "core/snapshot.hpp"
#include "inspect_testing.hpp"
#include "testing/run_binary.hpp"
#include "testing/temp_dir.hpp"
#include "testing/text_file.hpp"

namespace fs = std::filesystem;
using cairn::testing::run_cairn;

using cairn::testing::TempDir;

TEST(CliE2E, HelpListsEverySubcommandAndVersionNamesTheCommit) {
  const auto help = run_cairn("--help");
  EXPECT_EQ(help.exit_code, 0);
  for (const char* sub : {"run", "analyze", "inspect", "shape", "suite", "report", "convert"})
    EXPECT_NE(help.out.find(sub), std::string::npos) << sub;
  const auto version = run_cairn("--version");
  EXPECT_EQ(version.exit_code, 0);
  EXPECT_NE(version.out.find("cairn "), std::string::npos);
  EXPECT_NE(version.out.find("commit"), std::string::npos);
}

TEST(CliE2E, InspectPrintsTheSummaryAndJson) {
  const TempDir tmp("inspect_e2e");
  const fs::path d = tmp.path();
  const std::string file = (d / "s.h5").string();
  cairn::write_snapshot(file, cairn::testing::two_spheres_at_rest());

  const auto text = run_cairn("inspect " + file);
  EXPECT_EQ(text.exit_code, 0) << text.err;
  // Centre of mass (2*1 + 6*5)/8 = 4; bounding radius |5-4| + 0.5 ... |1-4| + 0.5 = 3.5.
  cairn::testing::expect_contains(text.out, {"particles         2", "total mass        8 kg", "(4, 0, 0) m",
                                             "bounding radius   3.5 m", "optional groups   cloud"});

  const auto json = run_cairn("inspect --json " + file);
  EXPECT_EQ(json.exit_code, 0);
  const auto j = nlohmann::json::parse(json.out);  // throws (test fails) when not one JSON object
  EXPECT_EQ(j.at("n_particles"), 2) << json.out;
  EXPECT_EQ(j.at("centre_of_mass_m"), nlohmann::json({4.0, 0.0, 0.0})) << json.out;
  EXPECT_EQ(j.at("optional_groups"), nlohmann::json({"cloud"})) << json.out;
  EXPECT_EQ(j.at("total_mass_kg"), 8.0) << json.out;
  EXPECT_EQ(j.at("file"), file) << json.out;
}

TEST(CliE2E, BadInputExitsNonZeroWithOneLineNamingTheFile) {
  const TempDir tmp("inspect_e2e");
  const fs::path d = tmp.path();
  const std::string junk = (d / "junk.h5").string();
  std::ofstream(junk) << "not a snapshot";
  const auto r = run_cairn("inspect " + junk);
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find(junk), std::string::npos) << r.err;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  const auto missing = run_cairn("inspect " + (d / "missing.h5").string());
  EXPECT_NE(missing.exit_code, 0);
  EXPECT_NE(missing.err.find("no such file"), std::string::npos) << missing.err;
}
