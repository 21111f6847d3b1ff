#pragma once
// Shared by the format tests: the message of the FileError a call throws, particle-by-
// particle equality of two snapshots' particles, a fixture folder to write byte fixtures
// into, and load options with every unit 1.
#include <cstdint>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "core/error.hpp"
#include "core/formats.hpp"
#include "core/snapshot.hpp"
#include "format_fixtures.hpp"
#include "testing/errors.hpp"
#include "testing/snapshot_checks.hpp"
#include "testing/temp_dir.hpp"

namespace cairn::fixtures {

// The FileError's message, or a text saying none was thrown.
inline std::string error_of(const std::function<void()>& f) {
  return ::cairn::testing::error_of<FileError>(f, "(no FileError thrown)");
}

using ::cairn::testing::expect_same_particles;

// A scratch folder per test; file() saves a byte fixture in it and returns its path.
class FixtureFolder : public ::testing::Test {
 protected:
  std::string file(const std::string& name, const std::vector<std::uint8_t>& bytes) {
    const std::string p = path(name);
    save(p, bytes);
    return p;
  }
  std::string path(const std::string& name) const { return (dir_ / name).string(); }
  ::cairn::testing::TempDir tmp_{"formats"};
  const std::filesystem::path dir_ = tmp_.path();
};

// Particle i of `p` is exactly the given one (its id is i), each value compared with ==.
inline void expect_particle_is(const Particles& p, std::size_t i, double mass_kg, double radius_m,
                               const Vec3& position_m, const Vec3& velocity_m_s, const Vec3& spin_rad_s) {
  EXPECT_EQ(p.id[i], i);
  EXPECT_EQ(p.mass_kg[i], mass_kg) << "particle " << i;
  EXPECT_EQ(p.radius_m[i], radius_m) << "particle " << i;
  EXPECT_EQ(p.position_m[i], position_m) << "particle " << i;
  EXPECT_EQ(p.velocity_m_s[i], velocity_m_s) << "particle " << i;
  EXPECT_EQ(p.spin_rad_s[i], spin_rad_s) << "particle " << i;
}

// Units of 1 with G = 1 in the file: SI values equal the file's values.
inline LoadOptions identity_units() {
  LoadOptions o;
  o.length_unit_m = 1.0;
  o.mass_unit_kg = 1.0;
  o.time_unit_s = 1.0;
  return o;
}

}  // namespace cairn::fixtures
