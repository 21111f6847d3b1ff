// Tangential, rolling and twisting contact laws against closed forms
// (spec ssdem.md D3-D7): oblique impacts, sliding to rolling, rolling and
// twisting resistance on a huge fixed sphere, and the frictionless fast path.
#include <gtest/gtest.h>

#include <cmath>

#include "contact_testing.hpp"
#include "integrator/contacts.hpp"

using namespace cairn;
using namespace cairn::testing;

namespace {

// Contact-point relative velocity of sphere 1 with respect to sphere 0 (SSDEM.md eq. 1.3),
// for touching spheres (lever arms = radii).
Vec3 contact_velocity(const Particles& p) {
  const Vec3 n = (p.position_m[1] - p.position_m[0]).normalized();
  return p.velocity_m_s[1] - p.velocity_m_s[0] + p.radius_m[1] * n.cross(p.spin_rad_s[1]) +
         p.radius_m[0] * n.cross(p.spin_rad_s[0]);
}

// Runs a collision to separation; returns false if it never separates.
bool collide(KdkLoop& loop, int max_steps, std::uint64_t* slid = nullptr) {
  loop.initial_forces();
  bool touched = false;
  for (int s = 0; s < max_steps; ++s) {
    loop.advance();
    if (slid) *slid += loop.stats.n_sliding;
    if (loop.stats.n_contacts) touched = true;
    if (touched && loop.stats.n_contacts == 0) {
      loop.advance();
      return true;
    }
  }
  return false;
}

// Schwartz et al. 2012 eq. 35 (re-derived in SSDEM.md sec. 7): the no-slip tangential
// oscillator has effective mass 2 mu / 7, so omega_0t^2 = 7 k_t / (2 mu), gamma_t = 7 C_t / (4 mu),
// acting for the normal contact time T = pi / omega_1n.
double no_slip_tangential_restitution(double k_n, double mu, double eps_n, double eps_t) {
  const double k_t = 2.0 / 7.0 * k_n;
  const double c_t = 2.0 * zeta_of(eps_t) * std::sqrt(k_t * mu);
  const double t = contact_time(k_n, mu, eps_n);
  const double omega0 = std::sqrt(3.5 * k_t / mu), gamma = 1.75 * c_t / mu;
  const double omega1 = std::sqrt(omega0 * omega0 - gamma * gamma);
  return std::exp(-gamma * t) * (std::cos(omega1 * t) - gamma / omega1 * std::sin(omega1 * t));
}

}  // namespace

// The closed form reproduces the spec's table (ssdem.md D3), an independent computation.
TEST(ContactTangential, NoSlipTargetsMatchTheSpecTable) {
  EXPECT_NEAR(no_slip_tangential_restitution(1.0, 1.0, 1.0, 1.0), -1.000, 5e-4);
  EXPECT_NEAR(no_slip_tangential_restitution(1.0, 1.0, 0.5, 1.0), -0.997, 5e-4);
  EXPECT_NEAR(no_slip_tangential_restitution(1.0, 1.0, 0.8, 0.8), -0.660, 5e-4);
  EXPECT_NEAR(no_slip_tangential_restitution(1.0, 1.0, 0.5, 0.5), -0.292, 5e-4);
  EXPECT_NEAR(no_slip_tangential_restitution(1.0, 1.0, 0.2, 0.5), -0.231, 5e-4);
}

// D3: small-angle oblique impact without slip (mu_s huge), zero initial spins.
// The spring increment S += u_t h uses the predicted velocities (PKDGRAV, spec B3), which is
// first order: the undamped tangential oscillator loses about (pi/4) omega_0t h of amplitude per
// contact (SSDEM.md sec. 5). So the bound is kTangentialFirstOrder omega_0t h, and the error
// must halve with h. The lever arms are r - x/2 with x/r ~ 5e-6 (negligible).
constexpr double kTangentialFirstOrder = 1.0;

double no_slip_error(double eps_n, double eps_t, SlipRule rule, double steps) {
  const double m = 1.0, r = 1.0, k = 1.0e6, v_n = 0.01, v_t = 0.002;
  const double mu = 0.5 * m;
  ContactModel model = simple_model(k, eps_n, 1.0e6, eps_t);
  model.scheme = ContactScheme::pkdgrav;  // its first-order increment (SSDEM.md sec. 5.1)
  model.slip_rule = rule;
  const double h = contact_time(k, mu, eps_n) / steps;
  KdkLoop loop(head_on_pair(m, m, r, r, v_n, Vec3(0, v_t, 0)), model, h);
  const double before = contact_velocity(loop.p).y();
  std::uint64_t slid = 0;
  EXPECT_TRUE(collide(loop, 100000, &slid));
  EXPECT_EQ(slid, 0u);  // the slider never engaged: the no-slip premise holds
  const double measured = contact_velocity(loop.p).y() / before;
  if (eps_t < 1.0) {
    EXPECT_GT(std::abs(measured - eps_t), 0.5);  // it is not the input eps_t
  }
  return measured - no_slip_tangential_restitution(k, mu, eps_n, eps_t);
}

TEST(ContactTangential, NoSlipObliqueImpactMatchesTheTangentialOscillator) {
  const double k = 1.0e6, mu = 0.5;
  for (SlipRule rule : {SlipRule::pkdgrav, SlipRule::coulomb})
    for (auto [eps_n, eps_t] : {std::pair{0.5, 0.5}, {0.8, 0.8}, {0.2, 0.5}, {1.0, 1.0}}) {
      const double h = contact_time(k, mu, eps_n) / 100.0;
      const double omega0t = std::sqrt(3.5 * (2.0 / 7.0) * k / mu);
      const double e100 = no_slip_error(eps_n, eps_t, rule, 100.0);
      const double e200 = no_slip_error(eps_n, eps_t, rule, 200.0);
      EXPECT_LT(std::abs(e100), kTangentialFirstOrder * omega0t * h) << eps_n << " " << eps_t;
      EXPECT_NEAR(e100 / e200, 2.0, 0.3) << eps_n << " " << eps_t;
    }
}

// D4: gross sliding. Rigid-sphere Coulomb impulse: J_t = mu_s J_n with J_n = mu (1 + eps_n) v_n;
// the relative centre velocity changes by J_t / mu, each spin by r J_t / I. eps_n = 1 so that
// N = k_n x (no dashpot) and the friction impulse is mu_s times the normal impulse.
TEST(ContactTangential, GrossSlidingMatchesTheCoulombImpulse) {
  const double m = 1.0, r = 1.0, k = 1.0e6, v_n = 0.01, mu_s = 0.1;
  const double v_t = 3.0 * v_n;  // > (7/2) mu_s (1 + eps_n) v_n = 0.7 v_n: slides throughout
  const double mu = 0.5 * m, inertia = 0.4 * m * r * r;
  const double j_t = mu_s * mu * 2.0 * v_n;
  // The friction impulse is the leapfrog sum of mu_s N h, i.e. mu_s times the measured normal
  // impulse (exact to the eps = 1 energy error) up to the normal's rotation during the contact
  // (~ v_t T / r ~ 1e-5 rad).
  constexpr double kTol = 1e-3;
  auto run = [&](SlipRule rule, double eps_t) {
    ContactModel model = simple_model(k, 1.0, mu_s, eps_t);
    model.scheme = ContactScheme::pkdgrav;  // the slip rules as PKDGRAV integrates them
    model.slip_rule = rule;
    KdkLoop loop(head_on_pair(m, m, r, r, v_n, Vec3(0, v_t, 0)), model,
                 contact_time(k, mu, 1.0) / 50.0);
    EXPECT_TRUE(collide(loop, 1000));
    return loop.p;
  };
  for (SlipRule rule : {SlipRule::coulomb, SlipRule::pkdgrav}) {
    // eps_t = 0.5: C_t |u_t| > mu_s N throughout, so both rules give mu_s N.
    const Particles p = run(rule, 0.5);
    const double dv = v_t - (p.velocity_m_s[1] - p.velocity_m_s[0]).y();
    EXPECT_NEAR(dv / (j_t / mu), 1.0, kTol);
    for (int i = 0; i < 2; ++i)
      EXPECT_NEAR(std::abs(p.spin_rad_s[i].z()) / (r * j_t / inertia), 1.0, kTol);
    // Both spins along +z (torque r x F at each contact point), which reduces the slip
    // u_y through r x_hat x w = -r w_z y_hat.
    EXPECT_GT(p.spin_rad_s[0].z(), 0.0);
    EXPECT_GT(p.spin_rad_s[1].z(), 0.0);
  }
  // eps_t = 1 (C_t = 0): strict Coulomb still gives mu_s N; PKDGRAV's reset rule gives only the
  // one-step spring k_t |u_t| h, capped at mu_s N: measurably less (spec D4 caveat, SSDEM.md sec. 3).
  const Particles coulomb = run(SlipRule::coulomb, 1.0);
  EXPECT_NEAR((v_t - (coulomb.velocity_m_s[1] - coulomb.velocity_m_s[0]).y()) / (j_t / mu), 1.0,
              kTol);
  const Particles pkd = run(SlipRule::pkdgrav, 1.0);
  const double dv_pkd = v_t - (pkd.velocity_m_s[1] - pkd.velocity_m_s[0]).y();
  EXPECT_GT(dv_pkd, 0.0);
  EXPECT_LT(dv_pkd / (j_t / mu), 0.95);
}

// Frictionless (Suite 1): no tangential work, no spin, no history.
TEST(ContactTangential, FrictionlessDoesNoTangentialWorkAndStoresNothing) {
  const double m = 1.0, r = 1.0, k = 1.0e6, v_n = 0.01, v_t = 0.004;
  ContactModel model = simple_model(k, 0.5, 0.0, 0.3);
  KdkLoop loop(head_on_pair(m, m, r, r, v_n, Vec3(0, v_t, 0)), model,
               contact_time(k, 0.5, 0.5) / 50.0);
  const Vec3 l0 = loop.p.position_m[1] - loop.p.position_m[0];
  const Vec3 pair_l0 = l0.cross(loop.p.velocity_m_s[1] - loop.p.velocity_m_s[0]);
  loop.initial_forces();
  bool touched = false;
  for (int s = 0; s < 300; ++s) {
    loop.advance();
    touched = touched || loop.stats.n_contacts > 0;
    EXPECT_EQ(loop.solver.history().size(), 0u);
  }
  ASSERT_TRUE(touched);
  EXPECT_EQ(loop.p.spin_rad_s[0], Vec3::Zero());
  EXPECT_EQ(loop.p.spin_rad_s[1], Vec3::Zero());
  // All force lies along the line of centres: the pair's relative angular momentum
  // l x v_rel is conserved (to round-off of its ~1e-2 size).
  const Vec3 l = loop.p.position_m[1] - loop.p.position_m[0];
  const Vec3 pair_l = l.cross(loop.p.velocity_m_s[1] - loop.p.velocity_m_s[0]);
  EXPECT_NEAR((pair_l - pair_l0).norm(), 0.0, 1e-15);
}

namespace {

// A small sphere (radius s, mass m) on top of a huge, fixed, far more massive sphere,
// pulled towards its centre by an analytic field g (R+s)^2 / |x|^2.
struct TableTop {
  double s = 1.0, m = 1.0, big_r = 1.0e4, g = 1.0, k = 1.0e3;
  KdkLoop loop;
  static Particles make(double s, double m, double big_r, double g, double k, const Vec3& v,
                        const Vec3& w) {
    Particles p;
    p.push_back(1, 1.0e12 * m, big_r, Vec3::Zero(), Vec3::Zero());
    const double x0 = m * g / k;  // static overlap: k x0 = m g
    p.push_back(2, m, s, Vec3(0, 0, big_r + s - x0), v, w);
    return p;
  }
  TableTop(const ContactModel& model, const Vec3& v, const Vec3& w, double steps_per_collision)
      : loop(make(1.0, 1.0, 1.0e4, 1.0, model.k_n, v, w), model,
             contact_time(model.k_n, 1.0, model.eps_n) / steps_per_collision,
             [this](const Particles& p, std::span<Vec3> acc) {
               const Vec3 x = p.position_m[1] - p.position_m[0];
               const double reach = big_r + s;
               acc[1] -= g * reach * reach / x.squaredNorm() * x.normalized();
             }) {
    loop.fixed[0] = 1;
    loop.initial_forces();
  }
  // Tangential (horizontal at the current contact) speed of the small sphere.
  Vec3 up() const { return (loop.p.position_m[1] - loop.p.position_m[0]).normalized(); }
  double r_star() const { return s * big_r / (s + big_r); }
};

}  // namespace

// D5: sliding to rolling; angular momentum about the contact point gives v = 5/7 v0.
TEST(ContactRolling, SlidingTurnsIntoRollingAtFiveSevenths) {
  const double v0 = 0.5;
  for (SlipRule rule : {SlipRule::pkdgrav, SlipRule::coulomb}) {
    ContactModel model = simple_model(1.0e3, 0.5, 0.3, 0.5);
    model.slip_rule = rule;
    TableTop t(model, Vec3(v0, 0, 0), Vec3::Zero(), 50.0);
    // Sliding ends near 2 v0 / (7 mu_s g) ~ 0.5 s; run 3 s.
    const int n_steps = static_cast<int>(3.0 / t.loop.h);
    for (int i = 0; i < n_steps; ++i) t.loop.advance();
    const Vec3 v = t.loop.p.velocity_m_s[1];
    const Vec3 w = t.loop.p.spin_rad_s[1];
    // The path curves by s_slide / R ~ 2e-5 rad and the tangential spring rings at
    // ~1e-3 v0 after the stick: 0.5%.
    constexpr double kTol = 0.005;
    EXPECT_NEAR(v.norm() / (5.0 / 7.0 * v0), 1.0, kTol);
    // Rolling without slip: the contact point is at rest, |w| s = |v|.
    EXPECT_NEAR(w.norm() * t.s / v.norm(), 1.0, kTol);
    EXPECT_GT(w.y(), 0.0);
  }
}

// D6: a rolling sphere decelerates at (5/7) mu_r beta g R*/s with the rolling slider saturated.
TEST(ContactRolling, RollingResistanceDeceleratesAtTheCriticalTorque) {
  const double v0 = 0.1, mu_r = 0.1, beta = 0.5;
  ContactModel model = simple_model(1.0e3, 0.5, 0.5, 0.5, mu_r, 0.0, beta);
  TableTop t(model, Vec3(v0, 0, 0), Vec3(0, v0 / 1.0, 0), 50.0);
  const double decel = 5.0 / 7.0 * mu_r * beta * t.g * t.r_star() / t.s;
  auto advance_to = [&](double time) {
    while (t.loop.step * t.loop.h < time) t.loop.advance();
    return t.loop.p.velocity_m_s[1].norm();
  };
  const double t1 = 0.5, t2 = 2.0;  // stop at v0 / decel ~ 2.8 s
  const double v1 = advance_to(t1), v2 = advance_to(t2);
  // Slope over 1.5 s; the normal force fluctuates with the contact's ringing: 1%.
  constexpr double kTol = 0.01;
  EXPECT_NEAR((v1 - v2) / (t.loop.step * t.loop.h - t1) / decel, 1.0, kTol);
  // After stopping the rolling spring holds it: no creep.
  advance_to(v0 / decel + 1.0);
  const Vec3 x_stop = t.loop.p.position_m[1];
  advance_to(v0 / decel + 3.0);
  // Bounded rocking of the rolling spring, no drift: the position stays within 1e-3 of the
  // stopping distance, the speed within 1% of v0.
  EXPECT_LT((t.loop.p.position_m[1] - x_stop).norm(), 1e-3 * v0 * v0 / (2 * decel));
  EXPECT_LT(t.loop.p.velocity_m_s[1].norm(), 1e-2 * v0);
}

// D7: a spin about the vertical decays at alpha = M_t,crit / I = (5/2) mu_t mu_s beta g R*/s^2.
TEST(ContactRolling, TwistDecaysAtTheCriticalTwistingTorque) {
  const double w0 = 1.0, mu_s = 0.5, mu_t = 0.2, beta = 0.5;
  ContactModel model = simple_model(1.0e3, 0.5, mu_s, 0.5, 0.0, mu_t, beta);
  TableTop t(model, Vec3::Zero(), Vec3(0, 0, w0), 50.0);
  const double alpha = 2.5 * mu_t * mu_s * beta * t.g * t.r_star() / (t.s * t.s);
  auto advance_to = [&](double time) {
    while (t.loop.step * t.loop.h < time) t.loop.advance();
    return t.loop.p.spin_rad_s[1].dot(t.up());
  };
  const double t1 = 1.0, t2 = 6.0;  // stops at w0 / alpha = 8 s
  const double w1 = advance_to(t1), w2 = advance_to(t2);
  constexpr double kTol = 0.01;
  EXPECT_NEAR((w1 - w2) / (t.loop.step * t.loop.h - t1) / alpha, 1.0, kTol);
  advance_to(w0 / alpha + 1.0);
  EXPECT_LT(std::abs(t.loop.p.spin_rad_s[1].dot(t.up())), 1e-3 * w0);
  // It stayed in place: twisting does no tangential work.
  EXPECT_LT(std::hypot(t.loop.p.position_m[1].x(), t.loop.p.position_m[1].y()), 1e-9);
}

// Spring transport (SSDEM.md sec. 3): when the contact moves rigidly (rotation by theta
// about a general axis, u = 0), the stored S and Theta_r must rotate with it. PKDGRAV's
// twist-about-the-bisector then tilt is exact to O(theta^2); a sign error in either part
// would leave an O(theta) error.
TEST(ContactHistoryTransport, SpringsRotateWithARigidlyRotatingContact) {
  const double r = 1.0, m = 1.0, h = 0.01, theta = 1e-3;
  ContactModel model = simple_model(1.0e4, 0.5, 1.0e6, 0.5, 1.0e6, 1.0e6);
  ContactSolver solver(model);
  Particles p;
  p.push_back(1, m, r, Vec3(0, 0, 0), Vec3::Zero());
  p.push_back(2, m, r, Vec3(2 * r - 0.01, 0, 0), Vec3::Zero());
  std::vector<Vec3> v = {Vec3::Zero(), Vec3(0, 0.3, 0.1)};
  std::vector<Vec3> w = {Vec3(0.2, 0.1, -0.3), Vec3(-0.1, 0.4, 0.2)};
  std::vector<Vec3> acc(2, Vec3::Zero()), ang(2, Vec3::Zero());
  ContactStepStats stats;
  solver.add_forces(p, v, w, w, h, 1, acc, ang, stats);
  const ContactHistory h1 = solver.history();
  ASSERT_EQ(h1.size(), 1u);
  ASSERT_GT(h1.shear_m[0].norm(), 0.0);
  ASSERT_GT(h1.roll_rad[0].norm(), 0.0);

  const Vec3 axis = Vec3(0.3, 0.5, 0.8).normalized();
  const Eigen::Matrix3d rot = Eigen::AngleAxisd(theta, axis).toRotationMatrix();
  const Vec3 centre = 0.5 * (p.position_m[0] + p.position_m[1]);
  const Vec3 omega = theta / h * axis;
  for (int i = 0; i < 2; ++i) {
    p.position_m[i] = centre + rot * (p.position_m[i] - centre);
    v[i] = omega.cross(p.position_m[i] - centre);
    w[i] = omega;
  }
  solver.add_forces(p, v, w, w, h, 2, acc, ang, stats);
  const ContactHistory h2 = solver.history();
  ASSERT_EQ(h2.size(), 1u);
  const double kSecondOrder = 10.0 * theta * theta;
  EXPECT_LT((h2.normal_prev[0] - rot * h1.normal_prev[0]).norm(), 1e-12);
  EXPECT_LT((h2.shear_m[0] - rot * h1.shear_m[0]).norm(), kSecondOrder * h1.shear_m[0].norm());
  EXPECT_LT((h2.roll_rad[0] - rot * h1.roll_rad[0]).norm(), kSecondOrder * h1.roll_rad[0].norm());
  // Twist is a scalar about the normal: a rigid rotation adds nothing.
  EXPECT_NEAR(h2.twist_rad[0], h1.twist_rad[0], 1e-15);
  // Without transport the error would be O(theta): the test can fail.
  EXPECT_GT((h1.shear_m[0] - rot * h1.shear_m[0]).norm(), 0.1 * theta * h1.shear_m[0].norm());
}
