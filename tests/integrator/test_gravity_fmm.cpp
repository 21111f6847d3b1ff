// Dual-tree (falcON-style) gravity, GravityOptions::fmm (integrator/gravity_fmm.cpp):
// force and potential errors against the direct sum on a uniform ball and on a clumpy
// set of aggregates in contact, total momentum to round-off (where the one-sided tree
// is not), thread-count independence, and a resting self-gravitating pile that stays
// at rest with fmm.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include <unistd.h>

#include <Eigen/Dense>

#include "core/scene.hpp"
#include "integrator/contacts.hpp"
#include "integrator/gravity.hpp"
#include "gravity_testing.hpp"
#include "integrator/leapfrog.hpp"
#include "integrator/simulation.hpp"

namespace {

using cairn::Gravity;
using cairn::GravityOptions;
using cairn::Vec3;
using namespace cairn::test;  // clouds and error measures (gravity_testing.hpp)

// Ten aggregates of touching spheres (radius 1e4 m, centres on a jittered cubic lattice of
// spacing 1.98 r, so neighbours overlap by 1 %) at random places in a 1e6 m ball, plus 20 %
// of the particles spread uniformly: a collapsed-like, strongly clustered distribution.
Cloud clumpy(std::size_t n, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const double r = 1.0e4, m = 1.0e12;
  Cloud c;
  const std::size_t n_clumped = n * 4 / 5, per_clump = n_clumped / 10;
  const int side = static_cast<int>(std::ceil(std::cbrt(static_cast<double>(per_clump)))) + 1;
  for (int k = 0; k < 10; ++k) {
    Vec3 centre;
    do centre = Vec3(u(rng), u(rng), u(rng));
    while (centre.squaredNorm() > 0.6);
    centre *= 1.0e6;
    std::size_t placed = 0;
    for (int i = 0; i < side && placed < per_clump; ++i)
      for (int j = 0; j < side && placed < per_clump; ++j)
        for (int l = 0; l < side && placed < per_clump; ++l, ++placed) {
          const Vec3 jitter(u(rng), u(rng), u(rng));
          c.position_m.push_back(centre + 1.98 * r * Vec3(i, j, l) + 1e-3 * r * jitter);
          c.mass_kg.push_back(m);
          c.radius_m.push_back(r);
        }
  }
  while (c.size() < n) {
    const Vec3 p(u(rng), u(rng), u(rng));
    if (p.squaredNorm() > 1.0) continue;
    c.position_m.push_back(1.0e6 * p);
    c.mass_kg.push_back(m);
    c.radius_m.push_back(r);
  }
  return c;
}

// |sum m a| / sum m |a|: zero for exactly pairwise-antisymmetric forces.
double momentum_error(const Cloud& c, const std::vector<Vec3>& acc) {
  Vec3 p = Vec3::Zero();
  double scale = 0.0;
  for (std::size_t i = 0; i < c.size(); ++i) {
    p += c.mass_kg[i] * acc[i];
    scale += c.mass_kg[i] * acc[i].norm();
  }
  return p.norm() / scale;
}

GravityOptions fmm_options(double theta) {
  GravityOptions o;
  o.fmm = true;
  o.theta = theta;
  return o;
}

std::vector<Vec3> compute(const Cloud& c, const GravityOptions& o, std::vector<double>* pot = nullptr) {
  Gravity g(o);
  std::vector<Vec3> acc(c.size());
  if (pot) pot->resize(c.size());
  g.compute(c.position_m, c.mass_kg, c.radius_m, acc, pot ? std::span<double>(*pot) : std::span<double>());
  return acc;
}

// Both clouds (1e4 particles) and their direct sums, shared by the tests below.
class FmmVsDirect : public ::testing::Test {
 protected:
  struct Case {
    Cloud cloud;
    std::vector<Vec3> acc;
    std::vector<double> pot;
  };
  static void SetUpTestSuite() {
    cases_ = new std::vector<Case>(2);
    (*cases_)[0].cloud = uniform_ball(10000, 42);
    (*cases_)[1].cloud = clumpy(10000, 7);
    for (Case& k : *cases_) {
      k.acc.resize(k.cloud.size());
      k.pot.resize(k.cloud.size());
      cairn::gravity_direct(k.cloud.position_m, k.cloud.mass_kg, k.cloud.radius_m, GravityOptions{}.G, k.acc,
                            k.pot);
    }
  }
  static void TearDownTestSuite() {
    delete cases_;
    cases_ = nullptr;
  }
  static std::vector<Case>* cases_;
};
std::vector<FmmVsDirect::Case>* FmmVsDirect::cases_ = nullptr;

TEST_F(FmmVsDirect, ClumpyCloudHasAggregatesInContact) {
  const Cloud& c = (*cases_)[1].cloud;
  // Neighbours in a clump overlap by 1 % of the radius (the spline kernel is exercised).
  const double d = (c.position_m[1] - c.position_m[0]).norm();
  EXPECT_LT(d, c.radius_m[0] + c.radius_m[1]);
}

// Error bounds per theta, median and 99th percentile, about twice the measured values
// (GRAVITY.md 7.4: uniform 7.7e-5 / 2.7e-4 / 6.2e-4 / 1.2e-3 median at theta = 0.3 ... 0.6,
// clumpy 2.0e-4 / 5.5e-4 / 1.3e-3 / 2.5e-3); the error must also fall as theta falls.
TEST_F(FmmVsDirect, ForceErrorsWithinBoundsAndFallWithTheta) {
  struct Bound {
    double theta, median, p99;
  };
  const std::vector<std::vector<Bound>> per_cloud = {
      {{0.3, 1.5e-4, 1.2e-3}, {0.4, 5e-4, 3.5e-3}, {0.5, 1.2e-3, 8e-3}, {0.6, 2.4e-3, 1.6e-2}},
      {{0.3, 4e-4, 8e-3}, {0.4, 1.1e-3, 2.2e-2}, {0.5, 2.6e-3, 4.4e-2}, {0.6, 5e-3, 8e-2}}};
  for (std::size_t k = 0; k < cases_->size(); ++k) {
    const Case& cs = (*cases_)[k];
    double previous = 0.0;
    for (const Bound& b : per_cloud[k]) {
      const std::vector<double> e = relative_errors(compute(cs.cloud, fmm_options(b.theta)), cs.acc);
      const double med = quantile(e, 0.5), p99 = quantile(e, 0.99);

      EXPECT_LT(med, b.median) << "cloud " << k << " theta " << b.theta;
      EXPECT_LT(p99, b.p99) << "cloud " << k << " theta " << b.theta;
      EXPECT_GT(med, previous) << "cloud " << k << " theta " << b.theta;
      previous = med;
    }
  }
}

TEST_F(FmmVsDirect, ThetaZeroIsTheExactSum) {
  for (const Case& cs : *cases_) {
    const std::vector<double> e = relative_errors(compute(cs.cloud, fmm_options(0.0)), cs.acc);
    EXPECT_LT(*std::max_element(e.begin(), e.end()), 1e-11);
  }
}

// Mutual cell-cell terms and symmetric near pairs: sum m a = 0 to round-off, while the
// tree's one-sided cell terms leave a residual of the order of its force error.
TEST_F(FmmVsDirect, TotalMomentumIsConservedToRoundOff) {
  for (std::size_t k = 0; k < cases_->size(); ++k) {
    const Case& cs = (*cases_)[k];
    for (double theta : {0.3, 0.5, 0.7, 1.0}) {
      const GravityOptions o = fmm_options(theta);
      Gravity g(o);
      std::vector<Vec3> acc(cs.cloud.size());
      g.compute(cs.cloud.position_m, cs.cloud.mass_kg, cs.cloud.radius_m, acc);
      EXPECT_GT(g.counters().cell_interactions, 0u);  // the far field is exercised
      EXPECT_LT(momentum_error(cs.cloud, acc), 1e-14) << "cloud " << k << " theta " << theta;
    }
    GravityOptions tree;
    tree.theta = 0.5;
    EXPECT_GT(momentum_error(cs.cloud, compute(cs.cloud, tree)), 1e-9) << "cloud " << k;
    EXPECT_LT(momentum_error(cs.cloud, cs.acc), 1e-14) << "cloud " << k;  // the exact sum
  }
}

// The potential from the same expansions (to third order) and the exact near pairs.
TEST_F(FmmVsDirect, PotentialMatchesDirectSum) {
  for (const Case& cs : *cases_) {
    std::vector<double> pot;
    compute(cs.cloud, fmm_options(0.5), &pot);
    std::vector<double> e(pot.size());
    double w = 0.0, w_ref = 0.0;
    for (std::size_t i = 0; i < pot.size(); ++i) {
      e[i] = std::abs(pot[i] - cs.pot[i]) / std::abs(cs.pot[i]);
      w += 0.5 * cs.cloud.mass_kg[i] * pot[i];
      w_ref += 0.5 * cs.cloud.mass_kg[i] * cs.pot[i];
    }
    EXPECT_LT(quantile(e, 0.5), 1e-4);
    EXPECT_LT(quantile(e, 0.99), 1e-3);
    EXPECT_NEAR(w / w_ref, 1.0, 1e-4);  // total potential energy
  }
}

// Above the 2e4-particle threshold, so the build and the near field run threaded.
TEST(Fmm, BitIdenticalForOneAndTwoThreadsAndRepeatedCalls) {
  const Cloud c = uniform_ball(30000, 3);
  Gravity g(fmm_options(0.5));
  std::vector<Vec3> one(c.size()), two(c.size()), again(c.size());
  std::vector<double> p_one(c.size()), p_two(c.size());
  set_threads(1);
  g.compute(c.position_m, c.mass_kg, c.radius_m, one, p_one);
  set_threads(2);
  g.compute(c.position_m, c.mass_kg, c.radius_m, two, p_two);
  g.compute(c.position_m, c.mass_kg, c.radius_m, again);
  set_threads(1);
  EXPECT_TRUE(bitwise_equal(one, two));
  EXPECT_TRUE(bitwise_equal(one, again));
  EXPECT_EQ(std::memcmp(p_one.data(), p_two.data(), p_one.size() * sizeof(double)), 0);
}

TEST(Fmm, PortableScalarKernelsAgreeWithAvx512) {
  const Cloud c = uniform_ball(3000, 5);
  GravityOptions o = fmm_options(0.5);
  const std::vector<Vec3> a = compute(c, o);
  o.simd = false;
  const std::vector<double> e = relative_errors(compute(c, o), a);
  EXPECT_LT(*std::max_element(e.begin(), e.end()), 1e-12);
}

// Shifting the cloud by far more than its size changes the forces only at round-off of
// the shifted coordinates (the tree works in its own frame).
TEST(Fmm, ShiftingAllPositionsChangesOnlyRoundOff) {
  Cloud c = uniform_ball(3000, 9);
  const std::vector<Vec3> a = compute(c, fmm_options(0.5));
  for (Vec3& x : c.position_m) x += Vec3(3.0e7, -2.0e7, 1.0e7);
  const std::vector<double> e = relative_errors(compute(c, fmm_options(0.5)), a);
  EXPECT_LT(quantile(e, 0.5), 1e-7);
}

TEST(Fmm, TwoBodyClosedFormAndBadOptions) {
  Cloud c;
  c.position_m = {Vec3(0, 0, 0), Vec3(3.0, 4.0, 0.0)};
  c.mass_kg = {2.0, 5.0};
  c.radius_m = {0.1, 0.1};
  GravityOptions o = fmm_options(0.5);
  o.G = 1.0;
  std::vector<double> pot;
  const std::vector<Vec3> a = compute(c, o, &pot);
  // a_0 = G m_1 d / |d|^3 with |d| = 5; Phi_0 = -G m_1 / 5.
  EXPECT_NEAR((a[0] - 5.0 * Vec3(3.0, 4.0, 0.0) / 125.0).norm(), 0.0, 1e-15);
  EXPECT_NEAR(pot[0], -1.0, 1e-15);
  GravityOptions bad = fmm_options(0.5);
  bad.fmm_leaf_size = 0;
  EXPECT_THROW(Gravity{bad}, std::exception);
}

TEST(Fmm, SceneChoosesTheMethod) {
  const cairn::Scene s = cairn::parse_scene_text(
      "[run]\nt_end_s = 10.0\ndt_s = 1.0\n[cloud]\nn_particles = 10\nmass_kg = 1e10\n"
      "[gravity]\nmethod = \"fmm\"\n",
      "fmm.toml");
  ASSERT_TRUE(s.gravity.has_value());
  EXPECT_TRUE(s.gravity->use_fmm);
  EXPECT_FALSE(s.gravity->use_direct);
}

// `[gravity] method = "fmm"` reaches the run loop: the forces checked at the start come
// from fmm, cell pairs are used, and the run's total momentum moves only at round-off
// (the tree's one-sided cells move it at ~its force error).
TEST(Fmm, RunLoopUsesFmmFromTheScene) {
  namespace fs = std::filesystem;
  const fs::path dir = fs::temp_directory_path() / ("cairn_test_fmm_run_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  auto run = [&](const std::string& method, std::string& log_text) {
    const std::string text =
        "[run]\nt_end_s = 2000.0\ndt_s = 100.0\noutput_every_s = 2000.0\ndiagnostics_every_steps = 10\n"
        "[cloud]\nn_particles = 3000\nmass_kg = 4.19e18\n[gravity]\ntheta = 0.5\nmethod = \"" + method + "\"\n";
    cairn::RunOptions o;
    o.progress = cairn::ProgressMode::quiet;
    o.check_forces = true;
    std::ostringstream log;
    o.log = &log;
    const cairn::RunResult r =
        cairn::run_simulation(cairn::parse_scene_text(text, method + ".toml"), (dir / method).string(), o);
    log_text = log.str();
    return r;
  };
  std::string fmm_log, tree_log;
  const cairn::RunResult f = run("fmm", fmm_log);
  const cairn::RunResult t = run("tree", tree_log);
  fs::remove_all(dir);
  EXPECT_NE(fmm_log.find("check-forces: fmm"), std::string::npos) << fmm_log;
  EXPECT_NE(tree_log.find("check-forces: tree"), std::string::npos) << tree_log;
  EXPECT_GT(f.gravity_counters.cell_interactions, 0u);
  ASSERT_TRUE(f.check_forces_median.has_value());
  EXPECT_LT(*f.check_forces_median, 2e-3);
  ASSERT_TRUE(f.errors.has_value() && t.errors.has_value());
  EXPECT_LT(f.errors->momentum, 1e-13);
  EXPECT_GT(t.errors->momentum, 100.0 * f.errors->momentum);
}

// ---------------------------------------------------------------- resting pile

struct PileMotion {
  double drift_m_s;  // |centre-of-mass velocity|
  double spin_rad_s; // |I^-1 L| about the centre of mass (orbital + spins)
  std::uint64_t cell_interactions;
};

// 200 paper spheres (4.19e13 kg, 2.15 km, k_n = 1e11, eps_n = 0.5, frictionless) packed on a
// close-packed lattice into a ball, touching, at rest; gravity and contacts for `steps`
// steps of the paper's 4.7 s (the pile settles in a few hundred).
PileMotion run_pile(const GravityOptions& gravity, int steps) {
  const double m = 4.19e13, r = 2150.0;
  std::vector<Vec3> sites;
  const double d = 2.0 * r * (1.0 + 1e-6);
  for (int i = -6; i <= 6; ++i)
    for (int j = -6; j <= 6; ++j)
      for (int k = -6; k <= 6; ++k) {
        // fcc: a cubic lattice of spacing d sqrt(2) with points where i + j + k is even
        if ((i + j + k) % 2 != 0) continue;
        sites.push_back(d / std::sqrt(2.0) * Vec3(i, j, k));
      }
  // The 200 sites closest to a point off the lattice symmetry (so the pile is lopsided).
  const Vec3 off(0.31 * r, 0.17 * r, 0.05 * r);
  std::sort(sites.begin(), sites.end(), [&](const Vec3& a, const Vec3& b) {
    return (a - off).squaredNorm() < (b - off).squaredNorm();
  });
  cairn::Particles p;
  for (std::size_t i = 0; i < 200; ++i) p.push_back(i + 1, m, r, sites[i], Vec3::Zero());

  cairn::ContactParams cp;
  cp.k_n = 1.0e11;
  cp.eps_n = 0.5;
  cp.eps_t = 1.0;
  cp.min_steps_per_collision = 9.0;
  cairn::StepperOptions so;
  so.dt_s = 4.7;
  so.gravity = gravity;
  so.contacts = cairn::make_contact_model(cp, p);
  cairn::Stepper stepper(so);
  stepper.compute_initial_accelerations(p, 0, false);
  for (int s = 0; s < steps; ++s) stepper.advance(p, static_cast<std::uint64_t>(s), false);

  const Vec3 com = cairn::centre_of_mass_m(p);
  const Vec3 vcom = cairn::centre_of_mass_velocity_m_s(p);
  Vec3 L = Vec3::Zero();
  Eigen::Matrix3d I = Eigen::Matrix3d::Zero();
  for (std::size_t i = 0; i < p.size(); ++i) {
    const Vec3 x = p.position_m[i] - com;
    const double self = 0.4 * p.mass_kg[i] * p.radius_m[i] * p.radius_m[i];  // uniform sphere
    L += p.mass_kg[i] * x.cross(p.velocity_m_s[i] - vcom) + self * p.spin_rad_s[i];
    I += p.mass_kg[i] * (x.squaredNorm() * Eigen::Matrix3d::Identity() - x * x.transpose()) +
         self * Eigen::Matrix3d::Identity();
  }
  return {vcom.norm(), (I.inverse() * L).norm(), stepper.gravity()->counters().cell_interactions};
}

// Issue 12: with the one-sided tree (theta = 0.5) the pile drifts and spins up; with the
// mutual interactions (default cells, theta = 0.5) it stays at rest: drift <= 1e-6 m/s,
// spin <= 1e-9 rad/s. Momentum is exact; angular momentum is not (the truncated far field
// is not central), so the spin is small but not round-off (GRAVITY.md 7.5).
TEST(FmmPile, RestingPileStaysAtRest) {
  constexpr int kSteps = 3000;  // 1.4e4 s, ~300 collision times
  set_threads(1);  // 200 particles: every phase runs on one thread anyway
  const PileMotion f = run_pile(fmm_options(0.5), kSteps);
  EXPECT_GT(f.cell_interactions, 0u);  // the far field is exercised
  EXPECT_LT(f.drift_m_s, 1e-6);
  EXPECT_LT(f.spin_rad_s, 1e-9);
  GravityOptions tree;
  tree.theta = 0.5;
  tree.leaf_size = 4;
  tree.group_size = 8;
  const PileMotion t = run_pile(tree, kSteps);
  EXPECT_GT(t.drift_m_s, 1e-5);  // the check can fail: the tree drifts (2e-3 m/s measured)
  std::printf("pile after %d steps: fmm drift %.3g m/s spin %.3g rad/s; tree drift %.3g m/s spin %.3g rad/s\n",
              kSteps, f.drift_m_s, f.spin_rad_s, t.drift_m_s, t.spin_rad_s);
}

}  // namespace
