// Bad command lines and refused overwrites (issue 20): one `cairn:` line with a pointer to
// --help for a parse error, unit flags that must be finite and > 0, `convert` that never
// replaces a file without --force, and `shape --json` that never prints inf.
#include <algorithm>
#include <filesystem>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "core/format_fixtures.hpp"
#include "core/snapshot.hpp"
#include "testing/run_binary.hpp"
#include "testing/temp_dir.hpp"

namespace cairn {
namespace {

namespace fs = std::filesystem;
using testing::run_cairn;

std::size_t n_lines(const std::string& s) { return static_cast<std::size_t>(std::count(s.begin(), s.end(), '\n')); }

// A usage error: exit 2, one line "cairn: ... (see `cairn SUB --help`)".
void expect_usage_error(const std::string& args, const std::string& sub, const std::string& mentions) {
  SCOPED_TRACE(args);
  const auto r = run_cairn(args);
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_EQ(n_lines(r.err), 1u) << r.err;
  EXPECT_EQ(r.err.rfind("cairn: ", 0), 0u) << r.err;
  EXPECT_NE(r.err.find("(see `cairn" + std::string(sub.empty() ? "" : " " + sub) + " --help`)"), std::string::npos)
      << r.err;
  EXPECT_NE(r.err.find(mentions), std::string::npos) << r.err;
  EXPECT_TRUE(r.out.empty()) << r.out;
}

TEST(ReliabilityCli, ParseErrorsAreOneLineWithThePrefixAndAPointerToHelp) {
  expect_usage_error("analyze", "analyze", "input is required");
  expect_usage_error("analyze x --min-particles zero", "analyze", "--min-particles");
  expect_usage_error("frobnicate", "", "frobnicate");
  expect_usage_error("shape --beta 0.1 --gamma 0.2", "shape", "--omega");
  expect_usage_error("report", "report", "SUITE");
  // --help and --version still print to standard output and exit 0.
  const auto help = run_cairn("analyze --help");
  EXPECT_EQ(help.exit_code, 0);
  EXPECT_NE(help.out.find("--min-particles"), std::string::npos);
  EXPECT_EQ(run_cairn("--version").exit_code, 0);
}

class ReliabilityConvert : public ::testing::Test {
 protected:
  void SetUp() override {
    Snapshot s;
    s.time_s = 10.0;
    s.particles.push_back(0, 1.0e9, 100.0, Vec3(1, 2, 3), Vec3(0.1, 0, 0));
    s.particles.push_back(1, 2.0e9, 150.0, Vec3(-1e3, 2, 3), Vec3(0, 0.2, 0));
    write_snapshot(file("in.h5"), s);
  }
  std::string file(const std::string& name) const { return tmp.file(name); }
  testing::TempDir tmp{"rel_convert"};
};

TEST_F(ReliabilityConvert, UnitFlagsMustBeFiniteAndPositive) {
  for (const char* flag : {"--length-unit-m", "--mass-unit-kg", "--time-unit-s", "--point-mass-radius-m"})
    for (const char* value : {"nan", "0", "-1", "inf", "1e999", "x"}) {
      const std::string out = file("out.ss");
      expect_usage_error("convert '" + file("in.h5") + "' '" + out + "' " + flag + " " + value, "convert", flag);
      EXPECT_FALSE(fs::exists(out)) << flag << " " << value;
    }
  // The same check on analyze's flags.
  for (const char* flag : {"--length-unit-m", "--hill-factor", "--cloud-mass-kg", "--a-sun-au", "--bulk-density-kg-m3"})
    expect_usage_error("analyze '" + file("in.h5") + "' " + flag + " nan", "analyze", flag);
  expect_usage_error("analyze '" + file("in.h5") + "' --contact-tolerance nan", "analyze", "--contact-tolerance");
  // A valid unit is still accepted.
  const auto ok = run_cairn("convert '" + file("in.h5") + "' '" + file("ok.ss") + "' --length-unit-m 1000");
  EXPECT_EQ(ok.exit_code, 0) << ok.err;
}

TEST_F(ReliabilityConvert, ExistingOutputIsReplacedOnlyWithForce) {
  ASSERT_EQ(run_cairn("convert '" + file("in.h5") + "' '" + file("out.ss") + "'").exit_code, 0);
  const auto first = fs::last_write_time(file("out.ss"));
  const auto again = run_cairn("convert '" + file("in.h5") + "' '" + file("out.ss") + "'");
  EXPECT_EQ(again.exit_code, 1);
  EXPECT_EQ(n_lines(again.err), 1u) << again.err;
  EXPECT_NE(again.err.find("already exists; pass --force"), std::string::npos) << again.err;
  EXPECT_EQ(fs::last_write_time(file("out.ss")), first);
  // Only the sidecar in the way: refused too.
  fs::remove(file("out.ss"));
  EXPECT_EQ(run_cairn("convert '" + file("in.h5") + "' '" + file("out.ss") + "'").exit_code, 1);
  EXPECT_FALSE(fs::exists(file("out.ss")));
  const auto forced = run_cairn("convert '" + file("in.h5") + "' '" + file("out.ss") + "' --force");
  EXPECT_EQ(forced.exit_code, 0) << forced.err;
  EXPECT_TRUE(fs::exists(file("out.ss")));

  // --all: one existing snapshot in the folder refuses the whole conversion before any write.
  using namespace fixtures;
  save(file("sa.bin"), point_mass_archive());
  const std::string all = "convert '" + file("sa.bin") + "' '" + file("all") + "' --all --point-mass-radius-m 1000";
  ASSERT_EQ(run_cairn(all).exit_code, 0);
  fs::remove(fs::path(file("all")) / snapshot_file_name(0));
  const auto refused = run_cairn(all);
  EXPECT_EQ(refused.exit_code, 1);
  EXPECT_NE(refused.err.find(snapshot_file_name(1) + ": already exists; pass --force"), std::string::npos) << refused.err;
  EXPECT_FALSE(fs::exists(fs::path(file("all")) / snapshot_file_name(0)));  // nothing written
  EXPECT_EQ(run_cairn(all + " --force").exit_code, 0);
  EXPECT_TRUE(fs::exists(fs::path(file("all")) / snapshot_file_name(0)));
}

TEST(ReliabilityShape, JsonNeverHoldsInfOrNan) {
  // Omega so large that Omega^2 overflows: refused with a clear line, no inf printed.
  for (const char* omega : {"1e308", "1e200", "1e151"}) {
    const auto r = run_cairn(std::string("shape --beta 0.2 --gamma 0.3 --omega ") + omega + " --json");
    EXPECT_EQ(r.exit_code, 1) << omega;
    EXPECT_TRUE(r.out.empty()) << r.out;
    EXPECT_EQ(n_lines(r.err), 1u) << r.err;
    EXPECT_NE(r.err.find("Omega at most 1e+150"), std::string::npos) << r.err;
    const auto text = run_cairn(std::string("shape --beta 0.2 --gamma 0.3 --omega ") + omega);
    EXPECT_EQ(text.exit_code, 1);
    EXPECT_EQ(text.out.find("inf"), std::string::npos) << text.out;
  }
  // The largest allowed Omega gives finite numbers (and null only for phi_min: tensile).
  const auto big = run_cairn("shape --beta 0.2 --gamma 0.3 --omega 1e150 --json");
  ASSERT_EQ(big.exit_code, 0) << big.err;
  EXPECT_EQ(big.out.find("inf"), std::string::npos) << big.out;
  EXPECT_EQ(big.out.find("nan"), std::string::npos) << big.out;
  const auto at = big.out.find("\"sigma_a\":");
  ASSERT_NE(at, std::string::npos) << big.out;
  EXPECT_NEAR(std::stod(big.out.substr(at + 10)) / 1e300, 1.0, 1e-12) << big.out;  // -(E_a - Omega^2) = 1e300 - 0.78
  EXPECT_NE(big.out.find("\"phi_min_deg\":null"), std::string::npos) << big.out;
}

}  // namespace
}  // namespace cairn
