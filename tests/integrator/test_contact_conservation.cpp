// Conservation, rest, restart and thread independence of the contact solver
// (spec ssdem.md D9, D11; issue 5 acceptance).
#include <gtest/gtest.h>

#include <cmath>

#ifdef _OPENMP
#include <omp.h>
#endif

#include "contact_testing.hpp"
#include "core/error.hpp"
#include "integrator/contacts.hpp"

using namespace cairn;
using namespace cairn::testing;

namespace {

constexpr double kMassPerR3 = 1000.0;  // lattice_clump: m = 1000 r^3

// All frictions on, moderately stiff for r ~ 1, m ~ 1000.
ContactModel all_friction_model(SlipRule rule = SlipRule::pkdgrav) {
  ContactModel m = simple_model(1.0e6, 0.5, 0.5, 0.5, 0.2, 0.3, 0.5);
  m.slip_rule = rule;
  return m;
}

double lattice_step(const ContactModel& m, double r) {
  const double mu = 0.5 * kMassPerR3 * r * r * r;
  return contact_time(m.k_n, mu, m.eps_n) / 30.0;
}

// Spring potential sum over overlapping pairs of (1/2) k_n x^2 (O(N^2), test sizes only).
double spring_energy(const Particles& p, double k_n) {
  double e = 0.0;
  for (std::size_t i = 0; i < p.size(); ++i)
    for (std::size_t j = i + 1; j < p.size(); ++j) {
      const double x = p.radius_m[i] + p.radius_m[j] - (p.position_m[j] - p.position_m[i]).norm();
      if (x > 0.0) e += 0.5 * k_n * x * x;
    }
  return e;
}

// Pairwise Newtonian attraction with a strong G_eff, which holds the clump together and,
// being pairwise antisymmetric and central, conserves P and L itself (to round-off).
constexpr double kClumpG = 1.0e-2;

void clump_gravity(const Particles& q, std::span<Vec3> acc) {
  for (std::size_t i = 0; i < q.size(); ++i)
    for (std::size_t j = i + 1; j < q.size(); ++j) {
      const Vec3 d = q.position_m[j] - q.position_m[i];
      const Vec3 f = kClumpG * d / std::pow(d.norm(), 3);
      acc[i] += q.mass_kg[j] * f;
      acc[j] -= q.mass_kg[i] * f;
    }
}

double clump_gravity_energy(const Particles& q) {
  double e = 0.0;
  for (std::size_t i = 0; i < q.size(); ++i)
    for (std::size_t j = i + 1; j < q.size(); ++j)
      e -= kClumpG * q.mass_kg[i] * q.mass_kg[j] / (q.position_m[j] - q.position_m[i]).norm();
  return e;
}

}  // namespace

// D9: linear and angular momentum (orbital + spin) conserved to round-off with every
// friction on, for both slip rules, in a polydisperse clump with shuffled ids.
TEST(ContactConservation, MomentumAndAngularMomentumToRoundOff) {
  for (SlipRule rule : {SlipRule::pkdgrav, SlipRule::coulomb}) {
    const ContactModel model = all_friction_model(rule);
    Particles p = lattice_clump(6, 1.0, 0.04, 0.02, 0.05, 7, 0.01);
    KdkLoop loop(p, model, lattice_step(model, 0.95), clump_gravity);
    const Vec3 p0 = total_momentum(loop.p), l0 = total_angular_momentum(loop.p);
    double p_scale = 0.0, l_scale = 0.0;
    loop.initial_forces();
    std::uint64_t contacts = 0, sliding = 0;
    for (int s = 0; s < 400; ++s) {
      loop.advance();
      contacts += loop.stats.n_contacts;
      sliding += loop.stats.n_sliding;
      for (std::size_t i = 0; i < loop.p.size(); ++i) {
        p_scale = std::max(p_scale, loop.p.mass_kg[i] * loop.p.velocity_m_s[i].norm());
        l_scale = std::max(l_scale, loop.p.mass_kg[i] * (loop.p.position_m[i].norm() *
                                                             loop.p.velocity_m_s[i].norm() +
                                                         loop.p.radius_m[i] *
                                                             loop.p.radius_m[i] *
                                                             loop.p.spin_rad_s[i].norm()));
      }
    }
    ASSERT_GT(contacts, 400u * 216u);  // > 1 contact per particle per step on average
    ASSERT_GT(sliding, 0u);  // the sliders were exercised
    // Round-off: N particles x steps x 1e-16 of the largest single term.
    const double kRoundOff = 216 * 400 * 1e-16;
    EXPECT_LT((total_momentum(loop.p) - p0).norm(), kRoundOff * p_scale);
    EXPECT_LT((total_angular_momentum(loop.p) - l0).norm(), kRoundOff * l_scale);
    // And the test can fail: spins carry a real share of the angular momentum.
    Vec3 spin_l = Vec3::Zero();
    for (std::size_t i = 0; i < loop.p.size(); ++i)
      spin_l += 0.4 * loop.p.mass_kg[i] * loop.p.radius_m[i] * loop.p.radius_m[i] *
                loop.p.spin_rad_s[i];
    EXPECT_GT(spin_l.norm(), 1e6 * kRoundOff * l_scale);
  }
}

// D9: eps = 1, mu = 0: total energy (kinetic + springs) bounded, not drifting.
TEST(ContactConservation, ElasticFrictionlessEnergyStaysBounded) {
  const ContactModel model = simple_model(1.0e6, 1.0);
  // Held together by the pairwise attraction, so that contacts keep forming and breaking.
  Particles p = lattice_clump(5, 1.0, 0.02, 0.1, 0.0, 3, 0.1);
  KdkLoop loop(p, model, lattice_step(model, 0.9), clump_gravity);
  auto energy = [&] {
    return kinetic_energy(loop.p) + spring_energy(loop.p, model.k_n) + clump_gravity_energy(loop.p);
  };
  // Relative to the kinetic plus spring energy (the gravitational part is a large offset).
  const double e_scale = kinetic_energy(loop.p) + spring_energy(loop.p, model.k_n);
  const double e0 = energy();
  loop.initial_forces();
  double worst_first = 0.0, worst_second = 0.0;
  const int n_steps = 3000;
  for (int s = 0; s < n_steps; ++s) {
    loop.advance();
    if (s % 10) continue;
    const double err = std::abs(energy() - e0) / e_scale;
    (s < n_steps / 2 ? worst_first : worst_second) = std::max(s < n_steps / 2 ? worst_first
                                                                              : worst_second,
                                                              err);
  }
  // Leapfrog at 30 steps per collision: the modified-energy oscillation is
  // ~ (omega h)^2 / 8 ~ 1.4e-3 of a contact's energy.
  constexpr double kLeapfrogBound = 5e-3;
  EXPECT_LT(worst_first, kLeapfrogBound);
  EXPECT_LT(worst_second, kLeapfrogBound);
  // No drift: the second half no worse than twice the first.
  EXPECT_LT(worst_second, 2.0 * worst_first + 1e-6);
}

// D11: two spheres held together by their mutual gravity (the paper's particle: 4.19e13 kg,
// 2.15 km, k_n = 1e11): the pair stays at rest at overlap x = F / k_n; released touching, it
// settles there (eps_n = 0.5).
TEST(ContactRest, SelfGravitatingPairRestsAtTheSpringOverlap) {
  const double m = 4.19e13, r = 2150.0, k = 1.0e11, G = 6.67430e-11;
  ContactModel model = simple_model(k, 0.5, 0.5, 0.5, 0.2, 0.3);
  auto gravity = [=](const Particles& q, std::span<Vec3> acc) {
    const Vec3 d = q.position_m[1] - q.position_m[0];
    const Vec3 f = G * d / std::pow(d.norm(), 3);
    acc[0] += q.mass_kg[1] * f;
    acc[1] -= q.mass_kg[0] * f;
  };
  // Equilibrium: k x = G m^2 / (2r - x)^2, solved by fixed-point iteration.
  double x = 0.0;
  for (int i = 0; i < 50; ++i) x = G * m * m / std::pow(2.0 * r - x, 2) / k;
  const double h = contact_time(k, 0.5 * m, 0.5) / 30.0;
  for (double start_overlap : {x, 0.0}) {
    Particles p;
    p.push_back(10, m, r, Vec3(0, 0, 0), Vec3::Zero());
    p.push_back(20, m, r, Vec3(2.0 * r - start_overlap + (start_overlap ? 0.0 : 1e-9), 0, 0),
                Vec3::Zero());
    KdkLoop loop(p, model, h, gravity);
    loop.initial_forces();
    for (int s = 0; s < 3000; ++s) loop.advance();
    const double overlap = 2.0 * r - (loop.p.position_m[1] - loop.p.position_m[0]).norm();
    // At rest: the settled overlap is F/k_n to 1e-6 (the released pair has damped
    // 3000/30 collision times).
    EXPECT_NEAR(overlap / x, 1.0, 1e-6) << start_overlap;
    EXPECT_LT((loop.p.velocity_m_s[1] - loop.p.velocity_m_s[0]).norm(), 1e-9 * x / h);
    EXPECT_EQ(loop.stats.n_sliding, 0u);
  }
}

// D11: a column of three spheres on a huge fixed sphere under surface gravity g: the contact
// forces are 3 m g, 2 m g and m g from the bottom, so the overlaps are those over k_n.
TEST(ContactRest, RestingColumnHasOverlapsNearForceOverStiffness) {
  const double m = 1.0, s = 1.0, big = 1.0e4, g = 1.0, k = 1.0e4;
  ContactModel model = simple_model(k, 0.5, 0.5, 0.5, 0.1, 0.1);
  Particles p;
  p.push_back(1, 1e12, big, Vec3::Zero(), Vec3::Zero());
  // Uniform g near the surface (the column is 6e-4 of R tall: 1e-3 variation neglected,
  // so the field below is exactly uniform).
  double z = big + s - 3.0 * m * g / k;
  p.push_back(2, m, s, Vec3(0, 0, z), Vec3::Zero());
  z += 2.0 * s - 2.0 * m * g / k;
  p.push_back(3, m, s, Vec3(0, 0, z), Vec3::Zero());
  z += 2.0 * s - m * g / k;
  p.push_back(4, m, s, Vec3(0, 0, z), Vec3::Zero());
  KdkLoop loop(p, model, contact_time(k, 0.5 * m, 0.5) / 30.0,
               [=](const Particles&, std::span<Vec3> acc) {
                 for (std::size_t i = 1; i < acc.size(); ++i) acc[i].z() -= g;
               });
  loop.fixed[0] = 1;
  loop.initial_forces();
  for (int i = 0; i < 2000; ++i) loop.advance();
  const auto& x = loop.p.position_m;
  const double overlaps[3] = {big + s - x[1].z(), 2 * s - (x[2].z() - x[1].z()),
                              2 * s - (x[3].z() - x[2].z())};
  const double expected[3] = {3 * m * g / k, 2 * m * g / k, m * g / k};
  // Positions of size R = 1e4 carry ulp ~ 2e-12, i.e. 2e-8 of the smallest overlap:
  // agreement to kRestTol, and speeds at the noise level of that round-off.
  constexpr double kRestTol = 1e-6;
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(overlaps[i] / expected[i], 1.0, kRestTol) << i;
  const double speed_scale = g * contact_time(k, 0.5 * m, 0.5);
  for (int i = 1; i < 4; ++i) EXPECT_LT(loop.p.velocity_m_s[i].norm(), kRestTol * speed_scale);
}

// Restart: history() into a fresh solver continues bit-identically with live frictional contacts.
TEST(ContactRestart, FreshSolverWithHistoryContinuesBitIdentically) {
  const ContactModel model = all_friction_model();
  Particles p = lattice_clump(5, 1.0, 0.03, 0.02, 0.05, 21, 0.2);
  KdkLoop a(p, model, lattice_step(model, 0.8));
  a.initial_forces();
  for (int s = 0; s < 60; ++s) a.advance();
  const ContactHistory h = a.solver.history();
  ASSERT_GT(h.size(), 50u);
  // Sorted by (id_a, id_b), id_a < id_b.
  for (std::size_t k = 0; k < h.size(); ++k) {
    ASSERT_LT(h.id_a[k], h.id_b[k]);
    if (k > 0) {
      ASSERT_LT(std::pair(h.id_a[k - 1], h.id_b[k - 1]), std::pair(h.id_a[k], h.id_b[k]));
    }
  }
  bool nonzero_roll = false, nonzero_twist = false;
  for (std::size_t k = 0; k < h.size(); ++k) {
    nonzero_roll = nonzero_roll || h.roll_rad[k].norm() > 0.0;
    nonzero_twist = nonzero_twist || h.twist_rad[k] != 0.0;
  }
  EXPECT_TRUE(nonzero_roll && nonzero_twist);

  KdkLoop b(a.p, model, a.h);
  b.step = a.step;
  b.acc = a.acc;
  b.ang_acc = a.ang_acc;
  b.solver.set_history(h);
  for (int s = 0; s < 60; ++s) {
    a.advance();
    b.advance();
  }
  EXPECT_EQ(bit_differences(a, b), "");

  // And without the history the continuation differs (the test can fail).
  KdkLoop c(b.p, model, b.h);
  c.acc = b.acc;
  c.ang_acc = b.ang_acc;
  KdkLoop d(b.p, model, b.h);
  d.acc = b.acc;
  d.ang_acc = b.ang_acc;
  d.solver.set_history(b.solver.history());
  for (int s = 0; s < 5; ++s) {
    c.advance();
    d.advance();
  }
  EXPECT_NE(c.p.velocity_m_s, d.p.velocity_m_s);
}

// A reordered particle array binds the history by id: same physics to round-off.
TEST(ContactRestart, HistoryIsKeyedByIdNotIndex) {
  const ContactModel model = all_friction_model();
  Particles p = lattice_clump(4, 1.0, 0.03, 0.02, 0.05, 5, 0.2);
  KdkLoop a(p, model, lattice_step(model, 0.8));
  a.initial_forces();
  for (int s = 0; s < 40; ++s) a.advance();
  // Reverse the particle order.
  Particles q;
  const std::size_t n = a.p.size();
  std::vector<Vec3> acc(n), ang(n);
  for (std::size_t k = 0; k < n; ++k) {
    const std::size_t i = n - 1 - k;
    q.push_back(a.p.id[i], a.p.mass_kg[i], a.p.radius_m[i], a.p.position_m[i], a.p.velocity_m_s[i],
                a.p.spin_rad_s[i]);
    acc[k] = a.acc[i];
    ang[k] = a.ang_acc[i];
  }
  KdkLoop b(q, model, a.h);
  b.acc = acc;
  b.ang_acc = ang;
  b.solver.set_history(a.solver.history());
  for (int s = 0; s < 20; ++s) {
    a.advance();
    b.advance();
  }
  double worst = 0.0, scale = 0.0;
  for (std::size_t k = 0; k < n; ++k) {
    worst = std::max(worst, (a.p.velocity_m_s[n - 1 - k] - b.p.velocity_m_s[k]).norm());
    scale = std::max(scale, a.p.velocity_m_s[n - 1 - k].norm());
  }
  EXPECT_LT(worst, 1e-9 * scale);  // summation order differs: round-off grows, stays tiny
}

// Forces bit-identical for 1 and 2 threads (parallel paths on: N above the thresholds),
// with friction and without (the trapezoid scheme's frictionless passes are their own code).
TEST(ContactThreads, ForcesBitIdenticalForOneAndTwoThreads) {
#ifdef _OPENMP
  const Particles p = lattice_clump(17, 1.0, 0.03, 0.02, 0.05, 13, 0.2);
  ContactModel frictionless = all_friction_model();
  frictionless.mu_s = frictionless.mu_r = frictionless.mu_t = 0.0;
  ASSERT_TRUE(frictionless.frictionless());
  for (const ContactModel& model : {all_friction_model(), frictionless}) {
    auto run = [&](int threads) {
      omp_set_num_threads(threads);
      KdkLoop loop(p, model, lattice_step(model, 0.8));
      loop.initial_forces();
      for (int s = 0; s < 5; ++s) loop.advance();
      EXPECT_GT(loop.stats.n_contacts, 2048u);  // above kParallelMinItems: the threaded paths
      return std::pair(loop.acc, loop.ang_acc);
    };
    const int saved = omp_get_max_threads();
    const auto one = run(1);
    const auto two = run(2);
    omp_set_num_threads(saved);
    EXPECT_EQ(one.first, two.first) << "frictionless " << model.frictionless();
    EXPECT_EQ(one.second, two.second) << "frictionless " << model.frictionless();
  }
#else
  GTEST_SKIP() << "built without OpenMP";
#endif
}

TEST(ContactRestart, SetHistoryValidatesAndSorts) {
  ContactSolver solver(all_friction_model());
  ContactHistory h;
  auto add = [&](std::uint64_t a, std::uint64_t b) {
    h.id_a.push_back(a);
    h.id_b.push_back(b);
    h.shear_m.push_back(Vec3(1e-3, 0, 0));
    h.normal_prev.push_back(Vec3(0, 0, 1));
    h.roll_rad.push_back(Vec3::Zero());
    h.twist_rad.push_back(0.0);
  };
  add(5, 9);
  add(2, 7);
  solver.set_history(h);
  const ContactHistory back = solver.history();
  ASSERT_EQ(back.size(), 2u);
  EXPECT_EQ(back.id_a[0], 2u);
  EXPECT_EQ(back.id_b[1], 9u);
  add(2, 7);
  EXPECT_THROW(solver.set_history(h), Error);  // duplicate pair
  ContactHistory bad = h;
  bad.id_a[0] = 10;  // id_a > id_b
  EXPECT_THROW(solver.set_history(bad), Error);
  bad = h;
  bad.normal_prev[1] = Vec3(0, 0, 2);
  EXPECT_THROW(solver.set_history(bad), Error);
  // Frictionless: nothing stored, whatever is given.
  ContactSolver frictionless(simple_model(1.0e6, 0.5));
  h.id_a.pop_back(); h.id_b.pop_back(); h.shear_m.pop_back(); h.normal_prev.pop_back();
  h.roll_rad.pop_back(); h.twist_rad.pop_back();
  frictionless.set_history(h);
  EXPECT_EQ(frictionless.history().size(), 0u);
}
