// Normal contact law: head-on collisions against the damped-oscillator closed
// forms (spec ssdem.md D1, D2), stiffness and timestep from observables,
// overlap monitoring and error messages.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>

#include "contact_testing.hpp"
#include "core/error.hpp"
#include "integrator/contacts.hpp"

using namespace cairn;
using namespace cairn::testing;

namespace {

struct HeadOn {
  double restitution = 0.0;   // -(relative normal velocity after) / v0
  double contact_time = 0.0;  // s, from interpolated gap zero crossings
  double max_overlap = 0.0;   // m
  double ke_ratio = 0.0;      // kinetic energy after / before
  bool separated = false;
};

// Runs a head-on collision at `steps` steps per (analytic) collision time. The tests in
// this file document the "pkdgrav" scheme's numerics (SSDEM.md sec. 5.1); the default
// scheme's are in test_contact_stiff.cpp.
HeadOn run_head_on(double m1, double m2, double r1, double r2, double k, double eps, double v0,
                   double steps, ContactScheme scheme = ContactScheme::pkdgrav) {
  const double mu = m1 * m2 / (m1 + m2);
  const double tau = contact_time(k, mu, eps);
  const double h = tau / steps;
  KdkLoop loop(head_on_pair(m1, m2, r1, r2, v0),
               simple_model(k, eps, 0.0, 1.0, 0.0, 0.0, 0.5, scheme), h);
  const double ke0 = kinetic_energy(loop.p);
  loop.initial_forces();
  HeadOn out;
  auto gap = [&] {
    return (loop.p.position_m[1] - loop.p.position_m[0]).norm() - (r1 + r2);
  };
  double t = 0.0, g_prev = gap(), t_in = -1.0, t_out = -1.0;
  const int max_steps = static_cast<int>(10 * steps) + 100;
  for (int s = 0; s < max_steps; ++s) {
    loop.advance();
    t += h;
    const double g = gap();
    out.max_overlap = std::max(out.max_overlap, -g);
    if (g_prev >= 0.0 && g < 0.0 && t_in < 0.0) t_in = t - h * g / (g - g_prev);
    if (g_prev < 0.0 && g >= 0.0 && t_in >= 0.0) {
      t_out = t - h * g / (g - g_prev);
      // Once apart, no force acts: one more step makes the velocities final.
      loop.advance();
      out.separated = true;
      break;
    }
    g_prev = g;
  }
  const Vec3 v_rel = loop.p.velocity_m_s[1] - loop.p.velocity_m_s[0];
  out.restitution = v_rel.x() / v0;
  out.contact_time = t_out - t_in;
  out.ke_ratio = kinetic_energy(loop.p) / ke0;
  return out;
}

// Cross-check of the closed forms by a fine RK4 integration of mu x'' = -k x - C x'.
struct Ode {
  double restitution, contact_time, max_overlap;
};
Ode integrate_oscillator(double k, double mu, double eps, double v0) {
  const double c = 2.0 * zeta_of(eps) * std::sqrt(k * mu);
  const double h = std::sqrt(mu / k) * 1e-4;
  double x = 0.0, v = v0, t = 0.0, x_max = 0.0;
  auto accel = [&](double xx, double vv) { return (-k * xx - c * vv) / mu; };
  while (true) {
    const double k1x = v, k1v = accel(x, v);
    const double k2x = v + 0.5 * h * k1v, k2v = accel(x + 0.5 * h * k1x, v + 0.5 * h * k1v);
    const double k3x = v + 0.5 * h * k2v, k3v = accel(x + 0.5 * h * k2x, v + 0.5 * h * k2v);
    const double k4x = v + h * k3v, k4v = accel(x + h * k3x, v + h * k3v);
    const double x_new = x + h / 6.0 * (k1x + 2 * k2x + 2 * k3x + k4x);
    const double v_new = v + h / 6.0 * (k1v + 2 * k2v + 2 * k3v + k4v);
    if (x_new < 0.0) {
      const double frac = x / (x - x_new);
      return {-(v + frac * (v_new - v)) / v0, t + frac * h, x_max};
    }
    x = x_new;
    v = v_new;
    t += h;
    x_max = std::max(x_max, x);
  }
}

}  // namespace

// The closed forms used as targets agree with a direct integration of the ODE.
TEST(ContactClosedForms, MatchFineIntegrationOfTheOscillator) {
  const double k = 3.0e4, mu = 0.7, v0 = 2.0;
  constexpr double kTol = 1e-6;  // RK4 at 1e-4 of 1/omega_0 plus linear crossing interpolation
  for (double eps : {0.2, 0.5, 0.8, 1.0}) {
    const Ode ode = integrate_oscillator(k, mu, eps, v0);
    EXPECT_NEAR(ode.restitution, eps, kTol) << eps;
    EXPECT_NEAR(ode.contact_time / contact_time(k, mu, eps), 1.0, kTol) << eps;
    EXPECT_NEAR(ode.max_overlap / peak_overlap(k, mu, eps, v0), 1.0, kTol) << eps;
    // The library's forms are the same functions.
    EXPECT_NEAR(collision_time_s(k, mu, eps) / ode.contact_time, 1.0, kTol);
    EXPECT_NEAR(max_overlap_m(k, mu, eps, v0) / ode.max_overlap, 1.0, kTol);
    EXPECT_NEAR(restitution_from_damping(k, mu, damping_per_sqrt_kg(k, eps) * std::sqrt(mu)), eps,
                1e-12);
  }
  // The spec's table (ssdem.md A4): tau sqrt(k/mu) and x_max omega_0 / v0 at eps = 0.5.
  EXPECT_NEAR(contact_time(1.0, 1.0, 0.5), 3.217, 5e-4);
  EXPECT_NEAR(peak_overlap(1.0, 1.0, 0.5, 1.0), 0.742, 5e-4);
  // eps -> 0 is critical damping, C = 2 sqrt(k mu); eps = 1 is undamped.
  EXPECT_DOUBLE_EQ(damping_per_sqrt_kg(4.0, 0.0), 4.0);
  EXPECT_DOUBLE_EQ(damping_per_sqrt_kg(4.0, 1.0), 0.0);
  EXPECT_NEAR(damping_per_sqrt_kg(4.0, 1e-12), 4.0, 0.05);
  EXPECT_NEAR(max_overlap_m(1.0, 1.0, 0.0, 1.0), std::exp(-1.0), 1e-15);
}

// The dashpot sees v_pred = v_n + h a_n, first order in h (spec B1), so the peak
// overlap is off by about gamma h = zeta omega_0 h (SSDEM.md sec. 5): bound it by
// kFirstOrderCoefficient gamma h and check that it halves with h.
constexpr double kFirstOrderCoefficient = 1.5;

double overlap_bound(double k, double mu, double eps, double h) {
  return kFirstOrderCoefficient * zeta_of(eps) * std::sqrt(k / mu) * h + 0.002;  // + discrete peak
}

// D1: equal spheres. 1% at 50 steps per collision (issue 5).
TEST(ContactHeadOn, RestitutionContactTimeAndOverlapAtFiftySteps) {
  const double m = 2.0, r = 0.5, k = 1.0e5, v0 = 0.3;
  constexpr double kTol = 0.01;
  for (double eps : {0.2, 0.5, 0.8}) {
    const HeadOn c = run_head_on(m, m, r, r, k, eps, v0, 50.0);
    ASSERT_TRUE(c.separated) << eps;
    const double mu = 0.5 * m;
    const double h = contact_time(k, mu, eps) / 50.0;
    EXPECT_NEAR(c.restitution / eps, 1.0, kTol) << eps;
    EXPECT_NEAR(c.contact_time / contact_time(k, mu, eps), 1.0, kTol) << eps;
    const double err50 = c.max_overlap / peak_overlap(k, mu, eps, v0) - 1.0;
    EXPECT_LT(std::abs(err50), overlap_bound(k, mu, eps, h)) << eps;
    const HeadOn fine = run_head_on(m, m, r, r, k, eps, v0, 100.0);
    const double err100 = fine.max_overlap / peak_overlap(k, mu, eps, v0) - 1.0;
    EXPECT_NEAR(err50 / err100, 2.0, 0.25) << eps;  // first order
  }
}

// The dashpot force C_n u is finite when the overlap reaches zero, so the step in which
// the contact ends carries an impulse error of up to about h/2 C_n u_exit either way,
// depending on where the exit falls between steps (SSDEM.md sec. 5). For a non-integer
// number of steps per collision, sweep the entry phase: the worst case is bounded by
// kExitPhaseCoefficient zeta omega_0 h (relative) and shrinks with h. At exactly 50 steps
// (above) exit and entry phases coincide and the error is second order.
constexpr double kExitPhaseCoefficient = 2.0;

double worst_phase_error(double eps, double steps) {
  const double m = 1.0, r = 1.0, k = 1.0e4, v0 = 1.0, mu = 0.5;
  const double h = contact_time(k, mu, eps) / steps;
  double worst = 0.0;
  for (int q = 0; q < 8; ++q) {
    Particles p = head_on_pair(m, m, r, r, v0);
    p.position_m[1].x() += q / 8.0 * v0 * h;
    KdkLoop loop(p, simple_model(k, eps, 0.0, 1.0, 0.0, 0.0, 0.5, ContactScheme::pkdgrav), h);
    loop.initial_forces();
    bool touched = false;
    for (int s = 0; s < 10 * steps; ++s) {
      loop.advance();
      touched = touched || loop.stats.n_contacts > 0;
      if (touched && loop.stats.n_contacts == 0) break;
    }
    const double e = (loop.p.velocity_m_s[1] - loop.p.velocity_m_s[0]).x() / v0;
    worst = std::max(worst, std::abs(e / eps - 1.0));
  }
  return worst;
}

TEST(ContactHeadOn, ExitPhaseErrorIsBoundedAndShrinks) {
  for (double eps : {0.2, 0.5, 0.8}) {
    const double mu = 0.5, k = 1.0e4;
    const double omega0 = std::sqrt(k / mu);
    const double h50 = contact_time(k, mu, eps) / 50.37;
    const double w50 = worst_phase_error(eps, 50.37), w200 = worst_phase_error(eps, 201.3);
    EXPECT_LT(w50, kExitPhaseCoefficient * zeta_of(eps) * omega0 * h50) << eps;
    EXPECT_LT(w200, 0.5 * w50) << eps;
    if (eps >= 0.8) {
      EXPECT_LT(w50, 0.01) << eps;  // the 1% target holds in every phase here
    }
  }
}

TEST(ContactHeadOn, ErrorShrinksWithTheStep) {
  const double m = 1.0, r = 1.0, k = 1.0e4, v0 = 0.5, eps = 0.5;
  double previous = 1e300;
  for (double steps : {10.0, 20.0, 50.0, 200.0}) {
    const HeadOn c = run_head_on(m, m, r, r, k, eps, v0, steps);
    const double error = std::abs(c.restitution - eps);
    EXPECT_LT(error, previous) << steps;
    previous = error;
  }
  // First order in h/tau (v_pred damping): at 200 steps well inside 0.5%.
  EXPECT_LT(previous / eps, 0.005);
}

// eps = 1: no dashpot; the leapfrog returns the kinetic energy (issue 5: 1e-4).
TEST(ContactHeadOn, ElasticCollisionReturnsKineticEnergy) {
  constexpr double kTol = 1e-4;
  const HeadOn c = run_head_on(1.0, 1.0, 1.0, 1.0, 1.0e4, 1.0, 0.5, 50.0);
  ASSERT_TRUE(c.separated);
  EXPECT_NEAR(c.ke_ratio, 1.0, kTol);
  EXPECT_NEAR(c.restitution, 1.0, kTol);
}

// D2: unequal masses and radii; the targets need the reduced mass (and the
// equal-mass guess m1/2 is measurably wrong, so the test can fail).
TEST(ContactHeadOn, UnequalMassesUseTheReducedMass) {
  const double m1 = 1.0, m2 = 9.0, r1 = 0.4, r2 = 1.1, k = 2.0e4, v0 = 0.2, eps = 0.4;
  constexpr double kTol = 0.01;
  const HeadOn c = run_head_on(m1, m2, r1, r2, k, eps, v0, 50.0);
  ASSERT_TRUE(c.separated);
  const double mu = m1 * m2 / (m1 + m2);
  EXPECT_NEAR(c.restitution / eps, 1.0, kTol);
  EXPECT_NEAR(c.contact_time / contact_time(k, mu, eps), 1.0, kTol);
  EXPECT_LT(std::abs(c.max_overlap / peak_overlap(k, mu, eps, v0) - 1.0),
            overlap_bound(k, mu, eps, contact_time(k, mu, eps) / 50.0));
  EXPECT_GT(std::abs(c.contact_time / contact_time(k, 0.5 * m1, eps) - 1.0), 10 * kTol);
}

// eps_n -> 0: critical damping, no NaN, no rebound.
TEST(ContactHeadOn, ZeroRestitutionIsCriticallyDamped) {
  const double m = 1.0, r = 1.0, k = 1.0e4, v0 = 0.5;
  const double mu = 0.5 * m;
  const double h = std::sqrt(mu / k) * std::sqrt(2.0) * kPi / 50.0;
  KdkLoop loop(head_on_pair(m, m, r, r, v0), simple_model(k, 0.0), h);
  loop.initial_forces();
  for (int s = 0; s < 2000; ++s) loop.advance();
  const Vec3 v_rel = loop.p.velocity_m_s[1] - loop.p.velocity_m_s[0];
  ASSERT_TRUE(v_rel.allFinite());
  // Critically damped x(t) = v0 t exp(-omega0 t): after 2000 steps (~64/omega0) the
  // relative speed is e^-60 of v0; the discrete system must at least not rebound.
  EXPECT_LT(std::abs(v_rel.x()), 1e-6 * v0);
  // A tiny eps gives a tiny measured restitution (first-order error ~ h/tau absolute).
  const HeadOn c = run_head_on(m, m, r, r, k, 1e-3, v0, 50.0);
  EXPECT_LT(std::abs(c.restitution - 1e-3), 0.01);
}

TEST(ContactModelSetup, StiffnessGivenDirectly) {
  Particles p = head_on_pair(3.0, 5.0, 1.0, 1.0, 0.0);
  p.push_back(7, 2.0, 0.5, Vec3(10, 0, 0), Vec3::Zero());
  ContactParams params;
  params.k_n = 7.0e3;
  params.eps_n = 0.3;
  const ContactModel m = make_contact_model(params, p);
  EXPECT_DOUBLE_EQ(m.k_n, 7.0e3);
  EXPECT_NEAR(m.k_t, 2.0e3, 1e-9);
  // Lightest pair: masses 2 and 3.
  const double mu = 2.0 * 3.0 / 5.0;
  EXPECT_NEAR(m.collision_time_s / contact_time(7.0e3, mu, 0.3), 1.0, 1e-12);
  EXPECT_TRUE(m.frictionless());
}

// k_n from max_overlap: the brute-force worst pair reaches exactly max_overlap.
TEST(ContactModelSetup, StiffnessFromMaxOverlapAtReferenceSpeed) {
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(0.5, 2.0);
  Particles p;
  for (int i = 0; i < 40; ++i) {
    const double r = u(rng);
    p.push_back(i, u(rng) * r * r * r, r, Vec3(10.0 * i, 0, 0), Vec3::Zero());
  }
  ContactParams params;
  params.max_overlap = 0.2;
  params.reference_speed_m_s = 3.0;
  params.eps_n = 0.5;
  const ContactModel m = make_contact_model(params, p);
  double worst = 0.0;
  for (std::size_t i = 0; i < p.size(); ++i)
    for (std::size_t j = i + 1; j < p.size(); ++j) {
      const double mu = p.mass_kg[i] * p.mass_kg[j] / (p.mass_kg[i] + p.mass_kg[j]);
      worst = std::max(worst, peak_overlap(m.k_n, mu, 0.5, 3.0) /
                                  std::min(p.radius_m[i], p.radius_m[j]));
    }
  EXPECT_NEAR(worst, 0.2, 1e-12);
}

// A simulated head-on collision at the reference speed peaks at max_overlap.
TEST(ContactModelSetup, DerivedStiffnessGivesTheTargetOverlapInACollision) {
  Particles p = head_on_pair(1.0, 1.0, 1.0, 1.0, 2.0);
  ContactParams params;
  params.max_overlap = 0.05;
  params.reference_speed_m_s = 2.0;
  params.eps_n = 0.8;
  const ContactModel m = make_contact_model(params, p);
  const HeadOn c = run_head_on(1.0, 1.0, 1.0, 1.0, m.k_n, 0.8, 2.0, 100.0);
  EXPECT_NEAR(c.max_overlap / 1.0, 0.05, 0.05 * 0.005);  // 0.5%: discrete peak at 100 steps
}

TEST(ContactModelSetup, TimestepAutoAndTheResolutionFloor) {
  Particles p = head_on_pair(1.0, 1.0, 1.0, 1.0, 0.0);
  ContactParams params;
  params.k_n = 1.0e4;
  params.eps_n = 0.5;
  params.steps_per_collision = 25.0;
  const ContactModel m = make_contact_model(params, p);
  const double tau = contact_time(1.0e4, 0.5, 0.5);
  EXPECT_NEAR(choose_timestep_s(params, m, std::nullopt), tau / 25.0, 1e-15);
  EXPECT_DOUBLE_EQ(choose_timestep_s(params, m, tau / 12.0), tau / 12.0);
  // tau/dt = 5 < 10: an error naming the largest stable dt tau/10.
  try {
    choose_timestep_s(params, m, tau / 5.0);
    FAIL() << "no error";
  } catch (const SceneError& e) {
    const std::string msg = e.what();
    char expected[32];
    std::snprintf(expected, sizeof expected, "%.6g", tau / 10.0);
    EXPECT_NE(msg.find(expected), std::string::npos) << msg;
    EXPECT_NE(msg.find("dt_s"), std::string::npos) << msg;
  }
  params.steps_per_collision = 4.0;
  EXPECT_THROW(choose_timestep_s(params, m, std::nullopt), SceneError);
  params.accept_unresolved = true;
  EXPECT_NEAR(choose_timestep_s(params, m, std::nullopt), tau / 4.0, 1e-15);
  // eps_n = 0: the resolution time stays finite (ln eps clamped at -pi).
  params.eps_n = 0.0;
  const ContactModel m0 = make_contact_model(params, p);
  EXPECT_NEAR(m0.collision_time_s, std::sqrt(0.5 / 1.0e4) * std::sqrt(2.0) * kPi, 1e-15);
}

TEST(ContactModelSetup, BadInputNamesTheKey) {
  Particles p = head_on_pair(1.0, 1.0, 1.0, 1.0, 0.0);
  auto message = [&](ContactParams params) -> std::string {
    try {
      make_contact_model(params, p);
    } catch (const SceneError& e) {
      return e.what();
    }
    return "";
  };
  ContactParams ok;
  ok.k_n = 1.0;
  ContactParams bad = ok;
  bad.eps_n = 1.5;
  EXPECT_NE(message(bad).find("eps_n = 1.5"), std::string::npos);
  bad = ok;
  bad.mu_s = -0.1;
  EXPECT_NE(message(bad).find("mu_s"), std::string::npos);
  bad = ok;
  bad.k_n.reset();
  EXPECT_NE(message(bad).find("k_n"), std::string::npos);
  bad = ok;
  bad.max_overlap = 0.1;
  EXPECT_NE(message(bad).find("both"), std::string::npos);
  bad.k_n.reset();
  EXPECT_NE(message(bad).find("reference_speed_m_s"), std::string::npos);
}

// Overlap monitoring: histogram, warning count, and a stop naming ids and step.
TEST(ContactOverlapMonitor, HistogramWarningsAndStop) {
  const double k = 1.0e2, v0 = 1.0;  // x_max ~ 0.07 of r for m = r = 1: warnings at 0.05
  ContactModel model = simple_model(k, 1.0);
  model.overlap_warn_fraction = 0.05;
  model.overlap_stop_fraction = 0.5;
  const double h = contact_time(k, 0.5, 1.0) / 50.0;
  KdkLoop loop(head_on_pair(1.0, 1.0, 1.0, 1.0, v0), model, h);
  loop.initial_forces();
  std::uint64_t warned = 0;
  double peak = 0.0;
  for (int s = 0; s < 60; ++s) {
    loop.advance();
    const ContactStepStats& st = loop.stats;
    ASSERT_EQ(st.overlap_histogram.size(), kOverlapHistogramBins + 1);
    std::uint64_t sum = 0;
    for (auto c : st.overlap_histogram) sum += c;
    EXPECT_EQ(sum, st.n_contacts);
    if (st.n_contacts) {
      EXPECT_EQ(st.max_overlap_id_a, 1u);
      EXPECT_EQ(st.max_overlap_id_b, 2u);
      const std::size_t bin = static_cast<std::size_t>(st.max_overlap_fraction / 0.01);
      EXPECT_EQ(st.overlap_histogram[bin], 1u);
    }
    warned += st.n_past_warn;
    peak = std::max(peak, st.max_overlap_fraction);
  }
  EXPECT_NEAR(peak, peak_overlap(k, 0.5, 1.0, v0), 0.01 * peak);
  EXPECT_GT(warned, 0u);

  // Far too soft: the pair passes 50% and the solver stops, naming ids and step.
  KdkLoop soft(head_on_pair(1.0, 1.0, 1.0, 1.0, 20.0 * v0), model, h);
  soft.p.id = {41, 17};
  soft.initial_forces();
  try {
    for (int s = 0; s < 200; ++s) soft.advance();
    FAIL() << "no stop";
  } catch (const Error& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("id 17 and id 41"), std::string::npos) << msg;
    EXPECT_NE(msg.find("at step " + std::to_string(soft.step)), std::string::npos) << msg;
  }
}

TEST(ContactOverlapMonitor, InitialOverlapsAreRejected) {
  Particles p;
  p.push_back(5, 1.0, 1.0, Vec3(0, 0, 0), Vec3::Zero());
  p.push_back(9, 1.0, 1.0, Vec3(5, 0, 0), Vec3::Zero());
  p.push_back(3, 1.0, 1.0, Vec3(6.9, 0, 0), Vec3::Zero());
  try {
    check_no_overlaps(p, "ics.h5");
    FAIL() << "no error";
  } catch (const Error& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("ics.h5"), std::string::npos) << msg;
    EXPECT_NE(msg.find("id 3 and id 9"), std::string::npos) << msg;
  }
  p.position_m[2].x() = 7.0 + 1e-12;
  EXPECT_NO_THROW(check_no_overlaps(p, "ics.h5"));
}
