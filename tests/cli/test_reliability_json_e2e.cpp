// JSON never holds inf or NaN, and never fails on bytes that are not UTF-8 (issue 20): a
// snapshot of huge but finite velocities and spins (their energies overflow to inf) gives
// `null` energies in `cairn inspect --json`; a snapshot whose file name is not UTF-8 is
// inspected and analysed with valid JSON (U+FFFD in place of the bad byte) in the output and
// in provenance.json. Every output is parsed by nlohmann-json.
#include <cmath>
#include <filesystem>
#include <string>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "analysis/testing_clumps.hpp"
#include "core/snapshot.hpp"
#include "core/units.hpp"
#include "testing/run_binary.hpp"
#include "testing/temp_dir.hpp"
#include "testing/text_file.hpp"
#include "testing/tiny_scene.hpp"

namespace cairn {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;

// One 13-particle clump and two single spheres, with its /cloud, every particle moving at
// `speed_m_s` and spinning at `spin_rad_s`.
Snapshot make_snapshot(double speed_m_s, double spin_rad_s) {
  Snapshot s;
  s.time_s = 100.0;
  s.step = 100;
  std::uint64_t id = 0;
  testing::add_clump(s.particles, Vec3::Zero(), Vec3(speed_m_s, 0, 0), 1000.0, id, Vec3(0, 0, spin_rad_s));
  for (int j = 0; j < 2; ++j)
    s.particles.push_back(id++, testing::sphere_mass(1000.0), 1000.0, Vec3(0, 1e6 * (j + 1), 0),
                          Vec3(0, speed_m_s, 0), Vec3(spin_rad_s, 0, 0));
  CloudInfo c;
  c.mass_kg = 30.0 * testing::sphere_mass(1000.0);
  c.radius_m = 1e8;
  c.a_sun_m = units::AU_m;
  s.cloud = c;
  return s;
}

// Parses `text` as JSON; a test failure (with the text) when it is not JSON.
nlohmann::json parsed(const std::string& text) {
  try {
    return nlohmann::json::parse(text);
  } catch (const nlohmann::json::exception& e) {
    ADD_FAILURE() << "not JSON (" << e.what() << "):\n" << text;
    return nullptr;
  }
}

TEST(ReliabilityJson, OverflowingEnergiesAreNullInInspectJson) {
  testing::TempDir tmp("rel_json_overflow");
  const fs::path file = tmp.path() / "huge.h5";
  // m ~ 4.2e12 kg: 1/2 m v^2 overflows past v ~ 1e148 m/s; 1/2 (2/5 m r^2) w^2 past w ~ 1e145 rad/s.
  write_snapshot(file.string(), make_snapshot(1e160, 1e160));
  const auto r = testing::run_cairn("inspect " + testing::shell_quoted(file) + " --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_THAT(r.out, ::testing::Not(HasSubstr("inf")));
  EXPECT_THAT(r.out, ::testing::Not(HasSubstr("nan")));
  const nlohmann::json j = parsed(r.out);
  ASSERT_TRUE(j.is_object());
  EXPECT_TRUE(j.at("kinetic_energy_J").is_null()) << r.out;
  EXPECT_TRUE(j.at("spin_energy_J").is_null()) << r.out;
  // The finite fields stay numbers: the mass equals the particles' sum.
  EXPECT_NEAR(j.at("total_mass_kg").get<double>(), 15.0 * testing::sphere_mass(1000.0),
              1e-12 * 15.0 * testing::sphere_mass(1000.0));
  EXPECT_EQ(j.at("n_particles").get<int>(), 15);
  // A control: ordinary velocities give numbers (1/2 m v^2 summed: 15 m (1 m/s)^2 / 2).
  const fs::path calm = tmp.path() / "calm.h5";
  write_snapshot(calm.string(), make_snapshot(1.0, 0.0));
  const auto c = testing::run_cairn("inspect " + testing::shell_quoted(calm) + " --json");
  ASSERT_EQ(c.exit_code, 0) << c.err;
  const nlohmann::json jc = parsed(c.out);
  ASSERT_TRUE(jc.at("kinetic_energy_J").is_number()) << c.out;
  EXPECT_NEAR(jc.at("kinetic_energy_J").get<double>(), 7.5 * testing::sphere_mass(1000.0),
              1e-9 * 7.5 * testing::sphere_mass(1000.0));
}

TEST(ReliabilityJson, AFileNameThatIsNotUtf8GivesValidJson) {
  testing::TempDir tmp("rel_json_utf8");
  const std::string bad = "snap\xff\xfe.h5";  // not UTF-8
  const fs::path file = tmp.path() / bad;
  write_snapshot(file.string(), make_snapshot(1.0, 0.0));
  const auto r = testing::run_cairn("inspect " + testing::shell_quoted(file) + " --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const nlohmann::json j = parsed(r.out);
  ASSERT_TRUE(j.is_object());
  EXPECT_THAT(j.at("file").get<std::string>(), HasSubstr("snap\xef\xbf\xbd"));  // U+FFFD for the bad bytes

  const fs::path out = tmp.path() / "catalogue";
  const auto a = testing::run_cairn("analyze " + testing::shell_quoted(file) + " --out " + testing::shell_quoted(out));
  ASSERT_EQ(a.exit_code, 0) << a.err;
  const nlohmann::json p = parsed(testing::read_text(out / "provenance.json"));
  ASSERT_TRUE(p.is_object());
  EXPECT_THAT(p.at("command_line").get<std::string>(), HasSubstr("snap\xef\xbf\xbd"));
  EXPECT_THAT(p.at("input").get<std::string>(), HasSubstr("snap\xef\xbf\xbd"));
}

}  // namespace
}  // namespace cairn
