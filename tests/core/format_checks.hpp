#pragma once
// Assertions shared by the format tests: the message of the FileError a call throws,
// and particle-by-particle equality of two snapshots' particles.
#include <functional>
#include <string>

#include <gtest/gtest.h>

#include "core/error.hpp"
#include "core/snapshot.hpp"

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

inline void expect_same_particles(const Particles& a, const Particles& b) {
  EXPECT_EQ(a.id, b.id);
  EXPECT_EQ(a.mass_kg, b.mass_kg);
  EXPECT_EQ(a.radius_m, b.radius_m);
  EXPECT_EQ(a.position_m, b.position_m);
  EXPECT_EQ(a.velocity_m_s, b.velocity_m_s);
  EXPECT_EQ(a.spin_rad_s, b.spin_rad_s);
}

}  // namespace cairn::fixtures
