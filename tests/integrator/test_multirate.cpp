// Multi-rate stepping ([gravity] every_steps = k, leapfrog.hpp, GRAVITY.md sec. 8):
// without fast forces it is the leapfrog of step k h; the potential asked for between
// gravity evaluations is that of the current positions; momentum stays exact with fmm;
// runs interrupted mid outer step and at its boundary resume bit for bit.
#include <cmath>
#include <filesystem>
#include <random>
#include <sstream>
#include <string>

#include <gtest/gtest.h>

#ifdef _OPENMP
#include <omp.h>
#endif

#include "core/error.hpp"
#include "core/particles.hpp"
#include "core/scene.hpp"
#include "core/snapshot.hpp"
#include "contact_testing.hpp"
#include "core/units.hpp"
#include "integrator/leapfrog.hpp"
#include "integrator/simulation.hpp"
#include "run_testing.hpp"
#include "testing/scene_errors.hpp"
#include "testing/snapshot_checks.hpp"
#include "testing/temp_dir.hpp"
#include "testing/text_file.hpp"

namespace cairn {
namespace {

namespace fs = std::filesystem;
constexpr double G = units::G_SI;

Particles kepler_pair() {
  // m2 on an e = 0.3 orbit about m1 (a = 1e6 m), barycentre at rest.
  const double m1 = 1.0e20, m2 = 3.0e19, a = 1.0e6, e = 0.3, mu = G * (m1 + m2);
  const double rp = a * (1 - e), vp = std::sqrt(mu * (1 + e) / rp), mt = m1 + m2;
  Particles p;
  p.push_back(0, m1, 1.0, Vec3(-m2 / mt * rp, 0, 0), Vec3(0, -m2 / mt * vp, 0));
  p.push_back(1, m2, 1.0, Vec3(m1 / mt * rp, 0, 0), Vec3(0, m1 / mt * vp, 0));
  return p;
}

// The pair's period (a = 1e6 m, m1 + m2 = 1.3e20 kg); the Kepler tests run on one thread.
double kepler_period_single_thread() {
#ifdef _OPENMP
  omp_set_num_threads(1);
#endif
  return 2.0 * units::pi * std::sqrt(1e18 / (G * 1.3e20));
}

StepperOptions gravity_only(double dt, int every, bool direct = true,
                            MultirateScheme scheme = GravityParams{}.multirate) {
  StepperOptions o;
  o.dt_s = dt;
  GravityOptions g;
  g.direct = direct;
  g.every_steps = every;
  g.multirate = scheme;
  o.gravity = g;
  return o;
}

const char* name_of(MultirateScheme m) { return m == MultirateScheme::spread ? "spread" : "impulse"; }

// With gravity the only force, the impulse scheme kicks K/2, drifts k times by h (= one
// drift of K = k h, up to rounding) and kicks K/2: the leapfrog of step K. The spread scheme
// kicks h a0 per inner step; its drifts sum to h sum_j (v0 + (j + 1/2) h a0) = K (v0 + K/2 a0),
// as sum_{j<k} (j + 1/2) = k^2/2, and its velocities get K a0 + K/2 (a1 - a0) = K/2 (a0 + a1):
// the same leapfrog, up to rounding.
TEST(MultiRate, WithoutFastForcesItIsTheLeapfrogOfTheOuterStep) {
  const double K = kepler_period_single_thread() / 400.0;
  for (const MultirateScheme scheme : {MultirateScheme::impulse, MultirateScheme::spread})
  for (int k : {2, 5}) {
    SCOPED_TRACE(std::string(name_of(scheme)) + " k " + std::to_string(k));
    Particles a = kepler_pair(), b = kepler_pair();
    Stepper inner(gravity_only(K / k, k, true, scheme)), outer(gravity_only(K, 1));
    inner.compute_initial_accelerations(a, 0, false);
    outer.compute_initial_accelerations(b, 0, false);
    std::uint64_t step = 0;
    for (int m = 0; m < 800; ++m) {  // two orbits
      for (int j = 0; j < k; ++j) inner.advance(a, step++, false);
      outer.advance(b, static_cast<std::uint64_t>(m), false);
    }
    const double scale = 1e6;
    for (int i = 0; i < 2; ++i) {
      EXPECT_LT((a.position_m[i] - b.position_m[i]).norm() / scale, 1e-9) << k;
      EXPECT_LT((a.velocity_m_s[i] - b.velocity_m_s[i]).norm() / b.velocity_m_s[i].norm(), 1e-9) << k;
    }
    EXPECT_EQ(inner.gravity()->counters().evaluations, 1u + 800u) << "one evaluation per outer step";
  }
}

double kepler_energy(const Particles& p) {
  const Vec3 d = p.position_m[1] - p.position_m[0];
  return 0.5 * p.mass_kg[0] * p.velocity_m_s[0].squaredNorm() + 0.5 * p.mass_kg[1] * p.velocity_m_s[1].squaredNorm() -
         G * p.mass_kg[0] * p.mass_kg[1] / d.norm();
}

// A run that ends inside an outer step, with a shortened last step as run_simulation takes
// it (a second stepper of step h' from the first's accelerations), closes that outer step at
// its end: the gravity impulse spans the outer step's actual length. Without the closing the
// velocities keep the opening kick K/2 a_slow (run_simulation's last row and final snapshot
// carried it before 2026-12-25).
TEST(MultiRate, TheRunsLastOuterStepClosesAtTheEnd) {
  const double h = kepler_period_single_thread() / 2000.0;
  // The velocity error against the single-rate leapfrog of step h after ~2 orbits: the
  // leapfrog of step K's phase error where the run ends on an outer boundary (5.6e-4 at
  // k = 2, 4.5e-3 at k = 5); the same wherever the run ends once its last outer step is
  // closed (an unclosed one left 2.3e-3 and 6.9e-3).
  auto velocity_error = [&](int k, std::uint64_t end_step, double last_fraction, double& energy_err) {
    Particles p = kepler_pair(), ref = kepler_pair();
    const double e0 = kepler_energy(p);
    StepperOptions o = gravity_only(h, k);
    o.end_step = end_step;
    o.main_dt_s = h;
    Stepper s(o), single(gravity_only(h, 1));
    s.compute_initial_accelerations(p, 0, false);
    single.compute_initial_accelerations(ref, 0, false);
    for (std::uint64_t n = 0; n + 1 < end_step; ++n) {
      s.advance(p, n, false);
      single.advance(ref, n, false);
    }
    StepperOptions lo = o;
    lo.dt_s = h * last_fraction;
    Stepper last(lo), last_ref(gravity_only(h * last_fraction, 1));
    last.set_accelerations(s.integrator_state(), p.size());
    last_ref.set_accelerations(single.integrator_state(), ref.size());
    last.advance(p, end_step - 1, false);
    last_ref.advance(ref, end_step - 1, false);
    energy_err = std::abs(kepler_energy(p) / e0 - 1.0);
    double err = 0.0;
    for (int i = 0; i < 2; ++i)
      err = std::max(err, (p.velocity_m_s[i] - ref.velocity_m_s[i]).norm() / ref.velocity_m_s[i].norm());
    return err;
  };
  for (const int k : {2, 5}) {
    double energy_err = 0.0;
    const double on_boundary = velocity_error(k, 4000, 1.0, energy_err);
    for (const std::uint64_t end_step : {std::uint64_t{4000}, std::uint64_t{4001}, std::uint64_t{4003}}) {
      for (const double last_fraction : {1.0, 0.4}) {
        const double err = velocity_error(k, end_step, last_fraction, energy_err);
        const std::string what = "k " + std::to_string(k) + " end " + std::to_string(end_step) + " last " +
                                 std::to_string(last_fraction);
        EXPECT_LT(err, 1.02 * on_boundary) << what;
        EXPECT_LT(energy_err, 4e-4 * k * k / 25.0 + 1e-5) << what;  // leapfrog of step K, two orbits
      }
    }
  }
}

// Between gravity evaluations a step that asks for the potential gets that of the
// current positions (a fresh evaluation), and leaves the kicks alone.
TEST(MultiRate, PotentialBetweenEvaluationsIsThatOfTheCurrentPositions) {
  std::mt19937_64 rng(9);
  std::normal_distribution<double> n01;
  Particles p;
  for (int i = 0; i < 300; ++i)
    p.push_back(i, 1e15, 100.0, 1e5 * Vec3(n01(rng), n01(rng), n01(rng)), Vec3(n01(rng), n01(rng), n01(rng)));
  Particles q = p;
  StepperOptions o = gravity_only(10.0, 4, false);
  Stepper with(o), without(o);
  with.compute_initial_accelerations(p, 0, false);
  without.compute_initial_accelerations(q, 0, false);
  for (std::uint64_t s = 0; s < 6; ++s) {
    with.advance(p, s, s == 1);  // step 1 -> 2 is inside the first outer step
    without.advance(q, s, false);
    if (s == 1) {
      Gravity g(*o.gravity);
      std::vector<Vec3> acc(p.size());
      std::vector<double> phi(p.size());
      g.compute(p.position_m, p.mass_kg, p.radius_m, acc, phi);
      ASSERT_EQ(with.potential_J_kg().size(), p.size());
      for (std::size_t i = 0; i < p.size(); ++i) EXPECT_EQ(with.potential_J_kg()[i], phi[i]);
    }
  }
  EXPECT_EQ(p.position_m, q.position_m);
  EXPECT_EQ(p.velocity_m_s, q.velocity_m_s);
}

// A cold clump of touching spheres with fmm gravity (momentum exact) and contacts at
// k = 4: the gravity kicks and the contact kicks each conserve momentum, so the total
// stays at round-off.
TEST(MultiRate, MomentumStaysExactWithFmmGravity) {
  std::mt19937_64 rng(4);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Particles p;
  const double r = 1000.0, m = 4.0 / 3.0 * units::pi * r * r * r * 1000.0;
  std::uint64_t id = 0;
  for (int i = 0; i < 6; ++i)
    for (int j = 0; j < 6; ++j)
      for (int k = 0; k < 6; ++k)
        p.push_back(id++, m, r, 2050.0 * Vec3(i, j, k) + 20.0 * Vec3(u(rng), u(rng), u(rng)),
                    0.05 * Vec3(u(rng), u(rng), u(rng)));
  StepperOptions o = gravity_only(7.0, 4, false);
  o.gravity->fmm = true;
  ContactParams cp;
  cp.k_n = 1e9;
  o.contacts = make_contact_model(cp, p);
  Stepper s(o);
  s.compute_initial_accelerations(p, 0, false);
  auto momentum = [&] {
    Vec3 P = Vec3::Zero();
    double scale = 0.0;
    for (std::size_t i = 0; i < p.size(); ++i) {
      P += p.mass_kg[i] * p.velocity_m_s[i];
      scale += p.mass_kg[i] * p.velocity_m_s[i].norm();
    }
    return std::pair{P, scale};
  };
  const auto [P0, scale0] = momentum();
  std::uint64_t contacts = 0;
  for (std::uint64_t step = 0; step < 200; ++step) {
    s.advance(p, step, false);
    contacts += s.last_contact_stats().n_contacts;
  }
  const auto [P1, scale1] = momentum();
  EXPECT_GT(contacts, 1000u);  // the clump is held by its contacts
  EXPECT_LT((P1 - P0).norm() / std::max(scale0, scale1), 1e-13);
}

// The contact bookkeeping is kept at every inner step of a multi-rate run as at k = 1: the
// energy the dashpots and sliders dissipate closes E_kin + E_grav + E_elastic + dissipated
// (the potential is that of the current positions at every step), and the running maximum
// overlap is the largest of the steps' own. Dissipative clump under self-gravity.
TEST(MultiRate, DissipatedEnergyAndPeakOverlapAreTalliedAtEveryStep) {
  // 125 spheres of 1 km, 40 m apart, random velocities of ~0.2 m/s.
  const Particles p0 = testing::lattice_clump(5, 1000.0, -0.04, 0.2, 1e-4, 5);
  auto energy = [](const Particles& p, const Stepper& s) {
    double e = testing::kinetic_energy(p) + s.last_contact_stats().elastic_J;
    for (std::size_t i = 0; i < p.size(); ++i) e += 0.5 * p.mass_kg[i] * s.potential_J_kg()[i];
    const DissipatedEnergy d = s.dissipated();
    return std::pair{e, d.normal_J + d.tangential_J + d.rolling_J + d.twisting_J};
  };
  double dissipated_k1 = 0.0;
  for (int every : {1, 4}) {
    Particles p = p0;
    StepperOptions o = gravity_only(7.0, every);
    ContactParams cp;
    cp.k_n = 1e9;
    cp.eps_n = 0.3;
    cp.mu_s = 0.5;
    o.contacts = make_contact_model(cp, p);
    Stepper s(o);
    s.compute_initial_accelerations(p, 0, true);
    const double e0 = energy(p, s).first, ke0 = testing::kinetic_energy(p);
    double worst = 0.0, step_max = 0.0, dissipated = 0.0;
    for (std::uint64_t step = 0; step < 240; ++step) {
      s.advance(p, step, true);
      step_max = std::max(step_max, s.last_contact_stats().max_overlap_fraction);
      const auto [e, d] = energy(p, s);
      worst = std::max(worst, std::abs(e + d - e0));
      dissipated = d;
    }
    std::printf("k = %d: dissipated %.3g of the initial kinetic energy, worst balance %.3g of it, "
                "peak overlap %.3g\n", every, dissipated / ke0, worst / ke0, step_max);
    EXPECT_GT(dissipated, 0.2 * ke0) << every;
    EXPECT_LT(worst, 0.02 * ke0) << every;
    EXPECT_GT(step_max, 0.0) << every;
    EXPECT_EQ(s.running_max_overlap_fraction(), step_max) << every;
    if (every == 1) dissipated_k1 = dissipated;
    else EXPECT_NEAR(dissipated, dissipated_k1, 0.05 * dissipated_k1);
  }
}

// A resting pile of paper spheres (4.19e13 kg, 2150 m, k_n = 1e11, eps_n = 0.5, 9.9 steps
// per collision) held by its own gravity: at k = 5 (K = 23.5 s, half the contact time) the
// impulse scheme's kicks of K/2 a pump the contact oscillation (GRAVITY.md sec. 8), while
// spread hands the contacts the same smooth force as k = 1, and the pile stays at rest.
TEST(MultiRate, SpreadKeepsARestingPileAtRestWhereImpulsePumpsIt) {
  const double m = 4.19e13, r = 2150.0, d = 2.0 * r * (1.0 + 1e-6);
  std::vector<Vec3> sites;
  for (int i = -4; i <= 4; ++i)
    for (int j = -4; j <= 4; ++j)
      for (int l = -4; l <= 4; ++l)
        if ((i + j + l) % 2 == 0) sites.push_back(d / std::sqrt(2.0) * Vec3(i, j, l));
  const Vec3 off(0.31 * r, 0.17 * r, 0.05 * r);  // the 80 sites nearest off: a lumpy ball
  std::sort(sites.begin(), sites.end(),
            [&](const Vec3& a, const Vec3& b) { return (a - off).squaredNorm() < (b - off).squaredNorm(); });
  Particles p0;
  for (std::size_t i = 0; i < 80; ++i) p0.push_back(i + 1, m, r, sites[i], Vec3::Zero());
  auto kinetic_left = [&](int k, MultirateScheme scheme) {
    Particles p = p0;
    StepperOptions o = gravity_only(4.7, k, true, scheme);
    ContactParams cp;
    cp.k_n = 1.0e11;
    cp.eps_n = 0.5;
    cp.min_steps_per_collision = 9.0;
    o.contacts = make_contact_model(cp, p);
    Stepper s(o);
    s.compute_initial_accelerations(p, 0, false);
    double peak = 0.0, last = 0.0;
    const int steps = 2000;
    for (int n = 0; n < steps; ++n) {
      s.advance(p, static_cast<std::uint64_t>(n), false);
      const double ke = testing::kinetic_energy(p);
      peak = std::max(peak, ke);
      if (n >= steps - 100) last = std::max(last, ke);  // whole outer steps
    }
    return last / peak;
  };
  const double k1 = kinetic_left(1, MultirateScheme::spread);
  const double spread5 = kinetic_left(5, MultirateScheme::spread), impulse5 = kinetic_left(5, MultirateScheme::impulse);
  std::printf("kinetic energy left / peak: k = 1 %.3g, k = 5 spread %.3g, impulse %.3g\n", k1, spread5, impulse5);
  EXPECT_LT(k1, 1e-6);
  EXPECT_LT(spread5, 1e-6);
  EXPECT_GT(impulse5, 1e-3);
}

// A spread run restarted inside an outer step from its integrator state (which keeps the outer
// step's opening gravity) continues bit for bit; a state without it cannot be continued there,
// and says so; at an outer-step boundary it needs none (gravity is recomputed from the positions).
TEST(MultiRate, SpreadRestartsInsideAnOuterStepFromTheKeptOpeningGravity) {
  const Particles p0 = testing::lattice_clump(4, 1000.0, -0.04, 0.2, 1e-4, 8);
  StepperOptions o = gravity_only(7.0, 5);
  ASSERT_EQ(o.gravity->multirate, MultirateScheme::spread) << "the default";
  ContactParams cp;
  cp.k_n = 1e9;
  cp.eps_n = 0.5;
  cp.mu_s = 0.5;
  o.contacts = make_contact_model(cp, p0);
  for (const std::uint64_t stop : {std::uint64_t{7}, std::uint64_t{10}}) {
    SCOPED_TRACE("stopped at " + std::to_string(stop));
    Particles a = p0;
    Stepper s(o);
    s.compute_initial_accelerations(a, 0, false);
    for (std::uint64_t n = 0; n < stop; ++n) s.advance(a, n, false);
    const IntegratorState state = s.integrator_state();
    ASSERT_EQ(state.slow_acceleration_m_s2.size(), a.size());
    Particles b = a;
    Stepper t(o);
    t.set_accelerations(state, b.size());
    if (s.contacts() && t.contacts()) t.contacts()->set_history(s.contacts()->history());
    for (std::uint64_t n = stop; n < 30; ++n) {
      s.advance(a, n, false);
      t.advance(b, n, false);
    }
    EXPECT_EQ(a.position_m, b.position_m);
    EXPECT_EQ(a.velocity_m_s, b.velocity_m_s);

    IntegratorState without = state;
    without.slow_acceleration_m_s2.clear();
    Particles c = p0;
    Stepper u(o);
    u.compute_initial_accelerations(c, 0, false);
    for (std::uint64_t n = 0; n < stop; ++n) u.advance(c, n, false);
    Stepper v(o);
    v.set_accelerations(without, c.size());
    const std::string e = testing::error_of<Error>([&] { v.advance(c, stop, false); });
    if (stop % 5 == 0)
      EXPECT_EQ(e, "(no error)");
    else
      EXPECT_NE(e.find("slow_acceleration"), std::string::npos) << e;
  }
}

// The near split ([gravity] near_reach, gravity_near.hpp): a tight binary (centres 1.5
// (r1 + r2) apart, period 5.7 h) well inside near_reach takes all its gravity at every step
// (the outer step's part, gravity - near, is zero up to rounding), so at k = 20, where the
// plain multi-rate step is the leapfrog of K = P / 20, it follows the k = 1 orbit.
TEST(MultiRate, APairInsideTheNearReachIsSteppedAsAtEveryStep) {
  const double r = 1000.0, m1 = 4.0e15, m2 = 1.0e15, sep = 1.5 * 2.0 * r, mt = m1 + m2;
  const double v = std::sqrt(G * mt / sep), period = 2.0 * units::pi * sep / v;
  Particles p0;
  p0.push_back(1, m1, r, Vec3(-m2 / mt * sep, 0, 0), Vec3(0, -m2 / mt * v, 0));
  p0.push_back(2, m2, r, Vec3(m1 / mt * sep, 0, 0), Vec3(0, m1 / mt * v, 0));
  const double h = period / 400.0;
  auto run = [&](int k, double reach) {
    Particles p = p0;
    StepperOptions o = gravity_only(h, k);
    o.gravity->near_reach = reach;
    o.gravity->near_taper = 1.0;
    Stepper s(o);
    s.compute_initial_accelerations(p, 0, false);
    for (std::uint64_t n = 0; n < 800; ++n) s.advance(p, n, false);  // two orbits
    return p;
  };
  const Particles k1 = run(1, 0.0), plain = run(20, 0.0), split = run(20, 3.0);
  const Particles k1_reach = run(1, 3.0);
  EXPECT_EQ(k1_reach.position_m, k1.position_m) << "near_reach acts only at every_steps > 1";
  const double plain_err = (plain.position_m[1] - k1.position_m[1]).norm() / sep;
  const double split_err = (split.position_m[1] - k1.position_m[1]).norm() / sep;
  std::printf("position error after two orbits / separation: plain k = 20 %.3g, with near split %.3g\n",
              plain_err, split_err);
  EXPECT_GT(plain_err, 1e-2);
  EXPECT_LT(split_err, 1e-9);
}

// ---- Restarts through the run loop (cairn run / --resume) ----

using test::quiet;
using testing::TempDir;

// 125 spheres of 1 km, 300 m apart, falling inward onto each other (frictional contacts
// within tens of steps).
std::string write_clump(const std::string& path) {
  Snapshot snap;
  snap.particles = testing::lattice_clump(5, 1000.0, -0.3, 0.5, 1e-3, 2024);
  const Vec3 centre = 0.5 * (snap.particles.position_m.front() + snap.particles.position_m.back());
  for (std::size_t i = 0; i < snap.particles.size(); ++i) {
    snap.particles.position_m[i] -= centre;
    snap.particles.velocity_m_s[i] -= snap.particles.position_m[i] / 3000.0;
  }
  write_snapshot(path, snap);
  return path;
}

std::string clump_scene(const std::string& initial, int every) {
  return "initial = \"" + initial + "\"\n"
         "[run]\nt_end_s = 700.0\ndt_s = 7.0\noutput_every_s = 350.0\nseed = 3\ndiagnostics_every_steps = 10\n"
         "[gravity]\ntheta = 0.5\nevery_steps = " + std::to_string(every) + "\n"
         "[contacts]\nk_n = 1.0e9\neps_n = 0.5\neps_t = 0.5\nmu_s = 0.5\nmu_r = 0.5\nmu_t = 0.5\n";
}

Snapshot snap_at(const std::string& dir, std::uint64_t step) {
  return read_snapshot((fs::path(dir) / snapshot_file_name(step)).string());
}

void expect_same_state(const Snapshot& a, const Snapshot& b, bool contacts) {
  EXPECT_EQ(a.step, b.step);
  testing::expect_same_motion(a.particles, b.particles);
  ASSERT_TRUE(a.integrator && b.integrator);
  testing::expect_same_integrator(*a.integrator, *b.integrator);
  if (!contacts) return;
  ASSERT_TRUE(a.contacts && b.contacts);
  testing::expect_same_members(*a.contacts, *b.contacts, "id_a shear_m", &ContactHistory::id_a, &ContactHistory::shear_m);
}

// The run of scene into dir, stopped after step stop (its snapshot there), and the resume of a
// run folder with its log.
std::string run_stopped_at(const Scene& scene, std::uint64_t stop, const std::string& dir) {
  RunOptions options = quiet();
  options.should_stop = [stop](std::uint64_t step) { return step == stop; };
  EXPECT_TRUE(run_simulation(scene, dir, options).interrupted);
  return dir;
}

std::string resume_logged(const std::string& dir) {
  std::ostringstream log;
  RunOptions logged = quiet();
  logged.log = &log;
  resume_simulation(dir, logged);
  return log.str();
}

// 2n steps against n + resume + n, at k = 5: stops at step 37 (inside an outer step)
// and 40 (a boundary, where the resume recomputes gravity from the positions), on the
// frictional clump; and on a rotating cloud in the Hill frame (the Coriolis half-kick),
// stopped at 23 and 25.
TEST(MultiRate, RestartsAreBitExactInsideAndAtOuterStepBoundaries) {
  TempDir tmp("multirate_restart");
  const std::string ics = write_clump(tmp.file("clump.h5"));
  const std::string hill =
      "[run]\nt_end_s = 2.0e4\ndt_s = 500.0\noutput_every_s = 1.0e4\nseed = 5\ndiagnostics_every_steps = 10\n"
      "[cloud]\nn_particles = 300\nf_rotation = 0.8\n[gravity]\ntheta = 0.5\nevery_steps = 5\n[tides]\nenabled = true\n";
  struct Case {
    std::string name, text;
    std::uint64_t stops[2], compare[2];
    bool contacts;
  };
  const Case cases[] = {{"clump", clump_scene(ics, 5), {37, 40}, {50, 100}, true},
                        {"hill", hill, {23, 25}, {40, 40}, false}};
  for (const Case& c : cases) {
    const Scene scene = parse_scene_text(c.text, c.name + ".toml");
    ASSERT_TRUE(scene.gravity && scene.gravity->every_steps == 5u);
    run_simulation(scene, tmp.file(c.name + "_full"), quiet());
    for (std::uint64_t stop_at : c.stops) {
      const std::string dir = tmp.file(c.name + "_split" + std::to_string(stop_at));
      RunOptions stop = quiet();
      stop.should_stop = [stop_at](std::uint64_t step) { return step == stop_at; };
      const RunResult first = run_simulation(scene, dir, stop);
      ASSERT_TRUE(first.interrupted) << c.name;
      if (c.contacts) {
        const Snapshot at_stop = snap_at(dir, stop_at);
        ASSERT_TRUE(at_stop.contacts.has_value());
        ASSERT_GT(at_stop.contacts->size(), 0u) << "no contacts at the restart point";
      }
      resume_simulation(dir, quiet());
      for (std::uint64_t at : c.compare) {
        SCOPED_TRACE(c.name + " stopped at " + std::to_string(stop_at) + ", compared at " + std::to_string(at));
        expect_same_state(snap_at(tmp.file(c.name + "_full"), at), snap_at(dir, at), c.contacts);
      }
    }
  }
}

// A resume keeps the k the run was stepped with (the outer steps are fixed by the step number
// and k, so another k would kick gravity out of phase): a run made at k = 2 whose scene.toml
// no longer says so (the default is 1) continues at k = 2 from the snapshot's record, bit for
// bit; a scene that sets another k is refused, and a snapshot without the record (written
// before it existed) is stepped with the scene's k.
TEST(MultiRate, AResumeKeepsTheKTheRunWasSteppedWith) {
  TempDir tmp("multirate_resume_k");
  const std::string ics = write_clump(tmp.file("clump.h5"));
  const std::string text = clump_scene(ics, 2);
  const Scene scene = parse_scene_text(text, "k2.toml");
  run_simulation(scene, tmp.file("full"), quiet());
  ASSERT_TRUE(snap_at(tmp.file("full"), 50).integrator.has_value());
  EXPECT_EQ(snap_at(tmp.file("full"), 50).integrator->every_steps, 2u);
  std::string defaulted = text;
  defaulted.erase(defaulted.find("every_steps = 2\n"), std::string("every_steps = 2\n").size());
  ASSERT_EQ(parse_scene_text(defaulted, "d.toml").gravity->every_steps, 1u);
  auto split_at_37 = [&](const std::string& name) { return run_stopped_at(scene, 37, tmp.file(name)); };
  {
    const std::string dir = split_at_37("split");
    testing::write_text(fs::path(dir) / "scene.toml", defaulted);
    const std::string log = resume_logged(dir);
    EXPECT_NE(log.find("continuing with [gravity] every_steps = 2"), std::string::npos) << log;
    for (std::uint64_t at : {50u, 100u}) {
      SCOPED_TRACE("compared at " + std::to_string(at));
      expect_same_state(snap_at(tmp.file("full"), at), snap_at(dir, at), true);
    }
  }
  {  // no record: the scene's k (here the run's own), bit for bit as well
    const std::string dir = split_at_37("split_old");
    const std::string stop_path = (fs::path(dir) / snapshot_file_name(37)).string();
    Snapshot old = read_snapshot(stop_path);
    old.integrator->every_steps = 0;
    write_snapshot(stop_path, old);
    ASSERT_EQ(read_snapshot(stop_path).integrator->every_steps, 0u);
    resume_simulation(dir, quiet());
    expect_same_state(snap_at(tmp.file("full"), 100), snap_at(dir, 100), true);
  }
  {  // a scene that sets another k: refused, naming the key and the k to use
    const std::string dir = split_at_37("split_k3");
    testing::write_text(fs::path(dir) / "scene.toml", clump_scene(ics, 3));
    const std::string e = testing::error_of<Error>([&] { resume_simulation(dir, quiet()); });
    EXPECT_NE(e.find("every_steps = 2 to resume"), std::string::npos) << e;
  }
}

// A resume keeps the multirate scheme the run was stepped with (a k > 1 snapshot holds
// /integrator/slow_acceleration exactly when it was stepped with "spread"): an impulse run whose
// scene.toml no longer names the scheme continues with impulse, bit for bit; a scene that names
// the other scheme is refused.
TEST(MultiRate, AResumeKeepsTheSchemeTheRunWasSteppedWith) {
  TempDir tmp("multirate_resume_scheme");
  const std::string ics = write_clump(tmp.file("clump.h5"));
  std::string impulse = clump_scene(ics, 2);
  impulse.insert(impulse.find("every_steps = 2\n"), "multirate = \"impulse\"\n");
  const Scene scene = parse_scene_text(impulse, "impulse.toml");
  ASSERT_EQ(scene.gravity->multirate, MultirateScheme::impulse);
  run_simulation(scene, tmp.file("full"), quiet());
  EXPECT_TRUE(snap_at(tmp.file("full"), 50).integrator->slow_acceleration_m_s2.empty());
  auto split_at_37 = [&](const std::string& name) { return run_stopped_at(scene, 37, tmp.file(name)); };
  {
    const std::string dir = split_at_37("defaulted");
    testing::write_text(fs::path(dir) / "scene.toml", clump_scene(ics, 2));  // no multirate: the default, spread
    const std::string log = resume_logged(dir);
    EXPECT_NE(log.find("continuing with [gravity] multirate = \"impulse\""), std::string::npos) << log;
    for (std::uint64_t at : {50u, 100u}) {
      SCOPED_TRACE("compared at " + std::to_string(at));
      expect_same_state(snap_at(tmp.file("full"), at), snap_at(dir, at), true);
    }
  }
  {
    const std::string dir = split_at_37("named");
    std::string spread = clump_scene(ics, 2);
    spread.insert(spread.find("every_steps = 2\n"), "multirate = \"spread\"\n");
    testing::write_text(fs::path(dir) / "scene.toml", spread);
    const std::string e = testing::error_of<Error>([&] { resume_simulation(dir, quiet()); });
    EXPECT_NE(e.find("set multirate = \"impulse\" to resume"), std::string::npos) << e;
  }
}

// Multi-rate changes the trajectory (it is not k = 1), but not by much on this clump:
// a run at k = 5 ends within a small fraction of the particle radius of k = 1's.
TEST(MultiRate, ChangesTheRunAndStaysClose) {
  TempDir tmp("multirate_close");
  const std::string ics = write_clump(tmp.file("clump.h5"));
  run_simulation(parse_scene_text(clump_scene(ics, 1), "k1.toml"), tmp.file("k1"), quiet());
  run_simulation(parse_scene_text(clump_scene(ics, 5), "k5.toml"), tmp.file("k5"), quiet());
  const Snapshot a = snap_at(tmp.file("k1"), 50), b = snap_at(tmp.file("k5"), 50);
  double worst = 0.0;
  for (std::size_t i = 0; i < a.particles.size(); ++i)
    worst = std::max(worst, (a.particles.position_m[i] - b.particles.position_m[i]).norm());
  EXPECT_GT(worst, 0.0);
  EXPECT_LT(worst, 0.1 * 1000.0);
}

TEST(MultiRate, SceneKeyIsRangeChecked) {
  const std::string base = "[run]\nt_end_s = 10.0\ndt_s = 1.0\n[cloud]\nn_particles = 10\n[gravity]\n";
  EXPECT_EQ(parse_scene_text(base, "a.toml").gravity->every_steps, 1u);
  EXPECT_EQ(parse_scene_text(base + "every_steps = 20\n", "a.toml").gravity->every_steps, 20u);
  for (const char* bad : {"every_steps = 0\n", "every_steps = 2.5\n", "every_steps = 5000\n"})
    EXPECT_NE(testing::scene_error_of(base + bad, "bad.toml").find("every_steps"), std::string::npos) << bad;
  GravityOptions g;
  g.every_steps = 0;
  EXPECT_THROW(validate(g), Error);
}

TEST(MultiRate, SchemeAndNearKeysAreChecked) {
  const std::string base = "[run]\nt_end_s = 10.0\ndt_s = 1.0\n[cloud]\nn_particles = 10\n[gravity]\nevery_steps = 5\n";
  const Scene defaults = parse_scene_text(base, "a.toml");
  EXPECT_EQ(defaults.gravity->multirate, MultirateScheme::spread);
  EXPECT_FALSE(defaults.gravity->multirate_given);
  EXPECT_EQ(defaults.gravity->near_reach, 0.0);
  const Scene set = parse_scene_text(base + "multirate = \"impulse\"\nnear_reach = 3.0\nnear_taper = 0.5\n", "b.toml");
  EXPECT_EQ(set.gravity->multirate, MultirateScheme::impulse);
  EXPECT_TRUE(set.gravity->multirate_given);
  EXPECT_EQ(set.gravity->near_reach, 3.0);
  EXPECT_EQ(set.gravity->near_taper, 0.5);
  const std::pair<const char*, const char*> bad[] = {{"multirate = \"smooth\"\n", "multirate"},
                                                     {"near_reach = 4.5\n", "near_reach"},
                                                     {"near_reach = -1.0\n", "near_reach"},
                                                     {"near_reach = 1.5\nnear_taper = 1.5\n", "near_taper"},
                                                     {"near_reach = 0.5\n", "near_taper"}};
  for (const auto& [text, key] : bad) {
    const std::string e = testing::scene_error_of(base + text, "bad.toml");
    EXPECT_NE(e.find(key), std::string::npos) << text << ": " << e;
    EXPECT_NE(e.find("bad.toml"), std::string::npos) << e;
  }
}


}  // namespace
}  // namespace cairn
