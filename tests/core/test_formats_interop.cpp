// A real file written by REBOUND 4.0.0 (tests/data/samples, see its README):
// the Sun and eight planets as point masses.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <string>

#include "core/formats.hpp"
#include "core/units.hpp"

using namespace cairn;

namespace {

const std::string kSample = std::string(CAIRN_TEST_DATA_DIR) + "/samples/rebound-4.0.0-solar-system.bin";
constexpr double kFileValueRelTol = 1e-9;     // values stored as written by REBOUND
constexpr double kJupiterMinAu = 4.9;         // Jupiter's heliocentric distance range
constexpr double kJupiterMaxAu = 5.5;

}  // namespace

TEST(FormatsInterop, Rebound400SolarSystem) {
  ASSERT_TRUE(std::filesystem::exists(kSample)) << "sample missing from the checkout: " << kSample;
  const LoadedSnapshot s = load_snapshot_any(kSample);
  EXPECT_EQ(s.format, "rebound");
  EXPECT_EQ(s.variant, "sa-v3");
  EXPECT_EQ(s.n_snapshots_in_file, 1u);
  ASSERT_TRUE(s.code_units.has_value());
  const CodeUnits& u = *s.code_units;
  EXPECT_EQ(u.G_code, 1.0);
  EXPECT_EQ(s.snapshot.time_s, 0.0);
  ASSERT_TRUE(s.timestep_s.has_value());
  EXPECT_NEAR(*s.timestep_s / u.time_s, 0.001, 0.001 * kFileValueRelTol);
  const Particles& p = s.snapshot.particles;
  ASSERT_EQ(p.size(), 9u);
  // The file names its units au, msun (and yr2pi).
  EXPECT_EQ(u.length_m, units::AU_m);
  EXPECT_EQ(u.mass_kg, units::M_sun_kg);
  EXPECT_NEAR(p.mass_kg[0] / u.mass_kg, 1.0, kFileValueRelTol);
  const Vec3 jupiter_au = (p.position_m[5] - p.position_m[0]) / units::AU_m;
  EXPECT_GT(jupiter_au.norm(), kJupiterMinAu);
  EXPECT_LT(jupiter_au.norm(), kJupiterMaxAu);
  // Point masses: accepted and reported.
  EXPECT_EQ(s.n_point_masses, 9u);
  for (double r : p.radius_m) EXPECT_EQ(r, 0.0);
  bool reported = false;
  for (const auto& n : s.notes) reported = reported || n.find("no contacts can form") != std::string::npos;
  EXPECT_TRUE(reported);
  EXPECT_FALSE(s.has_spin);
}
