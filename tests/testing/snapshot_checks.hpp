#pragma once
// Bit-for-bit comparisons of snapshot parts (exact restarts, round trips): every array
// compared with ==, one failure per array that differs, naming it.
#include <sstream>
#include <string>

#include <gtest/gtest.h>

#include "core/snapshot.hpp"

namespace cairn::testing {

// EXPECT_EQ(a.*m, b.*m) for each member pointer m; `names` lists the members in the same
// order, space-separated, for the failure messages.
template <class T, class... Member>
void expect_same_members(const T& a, const T& b, const std::string& names, Member T::*... members) {
  std::istringstream words(names);
  const auto same = [&](const auto& x, const auto& y) {
    std::string name;
    words >> name;
    EXPECT_EQ(x, y) << name << " differs";
  };
  (same(a.*members, b.*members), ...);
}

inline void expect_same_particles(const Particles& a, const Particles& b) {
  expect_same_members(a, b, "id mass_kg radius_m position_m velocity_m_s spin_rad_s", &Particles::id,
                      &Particles::mass_kg, &Particles::radius_m, &Particles::position_m, &Particles::velocity_m_s,
                      &Particles::spin_rad_s);
}

// Positions, velocities and spins (the state a restart must reproduce).
inline void expect_same_motion(const Particles& a, const Particles& b) {
  expect_same_members(a, b, "position_m velocity_m_s spin_rad_s", &Particles::position_m, &Particles::velocity_m_s,
                      &Particles::spin_rad_s);
}

inline void expect_same_contacts(const ContactHistory& a, const ContactHistory& b) {
  expect_same_members(a, b, "id_a id_b shear_m normal_prev roll_rad twist_rad", &ContactHistory::id_a,
                      &ContactHistory::id_b, &ContactHistory::shear_m, &ContactHistory::normal_prev,
                      &ContactHistory::roll_rad, &ContactHistory::twist_rad);
}

inline void expect_same_integrator(const IntegratorState& a, const IntegratorState& b) {
  expect_same_members(a, b, "acceleration_m_s2 angular_acceleration_rad_s2", &IntegratorState::acceleration_m_s2,
                      &IntegratorState::angular_acceleration_rad_s2);
}

}  // namespace cairn::testing
