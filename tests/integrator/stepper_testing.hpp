#pragma once
// Gravity-only steppers for the integrator tests: SI G, the exact (direct) sum, no contacts.
#include "core/units.hpp"
#include "integrator/leapfrog.hpp"

namespace cairn::test {

// Options for a fixed step `dt_s` with direct-sum gravity (G = units::G_SI); callers add
// the rest (a Hill frame, ...) before building the Stepper.
inline StepperOptions direct_gravity_options(double dt_s) {
  StepperOptions o;
  o.dt_s = dt_s;
  GravityOptions g;
  g.G = units::G_SI;
  g.direct = true;
  o.gravity = g;
  return o;
}

inline Stepper direct_gravity_stepper(double dt_s) { return Stepper(direct_gravity_options(dt_s)); }

}  // namespace cairn::test
