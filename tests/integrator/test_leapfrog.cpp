// KDK leapfrog (integrator/leapfrog.hpp) against closed forms: Kepler orbits and
// Hill's equations (epicycles, Jacobi integral).
#include <cmath>
#include <cstdio>
#include <vector>

#include <gtest/gtest.h>

#ifdef _OPENMP
#include <omp.h>
#endif

#include "core/particles.hpp"
#include "core/units.hpp"
#include "integrator/initial_conditions.hpp"
#include "integrator/leapfrog.hpp"
#include "stepper_testing.hpp"

namespace cairn {
namespace {

constexpr double G = units::G_SI;

// Two-body runs take tens of thousands of tiny force evaluations; on a busy machine the
// OpenMP fork/join of every call costs more than the work, so these tests run on one
// thread (thread independence is tested in test_simulation).
void use_one_thread() {
#ifdef _OPENMP
  omp_set_num_threads(1);
#endif
}

// Two point-like spheres (radii far below the periapsis, so gravity is unsoftened).
struct TwoBody {
  double m1 = 1.0e20, m2 = 3.0e19;   // kg
  double a = 1.0e6, e = 0.3;         // relative orbit, m
  double mu() const { return G * (m1 + m2); }
  double period() const { return 2.0 * units::pi * std::sqrt(a * a * a / mu()); }  // Kepler III
  double periapsis() const { return a * (1.0 - e); }
  // Vis-viva at periapsis.
  double v_periapsis() const { return std::sqrt(mu() * (1.0 + e) / (a * (1.0 - e))); }
  double omega_max() const { return v_periapsis() / periapsis(); }

  Particles particles() const {
    Particles p;
    // Relative vector m1 -> m2 along +x at periapsis, velocity +y; barycentre at rest at 0.
    const double rp = periapsis(), vp = v_periapsis(), mt = m1 + m2;
    p.push_back(0, m1, 1.0, Vec3(-m2 / mt * rp, 0, 0), Vec3(0, -m2 / mt * vp, 0));
    p.push_back(1, m2, 1.0, Vec3(m1 / mt * rp, 0, 0), Vec3(0, m1 / mt * vp, 0));
    return p;
  }
  double energy(const Particles& p) const {
    const double r = (p.position_m[1] - p.position_m[0]).norm();
    return 0.5 * m1 * p.velocity_m_s[0].squaredNorm() + 0.5 * m2 * p.velocity_m_s[1].squaredNorm() -
           G * m1 * m2 / r;
  }
};

Stepper gravity_stepper(double dt) { return test::direct_gravity_stepper(dt); }

// Max |dE/E| over each tenth of the run, and the y = 0 upward crossings of the relative orbit.
struct KeplerRun {
  std::vector<double> max_error_per_tenth;
  std::vector<double> crossing_times;
};

KeplerRun run_kepler(const TwoBody& tb, int steps_per_period, int n_periods) {
  const double h = tb.period() / steps_per_period;
  Particles p = tb.particles();
  const double e0 = tb.energy(p);
  Stepper s = gravity_stepper(h);
  s.compute_initial_accelerations(p, 0, false);
  KeplerRun out;
  out.max_error_per_tenth.assign(10, 0.0);
  const long n_steps = static_cast<long>(steps_per_period) * n_periods;
  double y_prev = 0.0;
  for (long k = 0; k < n_steps; ++k) {
    s.advance(p, static_cast<std::uint64_t>(k), false);
    const double err = std::abs((tb.energy(p) - e0) / e0);
    auto& slot = out.max_error_per_tenth[static_cast<std::size_t>(10 * k / n_steps)];
    slot = std::max(slot, err);
    const Vec3 rel = p.position_m[1] - p.position_m[0];
    if (y_prev < 0.0 && rel.y() >= 0.0) {  // upward crossing of y = 0: linear interpolation
      const double frac = -y_prev / (rel.y() - y_prev);
      out.crossing_times.push_back((static_cast<double>(k) + frac) * h);
    }
    y_prev = rel.y();
  }
  return out;
}

TEST(Leapfrog, KeplerEnergyBoundedNonSecularAndPeriodMatchesOver100Periods) {
  use_one_thread();
  const TwoBody tb;
  const int steps_per_period = 300;
  const KeplerRun run = run_kepler(tb, steps_per_period, 100);
  const double h = tb.period() / steps_per_period;
  // The leapfrog's modified energy differs from H by O(h^2 |d2H|) with coefficient 1/24
  // (Hairer, Lubich & Wanner 2006, IX.8); (h omega_periapsis)^2 bounds it with ample room,
  // while a first-order slip (error ~ h omega) would exceed it by ~40x.
  const double kEnergyBound = std::pow(h * tb.omega_max(), 2);
  double overall = 0.0;
  for (double e : run.max_error_per_tenth) overall = std::max(overall, e);
  std::printf("Kepler, 300 steps/period, 100 periods: max |dE/E| = %.3g (bound %.3g); first/last tenth %.3g / %.3g\n",
              overall, kEnergyBound, run.max_error_per_tenth[0], run.max_error_per_tenth[9]);
  EXPECT_LT(overall, kEnergyBound);
  EXPECT_GT(overall, 0.0);
  // Non-secular: the last tenth of the run is no worse than the first (a drift linear in
  // time would make it ~10x worse); 2 allows for sampling of the oscillation.
  constexpr double kNonSecularFactor = 2.0;
  EXPECT_LT(run.max_error_per_tenth[9], kNonSecularFactor * run.max_error_per_tenth[0]);

  // Period from 100 crossings against Kepler's third law; the leapfrog's phase error per
  // orbit is O((h omega)^2) as well.
  ASSERT_GE(run.crossing_times.size(), 99u);
  const double measured = (run.crossing_times.back() - run.crossing_times.front()) /
                          static_cast<double>(run.crossing_times.size() - 1);
  const double kPeriodRelTol = std::pow(h * tb.omega_max(), 2);
  std::printf("Kepler period: measured/expected - 1 = %.3g (tolerance %.3g)\n", measured / tb.period() - 1.0,
              kPeriodRelTol);
  EXPECT_NEAR(measured / tb.period(), 1.0, kPeriodRelTol);
}

TEST(Leapfrog, KeplerEnergyErrorIsSecondOrder) {
  use_one_thread();
  const TwoBody tb;
  const KeplerRun coarse = run_kepler(tb, 200, 5);
  const KeplerRun fine = run_kepler(tb, 400, 5);
  double ec = 0, ef = 0;
  for (double e : coarse.max_error_per_tenth) ec = std::max(ec, e);
  for (double e : fine.max_error_per_tenth) ef = std::max(ef, e);
  std::printf("Kepler energy error 200 vs 400 steps/period: %.3g / %.3g = %.3f\n", ec, ef, ec / ef);
  // Halving h divides a second-order error by 4; first order would give 2.
  EXPECT_GT(ec / ef, 3.5);
  EXPECT_LT(ec / ef, 4.5);
}

TEST(Leapfrog, SpinsAreKickedLikeVelocities) {
  // Without forces everything drifts: x = x0 + v t exactly up to round-off, spin constant.
  StepperOptions o;
  o.dt_s = 0.5;
  Stepper s(o);
  Particles p;
  p.push_back(7, 1.0, 1.0, Vec3(1, 2, 3), Vec3(0.25, -0.5, 1.0), Vec3(0.1, 0.2, 0.3));
  s.compute_initial_accelerations(p, 0, false);
  for (std::uint64_t k = 0; k < 8; ++k) s.advance(p, k, false);
  // Binary fractions: the drift is exact in floating point.
  EXPECT_EQ(p.position_m[0], Vec3(1 + 0.25 * 4, 2 - 0.5 * 4, 3 + 1.0 * 4));
  EXPECT_EQ(p.spin_rad_s[0], Vec3(0.1, 0.2, 0.3));
  EXPECT_EQ(s.acceleration_m_s2()[0], Vec3::Zero());
}

// Hill's equations without self-gravity: x = 4x0 - 3x0 cos(Wt), y = -6 W x0 t + 6 x0 sin(Wt),
// z = z0 cos(Wt) for a particle released at rest at (x0, 0, z0) (integrate y'' + 2Wx' = 0
// once, substitute into the x equation: x'' + W^2 x = 4 W^2 x0).
double epicycle_error(int steps_per_period) {
  const double omega = orbital_frequency_rad_s(G, units::AU_m);
  const double period = 2.0 * units::pi / omega;
  StepperOptions o;
  o.dt_s = period / steps_per_period;
  o.hill_frequency_rad_s = omega;
  Stepper s(o);
  const double x0 = 1000.0, z0 = 500.0;
  Particles p;
  p.push_back(0, 1.0, 1.0, Vec3(x0, 0, z0), Vec3::Zero());
  s.compute_initial_accelerations(p, 0, false);
  double worst = 0.0;
  for (int k = 0; k < steps_per_period; ++k) {
    s.advance(p, static_cast<std::uint64_t>(k), false);
    const double t = (k + 1) * o.dt_s;
    const Vec3 exact(4 * x0 - 3 * x0 * std::cos(omega * t),
                     -6 * omega * x0 * t + 6 * x0 * std::sin(omega * t), z0 * std::cos(omega * t));
    worst = std::max(worst, (p.position_m[0] - exact).norm() / x0);
  }
  return worst;
}

TEST(HillFrame, EpicycleMatchesClosedFormAtSecondOrder) {
  const double coarse = epicycle_error(200);
  const double fine = epicycle_error(400);
  // Phase error of a second-order scheme over one orbit: ~ (W h)^2 W t x0 with W t = 2 pi
  // and the guiding-centre drift 6 W x0 t; (2 pi / 200)^2 * 2 pi * 12 bounds it.
  const double kCoarseBound = std::pow(2 * units::pi / 200, 2) * 2 * units::pi * 12;
  std::printf("epicycle: max position error / x0 = %.3g (200 steps), %.3g (400 steps), bound %.3g\n", coarse,
              fine, kCoarseBound);
  EXPECT_LT(coarse, kCoarseBound);
  EXPECT_GT(coarse / fine, 3.5);  // second order: 4
  EXPECT_LT(coarse / fine, 4.5);
}

TEST(HillFrame, JacobiIntegralOfABoundOrbitIsConservedWithoutDrift) {
  use_one_thread();
  // A test particle on a circular orbit at 0.2 R_Hill about the paper's cloud mass at 1 AU.
  const double M = 4.19e18, m = 1.0e6;
  const double omega = orbital_frequency_rad_s(G, units::AU_m);
  const double r = 0.2 * hill_radius_m(M, units::AU_m);
  const double v = std::sqrt(G * (M + m) / r);
  const double w_orbit = v / r;
  const double period = 2 * units::pi / w_orbit;
  StepperOptions o = test::direct_gravity_options(period / 200);
  o.hill_frequency_rad_s = omega;
  Stepper s(o);
  Particles p;
  p.push_back(0, M, 1.0e5, Vec3::Zero(), Vec3::Zero());
  // Prograde in the inertial frame is v_rot = v_inertial - W z x r.
  p.push_back(1, m, 1.0, Vec3(r, 0, 0), Vec3(0, v - omega * r, 0));
  // Jacobi integral of the pair, written out here independently of compute_diagnostics:
  // sum m (v^2/2 - 3/2 W^2 x^2 + 1/2 W^2 z^2) - G M m / d.
  const auto jacobi = [&](const Particles& q) {
    double c = -G * M * m / (q.position_m[1] - q.position_m[0]).norm();
    for (std::size_t i = 0; i < 2; ++i) {
      const Vec3& x = q.position_m[i];
      c += q.mass_kg[i] * (0.5 * q.velocity_m_s[i].squaredNorm() - 1.5 * omega * omega * x.x() * x.x() +
                           0.5 * omega * omega * x.z() * x.z());
    }
    return c;
  };
  const double c0 = jacobi(p);
  const double scale = G * M * m / (2 * r);  // |orbital energy| of the test particle
  s.compute_initial_accelerations(p, 0, false);
  const int n_steps = 200 * 10;  // ten orbits
  double early = 0, late = 0;
  for (int k = 0; k < n_steps; ++k) {
    s.advance(p, static_cast<std::uint64_t>(k), false);
    const double err = std::abs(jacobi(p) - c0) / scale;
    (k < n_steps / 10 ? early : late) = std::max(k < n_steps / 10 ? early : late, err);
  }
  // Second-order bound as for Kepler, (h w_orbit)^2; a first-order Coriolis or a
  // non-conservative split would drift past it within the 20 orbits.
  const double kJacobiBound = std::pow(o.dt_s * w_orbit, 2);
  std::printf("Jacobi: max error / |E_orbit| first orbit %.3g, last 9 orbits %.3g, bound %.3g\n", early, late,
              kJacobiBound);
  EXPECT_LT(std::max(early, late), kJacobiBound);
  // Non-secular: the remaining 9 orbits are no worse than the first (a linear drift would
  // make them ~10x worse; x2 for sampling of the oscillation).
  EXPECT_LT(late, 2.0 * early);
}

}  // namespace
}  // namespace cairn
