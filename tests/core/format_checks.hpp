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
#include "testing/snapshot_checks.hpp"
#include "testing/temp_dir.hpp"

namespace cairn::fixtures {

// The FileError's message, or a text saying none was thrown.
inline std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const FileError& e) {
    return e.what();
  }
  return "(no FileError thrown)";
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

// Units of 1 with G = 1 in the file: SI values equal the file's values.
inline LoadOptions identity_units() {
  LoadOptions o;
  o.length_unit_m = 1.0;
  o.mass_unit_kg = 1.0;
  o.time_unit_s = 1.0;
  return o;
}

}  // namespace cairn::fixtures
