// Second-order collision observables of the default "trapezoid" contact scheme (issue 11;
// ctest label "stiff"): the normal restitution within 1 % relative for every eps_n > 0, at
// 10 steps per collision and every exit phase, over the eps_n, k_t and dt range the dt check
// accepts; the peak overlap within 1 % at 10 steps for every eps_n (with the leapfrog's
// amplitude error corrected at the contact's ends); the no-slip tangential restitution
// within 1 % of the closed form at 20 steps for eps_t >= 0.5. Targets: the
// damped-oscillator closed forms (integrator/SSDEM.md sec. 2, 7), written independently in
// contact_testing.hpp. Derivation of the scheme and what is guaranteed: SSDEM.md sec. 5.4.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <vector>
#include <algorithm>

#include "contact_testing.hpp"
#include "core/error.hpp"
#include "integrator/contacts.hpp"

using namespace cairn;
using namespace cairn::testing;

namespace {

struct Collision {
  double restitution = 0.0;  // separating normal speed after / approach speed
  double max_overlap = 0.0;  // peak of the cubic through four samples around the largest, m
  double tangential = 0.0;   // contact-point tangential velocity after / before
  bool separated = false;
};

// Relative tangential velocity of the two spheres' material at the contact point.
double contact_point_vt(const Particles& p) {
  const Vec3 n = (p.position_m[1] - p.position_m[0]).normalized();
  const Vec3 u = p.velocity_m_s[1] - p.velocity_m_s[0] + p.radius_m[1] * n.cross(p.spin_rad_s[1]) +
                 p.radius_m[0] * n.cross(p.spin_rad_s[0]);
  return u.y();
}

// One collision of two spheres (masses m1, m2, radii r1, r2) at approach speed v0 with a
// tangential relative velocity vt (no slip: mu_s large), starting `phase` of a step
// before touching. Stops one step after the spheres are apart (no force then acts).
Collision collide(const ContactModel& model, double m1, double m2, double r1, double r2,
                  double v0, double vt, double h, double phase, ContactScheme scheme) {
  ContactModel mm = model;
  mm.scheme = scheme;
  Particles p = head_on_pair(m1, m2, r1, r2, v0, Vec3(0, vt, 0));
  p.position_m[1].x() += phase * v0 * h;
  KdkLoop loop(p, mm, h);
  const double vt0 = contact_point_vt(loop.p);
  loop.initial_forces();
  Collision out;
  bool touched = false;
  std::vector<double> overlaps;  // the samples of the contact
  const double tau = contact_time(mm.k_n, m1 * m2 / (m1 + m2), std::max(mm.eps_n, 1e-3));
  const int max_steps = static_cast<int>(20.0 * tau / h) + 100;
  for (int s = 0; s < max_steps; ++s) {
    loop.advance();
    const double gap = (loop.p.position_m[1] - loop.p.position_m[0]).norm() - (r1 + r2);
    if (gap < 0.0) overlaps.push_back(-gap);
    touched = touched || loop.stats.n_contacts > 0;
    if (touched && loop.stats.n_contacts == 0 && gap > 0.0) {
      loop.advance();
      out.separated = true;
      break;
    }
  }
  out.max_overlap = sampled_peak(overlaps);
  const Vec3 n = (loop.p.position_m[1] - loop.p.position_m[0]).normalized();
  out.restitution = (loop.p.velocity_m_s[1] - loop.p.velocity_m_s[0]).dot(n) / v0;
  if (vt != 0.0) out.tangential = contact_point_vt(loop.p) / vt0;
  return out;
}

// Worst |eps_measured - eps_n| and |eps_measured / eps_n - 1| over `phases` entry phases
// (the exit phase follows).
struct RestitutionError {
  double absolute = 0.0, relative = 0.0;
};
RestitutionError worst_restitution_errors(const ContactModel& model, double m1, double m2, double r1,
                                          double r2, double v0, double vt, double h, int phases,
                                          ContactScheme scheme) {
  RestitutionError worst;
  // Phases q / phases and (q + 1/2) / phases: the contact also begins right at a force time.
  for (int q = 0; q < 2 * phases; ++q) {
    const Collision c = collide(model, m1, m2, r1, r2, v0, vt, h, 0.5 * q / phases, scheme);
    // At eps_n = 0 (critical damping) the pair ends at rest against each other.
    if (model.eps_n > 0.0) {
      EXPECT_TRUE(c.separated);
    }
    worst.absolute = std::max(worst.absolute, std::abs(c.restitution - model.eps_n));
    if (model.eps_n > 0.0)
      worst.relative = std::max(worst.relative, std::abs(c.restitution / model.eps_n - 1.0));
  }
  return worst;
}
double worst_restitution_error(const ContactModel& model, double m1, double m2, double r1,
                               double r2, double v0, double vt, double h, int phases,
                               ContactScheme scheme) {
  return worst_restitution_errors(model, m1, m2, r1, r2, v0, vt, h, phases, scheme).relative;
}

}  // namespace

// Head-on, equal spheres, eps_n over [0, 1], steps per collision 10 (the floor the dt check
// accepts), the paper's 10.37 and 20 and 33, 32 entry phases each: within 1 % relative for
// every eps_n > 0 and every phase, 0.01 absolute at 0 (SSDEM.md sec. 5.4). Measured
// 2026-12-15 at 10 steps: 0.89 % at eps_n = 0.001, 0.47 % at 0.05, 0.28 % at 0.1, <= 0.14 %
// from 0.2. Without the restitution-fitted dashpot and the exact exit area (item 5) it was
// 8.9 % at 0.05 and 2.0 % at 0.1 (the trapezoidal rule's extra damping per contact, and the
// exit series where the contact leaves just after the next force time). The "pkdgrav"
// scheme misses it (up to ~10 % at 0.5), so the test fails on the pre-issue code.
TEST(ContactStiffAccuracy, RestitutionWithinOnePercentForEveryExitPhase) {
  const double m = 1.0, r = 1.0, k = 1.0e4, v0 = 0.1, mu = 0.5;
  for (double eps : {0.0, 0.001, 0.01, 0.05, 0.1, 0.2, 0.5, 0.8, 0.95, 1.0}) {
    const ContactModel model = simple_model(k, eps);
    for (double steps : {10.0, 10.37, 20.0, 33.3}) {
      const double h = contact_time(k, mu, std::max(eps, std::exp(-kPi))) / steps;
      const RestitutionError worst =
          worst_restitution_errors(model, m, m, r, r, v0, 0.0, h, 32, ContactScheme::trapezoid);
      std::printf("eps_n %.3f, %.2f steps per collision: worst |eps error| %.5f absolute, %.4f relative\n",
                  eps, steps, worst.absolute, worst.relative);
      EXPECT_LE(worst.absolute, 0.01) << "eps_n " << eps << " steps " << steps;
      if (eps > 0.0) {
        EXPECT_LE(worst.relative, 0.01) << "eps_n " << eps << " steps " << steps;
      }
    }
  }
  const double h = contact_time(k, mu, 0.5) / 9.91;  // the paper's dt = 4.7 s
  EXPECT_GT(worst_restitution_error(simple_model(k, 0.5), m, m, r, r, v0, 0.0, h, 32,
                                    ContactScheme::pkdgrav),
            0.03);
}

// Unequal spheres (masses 1:8, radii 1:2) and oblique sticking collisions with friction on
// (k_t / k_n = 2/7, 1 and 10 at steps the dt check accepts for them): the normal restitution
// does not depend on the tangential spring, within 1 % for every phase.
TEST(ContactStiffAccuracy, RestitutionWithinOnePercentUnequalAndOblique) {
  const double k = 1.0e4, v0 = 0.1;
  for (double eps : {0.2, 0.5, 0.9}) {
    const ContactModel model = simple_model(k, eps);
    const double mu = 8.0 / 9.0;
    const double h = contact_time(k, mu, eps) / 10.0;
    EXPECT_LE(worst_restitution_error(model, 1.0, 8.0, 1.0, 2.0, v0, 0.0, h, 16,
                                      ContactScheme::trapezoid),
              0.01)
        << eps;
  }
  for (double kt : {2.0 / 7.0, 1.0, 10.0}) {
    for (double eps : {0.2, 0.5, 0.9}) {
      ContactModel model = simple_model(k, eps, 1.0e6, 0.5, 0.1, 0.1, 0.5);
      model.k_t = kt * k;
      const double mu = 0.5;
      ContactParams params;
      params.k_n = k;
      params.eps_n = eps;
      params.eps_t = 0.5;
      params.mu_s = 1.0e6;
      params.mu_r = params.mu_t = 0.1;
      params.k_t_over_k_n = kt;
      Particles pair = head_on_pair(1.0, 1.0, 1.0, 1.0, v0);
      const ContactModel checked = make_contact_model(params, pair);
      // The largest step both checks accept (tau / 10 and the stability bound).
      const double h = std::min(checked.collision_time_s / 10.0, checked.stable_step_s);
      ASSERT_NO_THROW(choose_timestep_s(params, checked, h));
      EXPECT_LE(worst_restitution_error(model, 1.0, 1.0, 1.0, 1.0, v0, 0.3 * v0, h, 16,
                                        ContactScheme::trapezoid),
                0.01)
          << "eps " << eps << " k_t/k_n " << kt << " mu " << mu;
    }
  }
}

// Peak overlap (sampled_peak) against the closed form, every phase, at the steps the dt
// check accepts: h = tau_res / steps, with tau_res the collision time at max(eps_n, e^-pi),
// the dt check's resolution time (SSDEM.md sec. 6). Within 1 % at 10 steps for every eps_n
// down to 0, and from the fewer steps steps_for_peak_overlap_within_one_percent names (the
// amplitude corrector with the entry on the oscillator's path, SSDEM.md sec. 5.4 item 4).
// Measured 2026-12-15 at 10 steps: 0.37 % at eps_n = 0, 0.19 % at 0.01, <= 0.08 % from 0.05;
// at 9 steps 0.62 % at 0; at 5 steps 7.2 % at 0, 3.0 % at 0.1, <= 0.4 % from 0.2. Before the entry factor took the
// path's first sample into account (the force-time factor for every phase): 1.7 % at 0 and
// 1.4 % at 0.01 with this estimator (2.9 % and 2.3 % with the parabola); with the undamped
// factor 3.7 % at 0; before the entry was moved onto the path 27 %.
TEST(ContactStiffAccuracy, PeakOverlapWithinOnePercentAtTenSteps) {
  const double m = 1.0, r = 1.0, k = 1.0e4, v0 = 0.1, mu = 0.5, w0 = std::sqrt(k / mu);
  for (double steps : {5.0, 6.0, 7.0, 8.0, 9.0, 9.5, 9.9, 10.0, 14.0, 20.0})
    for (double eps : {0.0, 0.01, 0.03, 0.05, 0.1, 0.15, 0.2, 0.3, 0.5, 0.9, 1.0}) {
      const double h = contact_time(k, mu, std::max(eps, std::exp(-kPi))) / steps;
      // The oscillator's peak, x'' = -w0^2 x - 2 zeta w0 x' from x = 0, x' = v0: the
      // under-damped closed form, or v0 / (w0 e) at critical damping (eps_n = 0).
      const double x_peak = eps > 0.0 ? peak_overlap(k, mu, eps, v0) : v0 / (w0 * std::exp(1.0));
      double worst = 0.0;
      for (int q = 0; q < 16; ++q) {
        const Collision c =
            collide(simple_model(k, eps), m, m, r, r, v0, 0.0, h, (q + 0.5) / 16, ContactScheme::trapezoid);
        worst = std::max(worst, std::abs(c.max_overlap / x_peak - 1.0));
      }
      std::printf("%.1f steps, eps_n %.2f: worst peak overlap error %.4f\n", steps, eps, worst);
      if (steps >= 10.0) {
        EXPECT_LE(worst, 0.01) << eps << " " << steps;
      }
      if (steps >= steps_for_peak_overlap_within_one_percent(eps)) {
        EXPECT_LE(worst, 0.01) << eps << " " << steps << " (the threshold the run-start warning names)";
      }
    }
}

// The corrector's target (SSDEM.md sec. 5.4): at eps_n = 1 the leapfrog's samples lie on
// A sin(theta n), theta = 2 asin(W / 2), W = omega h, with v_{n+1/2}^2 + omega^2 x_n x_{n+1}
// = (A omega cos(theta / 2))^2 conserved; entered at the true speed v0 the peak would be
// too large by 1 / cos(theta / 2) - 1 (1.26 % at 10 steps, for every phase: the scheme's
// amplitude, measured so before the corrector, not the sampling). Scaled by cos(theta / 2)
// at the entry the peak overlap is exact up to the sampling error (< 0.1 %).
TEST(ContactStiffAccuracy, PeakOverlapAtEpsOneHasNoLeapfrogAmplitudeError) {
  const double m = 1.0, r = 1.0, k = 1.0e4, v0 = 0.1, mu = 0.5;
  const double h = contact_time(k, mu, 1.0) / 10.0;
  const double w = std::sqrt(k / mu) * h, theta = 2.0 * std::asin(0.5 * w);
  const double amplitude_error = 1.0 / std::cos(0.5 * theta) - 1.0;
  ASSERT_GT(amplitude_error, 0.012);  // what the corrector removes
  for (int q = 0; q < 16; ++q) {
    const Collision c =
        collide(simple_model(k, 1.0), m, m, r, r, v0, 0.0, h, (q + 0.5) / 16, ContactScheme::trapezoid);
    EXPECT_LE(std::abs(c.max_overlap / peak_overlap(k, mu, 1.0, v0) - 1.0), 0.001) << q;
  }
}

// No-slip oblique impact (mu_s large, k_t = 2/7 k_n): the contact-point tangential velocity
// after / before within 1 % of the tangential oscillator's closed form over the normal
// contact time (Schwartz et al. 2012 eq. 35: omega_t^2 = 3.5 k_t / mu, gamma_t = 1.75
// C_t / mu for equal solid spheres) at 20 steps per collision, every one of 32 phases, for
// eps_t >= 0.5, and within 0.005 absolute below. As for eps_n (SSDEM.md sec. 5.4), the
// interior's second-order error is ~0.002-0.004 absolute at small eps_t, so relative to a
// small restitution it grows (measured 2026-12-15: 1.5 % at eps_t = 0.3, 3.1-5.2 % at 0.1,
// 7-12 % of 0.033-0.037 at 0.0, at most 0.0040 absolute; at eps_t >= 0.5 at most 0.72 %).
// Before the friction impulses over cut kick intervals and the entry on the tangential
// oscillator's path (SSDEM.md sec. 5.4) the worst phases, where a contact begins or ends
// right at a force time, were off by 1.1-1.5 % at eps_t >= 0.5, up to 0.012 absolute.
TEST(ContactStiffAccuracy, TangentialRestitutionWithinOnePercentAtTwentySteps) {
  const double m = 1.0, r = 1.0, k = 1.0e4, v0 = 0.1, mu = 0.5;
  for (double eps_n : {0.2, 0.5, 0.8, 1.0})
    for (double eps_t : {0.0, 0.1, 0.3, 0.5, 0.8, 1.0}) {
      const ContactModel model = simple_model(k, eps_n, 1.0e6, eps_t);
      const double tau = contact_time(k, mu, eps_n), k_t = 2.0 / 7.0 * k;
      const double c_t = 2.0 * zeta_of(eps_t) * std::sqrt(k_t * mu);
      const double w0 = std::sqrt(3.5 * k_t / mu), g = 1.75 * c_t / mu;
      // u(tau) / u(0) of u'' + 2 g u' + w0^2 u = 0, u'(0) = -2 g u(0) (the dashpot acts at once):
      // under- or over-damped (eps_t = 0.1 is over-damped for the tangential mode).
      const double d = std::sqrt(std::abs(w0 * w0 - g * g));
      const double target = g < w0 ? std::exp(-g * tau) * (std::cos(d * tau) - g / d * std::sin(d * tau))
                                   : std::exp(-g * tau) * (std::cosh(d * tau) - g / d * std::sinh(d * tau));
      ASSERT_TRUE(std::isfinite(target));
      double worst = 0.0;
      for (int q = 0; q < 32; ++q) {
        const Collision c = collide(model, m, m, r, r, v0, 0.2 * v0, tau / 20.0, q / 32.0, ContactScheme::trapezoid);
        worst = std::max(worst, std::abs(c.tangential / target - 1.0));
      }
      std::printf("eps_n %.1f eps_t %.1f: tangential restitution %.4f, worst error over 32 phases %.4f (abs %.4f)\n", eps_n,
                  eps_t, target, worst, worst * std::abs(target));
      if (eps_t >= 0.5)
        EXPECT_LE(worst, 0.01) << "eps_n " << eps_n << " eps_t " << eps_t;
      else
        EXPECT_LE(worst * std::abs(target), 0.005) << "eps_n " << eps_n << " eps_t " << eps_t;
    }
}

// Unequal radii 1:2 (masses 1:8): a pressed pair with a tangential slip slides, sticks and
// then rolls on each other. The friction impulse J that ends the slip follows from the
// contact-point inverse mass w = 1/m1 + 1/m2 + l1^2/I1 + l2^2/I2 with the lever arms to the
// intersection circle (SSDEM.md eq. 1.2): J = m_slip0 / w, so each sphere's final velocity
// and spin are closed forms (normal load along x, slip along y).
TEST(ContactStiffAccuracy, UnequalRadiiOneToTwoEndRollingAtTheClosedForm) {
  const double r1 = 1.0, r2 = 2.0, m1 = 1.0, m2 = 8.0, k = 1.0e4, v_slip = 0.02;
  const double load = 5.0;  // N, pressing the pair together (x_eq = load / k = 5e-4)
  for (ContactScheme scheme : {ContactScheme::trapezoid, ContactScheme::pkdgrav}) {
    ContactModel model = simple_model(k, 0.5, 0.5, 0.5, 0.0, 0.0, 0.5, scheme);
    model.slip_rule = SlipRule::coulomb;
    const double x_eq = load / k;
    Particles p;
    p.push_back(1, m1, r1, Vec3(0, 0, 0), Vec3(0, 0, 0));
    p.push_back(2, m2, r2, Vec3(r1 + r2 - x_eq, 0, 0), Vec3(0, v_slip, 0));
    const double mu = m1 * m2 / (m1 + m2);
    const double h = contact_time(k, mu, 0.5) / 40.0;
    // The load along the line of centres (the pair turns slowly once it rolls).
    KdkLoop loop(p, model, h, [&](const Particles& q, std::span<Vec3> acc) {
      const Vec3 line = (q.position_m[1] - q.position_m[0]).normalized();
      acc[0] += (load / q.mass_kg[0]) * line;
      acc[1] -= (load / q.mass_kg[1]) * line;
    });
    loop.initial_forces();
    for (int s = 0; s < 3000; ++s) loop.advance();  // sticks within ~200 steps
    // Lever arms to the intersection circle at the equilibrium distance.
    const double d = r1 + r2 - x_eq;
    const double l1 = (r1 * r1 - r2 * r2 + d * d) / (2 * d), l2 = d - l1;
    const double i1 = 0.4 * m1 * r1 * r1, i2 = 0.4 * m2 * r2 * r2;
    const double w = 1 / m1 + 1 / m2 + l1 * l1 / i1 + l2 * l2 / i2;
    const double j = v_slip / w;  // the impulse on sphere 1 along +y (sphere 2 gets -j)
    const Vec3 n = (loop.p.position_m[1] - loop.p.position_m[0]).normalized();
    // (The pair has turned by ~1e-2 rad: velocities compared to 2 %, spins to 1 %.)
    EXPECT_NEAR(loop.p.velocity_m_s[0].y(), j / m1, 2e-2 * j / m1);
    EXPECT_NEAR(loop.p.velocity_m_s[1].y(), v_slip - j / m2, 2e-2 * v_slip);
    // Torques l_i n x F on both (sphere 2's arm -l2 n and force -F): l_i j along z.
    EXPECT_NEAR(loop.p.spin_rad_s[0].z(), l1 * j / i1, 1e-2 * l1 * j / i1);
    EXPECT_NEAR(loop.p.spin_rad_s[1].z(), l2 * j / i2, 1e-2 * l2 * j / i2);
    // Rolling without slip at the end: the contact-point velocity vanishes.
    const Vec3 u = loop.p.velocity_m_s[1] - loop.p.velocity_m_s[0] +
                   l2 * n.cross(loop.p.spin_rad_s[1]) + l1 * n.cross(loop.p.spin_rad_s[0]);
    EXPECT_LT((u - u.dot(n) * n).norm(), 1e-3 * v_slip) << static_cast<int>(scheme);
  }
}

// prepare_step (SSDEM.md sec. 5.4): a contact that began d ago on the drift is moved apart
// onto the damped oscillator's path, x = (v0 / w1) e^(-gamma d) sin(w1 d) (head-on, every
// eps_n down to critical damping: then x = v0 d e^(-w0 d)); an oblique one keeps the total
// momentum and angular momentum to round-off; a pair already in contact one step back and
// the pkdgrav scheme are not moved.
TEST(ContactEntry, PrepareStepMovesANewContactOntoTheOscillatorsPath) {
  const double m = 1.0, r = 1.0, k = 1.0e4, v0 = 0.1, mu = 0.5, w0 = std::sqrt(k / mu);
  const double h = contact_time(k, mu, 0.5) / 10.0;
  for (double eps : {0.0, 0.05, 0.5, 1.0})
    for (double age : {0.1, 0.5, 1.0}) {
      const double d = age * h;
      Particles p = head_on_pair(m, m, r, r, v0);
      p.position_m[1].x() = 2.0 * r - v0 * d;  // touched d ago at the approach speed v0
      ContactSolver solver(simple_model(k, eps));
      solver.prepare_step(p, h);
      const double z = zeta_of(eps), gamma = z * w0, w1 = w0 * std::sqrt(std::max(0.0, 1.0 - z * z));
      const double x_path = z < 1.0 ? v0 / w1 * std::exp(-gamma * d) * std::sin(w1 * d) : v0 * d * std::exp(-w0 * d);
      const double x = 2.0 * r - (p.position_m[1] - p.position_m[0]).norm();
      EXPECT_NEAR(x, x_path, 1e-9 * v0 * d) << eps << " " << age;
      EXPECT_LT(x, v0 * d);
      EXPECT_NEAR(p.position_m[0].x() + p.position_m[1].x(), 2.0 * r - v0 * d, 1e-12);  // centre of mass kept
    }
  // Oblique, unequal masses: momenta kept; the normal gap closes onto the path.
  Particles p = head_on_pair(1.0, 3.0, 1.0, 1.5, v0, Vec3(0.0, 0.4 * v0, 0.1 * v0));
  const Vec3 v_rel = p.velocity_m_s[1] - p.velocity_m_s[0];
  p.position_m[1] = Vec3(2.5, 0.0, 0.0) + 0.7 * h * v_rel;
  const Vec3 p0 = total_momentum(p), l0 = total_angular_momentum(p);
  const double gap0 = (p.position_m[1] - p.position_m[0]).norm();
  ContactSolver solver(simple_model(k, 0.2, 0.5, 0.5));
  solver.prepare_step(p, h);
  EXPECT_GT((p.position_m[1] - p.position_m[0]).norm(), gap0);
  EXPECT_LT((total_momentum(p) - p0).norm(), 1e-15 * v0 * 4.0);
  EXPECT_LT((total_angular_momentum(p) - l0).norm(), 1e-13 * l0.norm() + 1e-15);
  // Already overlapping one step back: not new, not moved. The pkdgrav scheme: not moved.
  Particles q = head_on_pair(m, m, r, r, v0);
  q.position_m[1].x() = 2.0 * r - 2.0 * v0 * h;
  const Particles q0 = q;
  ContactSolver(simple_model(k, 0.5)).prepare_step(q, h);
  EXPECT_EQ(q.position_m, q0.position_m);
  q.position_m[1].x() = 2.0 * r - 0.5 * v0 * h;
  const Particles q1 = q;
  ContactModel pkd = simple_model(k, 0.5);
  pkd.scheme = ContactScheme::pkdgrav;
  ContactSolver(pkd).prepare_step(q, h);
  EXPECT_EQ(q.position_m, q1.position_m);
  EXPECT_EQ(q.velocity_m_s, q1.velocity_m_s);
}
