// Orbital elements: round trips elements -> state -> elements, degenerate cases,
// and precision far from the origin.
#include <cmath>
#include <limits>

#include <gtest/gtest.h>

#include "analysis/orbits.hpp"
#include "core/error.hpp"
#include "core/units.hpp"

namespace cairn {
namespace {

constexpr double kPi = units::pi;
// Round trip in double precision: a few hundred ulps of accumulated rotation/trig error.
constexpr double kRoundTrip = 1e-12;

double angle_diff(double a, double b) {
  const double d = std::fmod(std::abs(a - b), 2.0 * kPi);
  return std::min(d, 2.0 * kPi - d);
}

struct Case {
  double e, i, Omega, omega, f;
};

void round_trip(const Case& c, const Vec3& axis = Vec3::UnitZ()) {
  const double mu = 6.67430e-11 * 3.0e18, q = 2.0e5;
  const RelativeState st = state_from_elements(mu, q, c.e, c.i, c.Omega, c.omega, c.f, axis);
  const OrbitalElements o = orbital_elements(mu, st.r_m, st.v_m_s, axis);
  ASSERT_EQ(o.status, OrbitStatus::ok);
  EXPECT_NEAR(o.periapsis_m / q, 1.0, kRoundTrip);
  EXPECT_NEAR(o.e, c.e, kRoundTrip);
  EXPECT_NEAR(angle_diff(o.i_rad, c.i), 0.0, kRoundTrip);
  if (c.e < 1.0) EXPECT_NEAR(o.a_m / (q / (1.0 - c.e)), 1.0, kRoundTrip);
  if (c.e > 1.0) EXPECT_NEAR(o.a_m / (q / (1.0 - c.e)), 1.0, kRoundTrip);  // a < 0
  if (!o.equatorial) EXPECT_NEAR(angle_diff(o.Omega_rad, c.Omega), 0.0, kRoundTrip) << c.i;
  if (!o.circular) {
    // omega and f are defined; for an equatorial orbit Omega = 0 and omega carries the longitude.
    const double omega_expected = o.equatorial ? (c.i < 1.0 ? c.Omega + c.omega : c.omega - c.Omega) : c.omega;
    EXPECT_NEAR(angle_diff(o.omega_rad, omega_expected), 0.0, kRoundTrip);
    EXPECT_NEAR(angle_diff(o.f_rad, c.f), 0.0, kRoundTrip);
  }
  EXPECT_GE(o.Omega_rad, 0.0);
  EXPECT_LT(o.Omega_rad, 2.0 * kPi);
  EXPECT_GE(o.omega_rad, 0.0);
  EXPECT_LT(o.omega_rad, 2.0 * kPi);
  EXPECT_GE(o.i_rad, 0.0);
  EXPECT_LE(o.i_rad, kPi);
}

TEST(Orbits, RoundTripsProgradeRetrogradePolarEccentric) {
  for (double e : {0.1, 0.5, 0.95})
    for (double i : {0.3, 1.2, kPi / 2, 2.14, 3.0})
      for (double f : {0.0, 1.0, 3.5}) round_trip({e, i, 0.7, 2.1, f});
}

TEST(Orbits, RoundTripsEquatorialPrograde) {
  // i = 0: Omega is set to 0 and the longitude of periapsis Omega + omega goes to omega.
  round_trip({0.4, 0.0, 0.0, 1.3, 0.6});
  round_trip({0.4, 0.0, 0.5, 1.3, 0.6});
}

TEST(Orbits, RoundTripsEquatorialRetrograde) {
  // i = pi: omega is measured from x in the direction of motion; longitude = omega - Omega.
  round_trip({0.4, kPi, 0.0, 1.3, 0.6});
  round_trip({0.4, kPi, 0.5, 1.3, 0.6});
}

TEST(Orbits, CircularOrbitsGiveArgumentOfLatitude) {
  const double mu = 1.0e8, q = 1.0e4;
  for (double i : {0.0, 0.4, kPi / 2, 2.5, kPi}) {
    const double Omega = 1.1, u = 2.4;
    const RelativeState st = state_from_elements(mu, q, 0.0, i, Omega, 0.0, u, Vec3::UnitZ());
    const OrbitalElements o = orbital_elements(mu, st.r_m, st.v_m_s, Vec3::UnitZ());
    EXPECT_TRUE(o.circular);
    EXPECT_NEAR(o.e, 0.0, kRoundTrip);
    EXPECT_NEAR(o.a_m / q, 1.0, kRoundTrip);
    EXPECT_EQ(o.omega_rad, 0.0);
    EXPECT_NEAR(angle_diff(o.i_rad, i), 0.0, kRoundTrip);
    // f = angle from the node (x when equatorial) to r in the sense of motion.
    const double expected = (i == 0.0) ? Omega + u : (i == kPi ? u - Omega : u);
    EXPECT_NEAR(angle_diff(o.f_rad, expected), 0.0, kRoundTrip) << i;
    EXPECT_NEAR(o.period_s / (2.0 * kPi * std::sqrt(q * q * q / mu)), 1.0, kRoundTrip);
  }
}

TEST(Orbits, ReferenceAxisRotatesInclination) {
  // An orbit in the world xy plane has i = 90 deg against the x axis and i = 0 against z.
  const double mu = 1.0e8;
  const Vec3 r(1.0e4, 0.0, 0.0), v(0.0, 100.0, 0.0);
  EXPECT_NEAR(orbital_elements(mu, r, v, Vec3::UnitZ()).i_rad, 0.0, kRoundTrip);
  EXPECT_NEAR(orbital_elements(mu, r, v, Vec3(-2.0, 0.0, 0.0)).i_rad, kPi / 2, kRoundTrip);
  EXPECT_NEAR(orbital_elements(mu, r, v, Vec3(0.0, 0.0, -1.0)).i_rad, kPi, kRoundTrip);
  // Round trip about a tilted axis.
  round_trip({0.3, 0.8, 0.4, 1.9, 2.2}, Vec3(1.0, -2.0, 0.5));
}

TEST(Orbits, HyperbolicOrbit) {
  for (double e : {1.2, 3.0}) round_trip({e, 0.6, 0.5, 1.0, 0.8});
  const double mu = 1.0e8, q = 1.0e4;
  const RelativeState st = state_from_elements(mu, q, 2.0, 0.3, 0.0, 0.0, 0.5, Vec3::UnitZ());
  const OrbitalElements o = orbital_elements(mu, st.r_m, st.v_m_s, Vec3::UnitZ());
  EXPECT_TRUE(o.hyperbolic);
  EXPECT_LT(o.a_m, 0.0);
  EXPECT_GT(o.specific_energy_J_kg, 0.0);
  EXPECT_TRUE(std::isinf(o.period_s));
  EXPECT_TRUE(std::isinf(o.apoapsis_m));
  EXPECT_THROW(state_from_elements(mu, q, 2.0, 0.3, 0.0, 0.0, 2.2, Vec3::UnitZ()), Error);  // beyond asymptote
}

TEST(Orbits, ParabolicOrbitHasInfiniteAAndExactPeriapsis) {
  const double mu = 1.0e8, q = 1.0e4;
  const RelativeState st = state_from_elements(mu, q, 1.0, 0.4, 0.3, 0.2, 1.0, Vec3::UnitZ());
  const OrbitalElements o = orbital_elements(mu, st.r_m, st.v_m_s, Vec3::UnitZ());
  EXPECT_TRUE(o.parabolic);
  EXPECT_FALSE(o.hyperbolic);
  EXPECT_GT(std::abs(o.a_m), 1e6 * q);  // rounding leaves a tiny energy: |a| is huge, not inf
  // Energy exactly 0 (mu = 4, r = 8, v = 1): a = +inf, unbound, infinite period.
  const OrbitalElements z = orbital_elements(4.0, Vec3(8, 0, 0), Vec3(0, 1, 0), Vec3::UnitZ());
  EXPECT_EQ(z.specific_energy_J_kg, 0.0);
  EXPECT_TRUE(std::isinf(z.a_m) && z.a_m > 0.0);
  EXPECT_TRUE(std::isinf(z.period_s));
  EXPECT_EQ(z.periapsis_m, 8.0);  // h^2 / (mu (1 + e)) = 64 / 8
  EXPECT_EQ(z.e, 1.0);
  EXPECT_NEAR(o.e, 1.0, kRoundTrip);
  EXPECT_NEAR(o.periapsis_m / q, 1.0, kRoundTrip);
  EXPECT_NEAR(angle_diff(o.omega_rad, 0.2), 0.0, 1e-10);
}

TEST(Orbits, RadialOrbitHasNoNaN) {
  const double mu = 1.0e8;
  const OrbitalElements o = orbital_elements(mu, Vec3(3.0e3, 4.0e3, 0.0), Vec3(-3.0, -4.0, 0.0),
                                             Vec3::UnitZ());
  EXPECT_TRUE(o.radial);
  EXPECT_EQ(o.i_rad, 0.0);
  EXPECT_EQ(o.Omega_rad, 0.0);
  EXPECT_EQ(o.periapsis_m, 0.0);        // falls straight in
  EXPECT_NEAR(o.e, 1.0, 1e-12);         // a degenerate ellipse
  EXPECT_EQ(o.f_rad, kPi);              // moving inwards
  // a from vis-viva: 1/a = 2/r - v^2/mu.
  EXPECT_NEAR(o.a_m, 1.0 / (2.0 / 5.0e3 - 25.0 / mu), 1e-9 * o.a_m);
  for (double x : {o.a_m, o.e, o.i_rad, o.Omega_rad, o.omega_rad, o.f_rad, o.period_s})
    EXPECT_FALSE(std::isnan(x));
}

TEST(Orbits, CoincidentAndMasslessAreFlagged) {
  const OrbitalElements c = orbital_elements(1.0, Vec3::Zero(), Vec3(1, 0, 0), Vec3::UnitZ());
  EXPECT_EQ(c.status, OrbitStatus::coincident);
  EXPECT_TRUE(std::isnan(c.a_m));
  const OrbitalElements m = orbital_elements(0.0, Vec3(1, 0, 0), Vec3(0, 1, 0), Vec3::UnitZ());
  EXPECT_EQ(m.status, OrbitStatus::massless);
  EXPECT_THROW(orbital_elements(1.0, Vec3(1, 0, 0), Vec3(0, 1, 0), Vec3::Zero()), Error);
}

TEST(Orbits, ThousandKmBinaryOneAuFromOriginKeepsRelativeAccuracy) {
  // Bodies stored in metres at ~1 AU: the relative vector is formed by subtraction,
  // whose rounding (ulp(1 AU) ~ 3e-5 m) is ~3e-11 of a 1000 km orbit: 1e-9 holds.
  constexpr double kFarField = 1e-9;
  const double mu = 6.67430e-11 * 2.0e18, q = 6.0e5, e = 0.4;
  const RelativeState st = state_from_elements(mu, q, e, 0.5, 1.0, 2.0, 0.7, Vec3::UnitZ());
  const Vec3 x1(units::AU_m, 0.3 * units::AU_m, 1.0e7), v1(-8.9e3, 2.98e4, 1.0);
  const Vec3 x2 = x1 + st.r_m, v2 = v1 + st.v_m_s;
  const OrbitalElements o = orbital_elements(mu, x2 - x1, v2 - v1, Vec3::UnitZ());
  EXPECT_NEAR(o.a_m / (q / (1.0 - e)), 1.0, kFarField);
  EXPECT_NEAR(o.e, e, kFarField);
  EXPECT_NEAR(o.i_rad, 0.5, kFarField);
}

TEST(Orbits, AngleHelpers) {
  EXPECT_EQ(wrap_two_pi(-1e-300), 0.0);
  EXPECT_NEAR(wrap_two_pi(-0.5), 2.0 * kPi - 0.5, 1e-15);
  EXPECT_NEAR(angle_between_rad(Vec3(1, 0, 0), Vec3(-1, 1e-9, 0)), kPi - 1e-9, 1e-15);
  EXPECT_EQ(angle_between_rad(Vec3::Zero(), Vec3(1, 0, 0)), 0.0);
}

}  // namespace
}  // namespace cairn
