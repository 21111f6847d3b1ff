// Tree gravity (integrator/gravity.hpp) against the direct sum, conservation laws
// of the exact sum, determinism and thread-count independence.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <random>
#include <vector>

#include <Eigen/Geometry>

#include "core/error.hpp"
#include "integrator/gravity.hpp"
#include "gravity_testing.hpp"

namespace {

using cairn::Gravity;
using cairn::GravityOptions;
using cairn::Vec3;
using namespace cairn::test;  // clouds and error measures (gravity_testing.hpp)

// One shared 1e4-particle cloud and its direct sum (the costly part, ~1e8 pairs).
class TreeVsDirect : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    cloud_ = new Cloud(uniform_ball(10000, 42));
    direct_acc_ = new std::vector<Vec3>(cloud_->size());
    direct_pot_ = new std::vector<double>(cloud_->size());
    cairn::gravity_direct(cloud_->position_m, cloud_->mass_kg, cloud_->radius_m, GravityOptions{}.G,
                          *direct_acc_, *direct_pot_);
  }
  static void TearDownTestSuite() {
    delete cloud_;
    delete direct_acc_;
    delete direct_pot_;
  }
  static std::vector<Vec3> tree(double theta, std::vector<double>* potential = nullptr,
                                bool simd = true) {
    GravityOptions opt;
    opt.theta = theta;
    opt.simd = simd;
    Gravity g(opt);
    std::vector<Vec3> acc(cloud_->size());
    std::vector<double> pot;
    if (potential) pot.resize(cloud_->size());
    g.compute(cloud_->position_m, cloud_->mass_kg, cloud_->radius_m, acc, pot);
    if (potential) *potential = pot;
    return acc;
  }
  static Cloud* cloud_;
  static std::vector<Vec3>* direct_acc_;
  static std::vector<double>* direct_pot_;
};
Cloud* TreeVsDirect::cloud_ = nullptr;
std::vector<Vec3>* TreeVsDirect::direct_acc_ = nullptr;
std::vector<double>* TreeVsDirect::direct_pot_ = nullptr;

TEST_F(TreeVsDirect, CloudHasOverlappingPairs) {
  // The fixture must exercise the softened kernel, else the tests below prove less.
  int overlaps = 0;
  for (std::size_t i = 0; i < 2000; ++i)
    for (std::size_t j = i + 1; j < cloud_->size(); ++j)
      if ((cloud_->position_m[i] - cloud_->position_m[j]).norm() <
          cloud_->radius_m[i] + cloud_->radius_m[j])
        ++overlaps;
  EXPECT_GT(overlaps, 50);
}

TEST_F(TreeVsDirect, ErrorsFallMonotonicallyWithTheta) {
  const std::vector<double> thetas = {1.0, 0.8, 0.6, 0.5, 0.4, 0.3};
  double last_median = INFINITY, last_p99 = INFINITY;
  for (double theta : thetas) {
    const std::vector<double> e = relative_errors(tree(theta), *direct_acc_);
    const double median = quantile(e, 0.5), p99 = quantile(e, 0.99);
    std::printf("theta %.2f: median |da|/|a| = %.3e, 99th percentile = %.3e\n", theta, median, p99);
    EXPECT_LT(median, last_median) << "theta " << theta;
    EXPECT_LT(p99, last_p99) << "theta " << theta;
    last_median = median;
    last_p99 = p99;
    if (theta == 0.5) {
      EXPECT_LT(p99, 1e-2);      // the acceptance bound
      EXPECT_LT(median, 1e-3);   // the benchmark target's accuracy
    }
  }
}

TEST_F(TreeVsDirect, ThetaZeroIsTheExactSum) {
  std::vector<double> pot;
  const std::vector<Vec3> acc = tree(0.0, &pot);
  // Same pairs, other summation order: round-off of a ~1e4-term sum in which
  // terms cancel; relative to |a| with a margin for the cancellation.
  constexpr double kReorderRel = 1e-11;
  const std::vector<double> e = relative_errors(acc, *direct_acc_);
  EXPECT_LT(*std::max_element(e.begin(), e.end()), kReorderRel);
  double worst_pot = 0.0;
  for (std::size_t i = 0; i < pot.size(); ++i)
    worst_pot = std::max(worst_pot, std::abs(pot[i] - (*direct_pot_)[i]) / std::abs((*direct_pot_)[i]));
  EXPECT_LT(worst_pot, 1e-13);  // all terms of one sign: plain round-off
}

TEST_F(TreeVsDirect, PotentialMatchesDirectSum) {
  std::vector<double> pot;
  tree(0.5, &pot);
  std::vector<double> e(pot.size());
  for (std::size_t i = 0; i < pot.size(); ++i)
    e[i] = std::abs(pot[i] - (*direct_pot_)[i]) / std::abs((*direct_pot_)[i]);
  std::printf("theta 0.50: potential median rel. error %.3e, 99th %.3e\n", quantile(e, 0.5),
              quantile(e, 0.99));
  // Potential errors are of the same multipole order but not differentiated: smaller.
  EXPECT_LT(quantile(e, 0.99), 1e-3);
  for (double p : pot) EXPECT_LT(p, 0.0);
}

TEST_F(TreeVsDirect, PortableScalarKernelsAgreeWithAvx512) {
  const std::vector<Vec3> fast = tree(0.5, nullptr, true);
  const std::vector<Vec3> portable = tree(0.5, nullptr, false);
  // Same lists, different 1/sqrt and lane order: round-off only.
  constexpr double kKernelRel = 1e-12;
  const std::vector<double> e = relative_errors(fast, portable);
  EXPECT_LT(*std::max_element(e.begin(), e.end()), kKernelRel);
}

TEST_F(TreeVsDirect, BitIdenticalForOneAndTwoThreadsAndRepeatedCalls) {
  GravityOptions opt;
  Gravity g(opt);
  const std::size_t n = cloud_->size();
  std::vector<Vec3> a1(n), a2(n), a3(n);
  std::vector<double> p1(n), p2(n);
  set_threads(1);
  g.compute(cloud_->position_m, cloud_->mass_kg, cloud_->radius_m, a1, p1);
  set_threads(2);
  g.compute(cloud_->position_m, cloud_->mass_kg, cloud_->radius_m, a2, p2);
  g.compute(cloud_->position_m, cloud_->mass_kg, cloud_->radius_m, a3);
  EXPECT_TRUE(bitwise_equal(a1, a2));
  EXPECT_TRUE(bitwise_equal(a2, a3));
  EXPECT_EQ(std::memcmp(p1.data(), p2.data(), n * sizeof(double)), 0);
  // The direct sum too.
  std::vector<Vec3> d1(2000), d2(2000);
  std::span<const Vec3> pos(cloud_->position_m.data(), 2000);
  std::span<const double> m(cloud_->mass_kg.data(), 2000), r(cloud_->radius_m.data(), 2000);
  set_threads(1);
  cairn::gravity_direct(pos, m, r, opt.G, d1);
  set_threads(2);
  cairn::gravity_direct(pos, m, r, opt.G, d2);
  EXPECT_TRUE(bitwise_equal(d1, d2));
}

TEST_F(TreeVsDirect, ExactSumConservesLinearAndAngularMomentum) {
  // Pair forces are equal, opposite and central: sum m a = 0 and sum m r x a = 0.
  Vec3 p = Vec3::Zero(), l = Vec3::Zero();
  double p_scale = 0.0, l_scale = 0.0;
  for (std::size_t i = 0; i < cloud_->size(); ++i) {
    const Vec3 f = cloud_->mass_kg[i] * (*direct_acc_)[i];
    p += f;
    l += cloud_->position_m[i].cross(f);
    p_scale += f.norm();
    l_scale += cloud_->position_m[i].norm() * f.norm();
  }
  constexpr double kRoundOffRel = 1e-13;  // N eps would be 2e-12; errors add randomly
  EXPECT_LT(p.norm(), kRoundOffRel * p_scale);
  EXPECT_LT(l.norm(), kRoundOffRel * l_scale);
}

TEST_F(TreeVsDirect, ShiftingAllPositionsChangesOnlyRoundOff) {
  Cloud shifted = *cloud_;
  const Vec3 shift(3.7e6, -2.2e6, 5.1e6);
  for (Vec3& x : shifted.position_m) x += shift;
  GravityOptions opt;
  Gravity g(opt);
  std::vector<Vec3> a(cloud_->size()), b(cloud_->size());
  g.compute(cloud_->position_m, cloud_->mass_kg, cloud_->radius_m, a);
  g.compute(shifted.position_m, shifted.mass_kg, shifted.radius_m, b);
  // Positions carry |shift| eps ~ 2e-9 m of round-off; relative to pair separations
  // >= ~1e2 m that is <= 1e-11 per term. A different tree would differ by ~1e-3.
  constexpr double kShiftRel = 1e-9;
  const std::vector<double> e = relative_errors(b, a);
  EXPECT_LT(*std::max_element(e.begin(), e.end()), kShiftRel);
  std::vector<Vec3> d(cloud_->size());
  cairn::gravity_direct(shifted.position_m, shifted.mass_kg, shifted.radius_m, opt.G, d);
  const std::vector<double> ed = relative_errors(d, *direct_acc_);
  EXPECT_LT(*std::max_element(ed.begin(), ed.end()), kShiftRel);
}

TEST(Gravity, OverlappingNeighboursAreNeverTakenFromMultipoles) {
  // A big sphere (radius 10) at the origin overlaps a compact clump of small ones at
  // distance ~5; far particles make a real tree. The clump is tiny (size 0.05) so a
  // bare opening-angle test would accept it as one cell; the overlap rule must not,
  // and the big sphere's acceleration must then equal the direct (softened) sum.
  std::mt19937_64 rng(9);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Cloud c;
  c.position_m.push_back(Vec3::Zero());
  c.mass_kg.push_back(100.0);
  c.radius_m.push_back(10.0);
  for (int k = 0; k < 64; ++k) {
    c.position_m.push_back(Vec3(5.0, 0.0, 0.0) + 0.05 * Vec3(u(rng), u(rng), u(rng)));
    c.mass_kg.push_back(1.0);
    c.radius_m.push_back(0.001);
  }
  for (int k = 0; k < 3000; ++k) {
    c.position_m.push_back(200.0 * Vec3(u(rng), u(rng), u(rng)) + Vec3(400.0, 0, 0));
    c.mass_kg.push_back(1.0);
    c.radius_m.push_back(0.001);
  }
  const double G = 1.0;
  std::vector<Vec3> direct(c.size()), tree(c.size());
  cairn::gravity_direct(c.position_m, c.mass_kg, c.radius_m, G, direct);
  GravityOptions opt;
  opt.G = G;
  opt.theta = 1.0;
  Gravity g(opt);
  g.compute(c.position_m, c.mass_kg, c.radius_m, tree);
  // The clump's pull on the big sphere, Newtonian vs softened, differs by ~40%:
  // a clump taken as a (Newtonian) cell would show up at that level.
  Vec3 clump_newton = Vec3::Zero();
  for (int k = 1; k <= 64; ++k) {
    const Vec3 d = c.position_m[k];
    clump_newton += G * c.mass_kg[k] * d / std::pow(d.norm(), 3);
  }
  const double scale = direct[0].norm();
  EXPECT_GT((clump_newton - direct[0]).norm() / scale, 0.1)
      << "the test configuration should make softening visible";
  // Far cloud: ~1% of the pull, taken at theta = 1 with ~1% error.
  constexpr double kFarFieldRel = 1e-3;
  EXPECT_LT((tree[0] - direct[0]).norm() / scale, kFarFieldRel);
}

TEST(Gravity, ClumpedAggregatesInContactMatchDirectSum) {
  // After collapse most mass sits in dense aggregates of touching spheres: 12 clumps of
  // 400 overlapping spheres (packing near 0.5) plus a sparse halo. The tree must stay
  // accurate there and sum every contact pair with the exact spline.
  std::mt19937_64 rng(21);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Cloud c;
  for (int k = 0; k < 12; ++k) {
    const Vec3 centre = 1.0e6 * Vec3(u(rng), u(rng), u(rng));
    for (int j = 0; j < 400;) {
      const Vec3 p(u(rng), u(rng), u(rng));
      if (p.squaredNorm() > 1.0) continue;
      c.position_m.push_back(centre + 2.0e4 * p);  // clump radius 2e4 m
      c.mass_kg.push_back(1.0e12);
      c.radius_m.push_back(2.2e3);  // 400 (2.2e3)^3 / (2e4)^3 ~ 0.5 filling
      ++j;
    }
  }
  const Cloud halo = uniform_ball(1200, 22);
  for (std::size_t i = 0; i < halo.size(); ++i) {
    c.position_m.push_back(3.0 * halo.position_m[i]);
    c.mass_kg.push_back(halo.mass_kg[i]);
    c.radius_m.push_back(halo.radius_m[i]);
  }
  std::vector<Vec3> direct(c.size()), tree(c.size());
  GravityOptions opt;
  cairn::gravity_direct(c.position_m, c.mass_kg, c.radius_m, opt.G, direct);
  Gravity g(opt);
  g.compute(c.position_m, c.mass_kg, c.radius_m, tree);
  const std::vector<double> e = relative_errors(tree, direct);
  std::printf("clumps, theta 0.50: median %.3e, 99th %.3e\n", quantile(e, 0.5), quantile(e, 0.99));
  EXPECT_LT(quantile(e, 0.5), 1e-3);
  EXPECT_LT(quantile(e, 0.99), 1e-2);
}

TEST(Gravity, CoincidentSpheresBeyondTreeDepth) {
  // 40 spheres at one point (more than a leaf holds, so the octree reaches its depth
  // limit) and a few others: finite, and equal to the direct sum to round-off.
  Cloud c;
  for (int k = 0; k < 40; ++k) {
    c.position_m.push_back(Vec3(1.0, 2.0, 3.0));
    c.mass_kg.push_back(1.0 + k);
    c.radius_m.push_back(0.1);
  }
  const Cloud rest = uniform_ball(300, 23);
  for (std::size_t i = 0; i < rest.size(); ++i) {
    c.position_m.push_back(1e-5 * rest.position_m[i]);  // ball of radius 10 m
    c.mass_kg.push_back(1.0);
    c.radius_m.push_back(0.05);
  }
  std::vector<Vec3> direct(c.size()), tree(c.size());
  std::vector<double> pd(c.size()), pt(c.size());
  GravityOptions opt;
  opt.G = 1.0;
  cairn::gravity_direct(c.position_m, c.mass_kg, c.radius_m, opt.G, direct, pd);
  opt.theta = 0.0;
  Gravity g(opt);
  g.compute(c.position_m, c.mass_kg, c.radius_m, tree, pt);
  for (std::size_t i = 0; i < c.size(); ++i) {
    ASSERT_TRUE(tree[i].allFinite()) << i;
    EXPECT_LT((tree[i] - direct[i]).norm(), 1e-11 * (direct[i].norm() + 1e-3)) << i;
    EXPECT_NEAR(pt[i], pd[i], 1e-12 * std::abs(pd[i])) << i;
  }
}

TEST(Gravity, CountersAndDirectMode) {
  const Cloud c = uniform_ball(500, 1);
  std::vector<Vec3> acc(c.size()), ref(c.size());
  GravityOptions opt;
  Gravity g(opt);
  EXPECT_EQ(g.counters().tree_builds, 0u);
  g.compute(c.position_m, c.mass_kg, c.radius_m, acc);
  g.compute(c.position_m, c.mass_kg, c.radius_m, acc);
  EXPECT_EQ(g.counters().tree_builds, 2u);
  EXPECT_EQ(g.counters().evaluations, 2u);
  EXPECT_GT(g.memory_bytes(), 0u);
  opt.direct = true;
  Gravity d(opt);
  d.compute(c.position_m, c.mass_kg, c.radius_m, acc);
  EXPECT_EQ(d.counters().tree_builds, 0u);
  EXPECT_EQ(d.counters().evaluations, 1u);
  cairn::gravity_direct(c.position_m, c.mass_kg, c.radius_m, opt.G, ref);
  EXPECT_TRUE(bitwise_equal(acc, ref));
  // Moved-from object stays destructible; moved-to works.
  Gravity moved(std::move(g));
  moved.compute(c.position_m, c.mass_kg, c.radius_m, acc);
  EXPECT_EQ(moved.counters().tree_builds, 3u);
}

TEST(Gravity, TargetsSubsetEqualsFullDirectSum) {
  const Cloud c = uniform_ball(800, 2);
  std::vector<Vec3> full(c.size());
  std::vector<double> full_pot(c.size());
  cairn::gravity_direct(c.position_m, c.mass_kg, c.radius_m, 1.0, full, full_pot);
  const std::vector<std::size_t> targets = {0, 17, 799, 17};
  std::vector<Vec3> sub(targets.size());
  std::vector<double> sub_pot(targets.size());
  cairn::gravity_direct_targets(c.position_m, c.mass_kg, c.radius_m, 1.0, targets, sub, sub_pot);
  for (std::size_t s = 0; s < targets.size(); ++s) {
    EXPECT_EQ(sub[s], full[targets[s]]);
    EXPECT_EQ(sub_pot[s], full_pot[targets[s]]);
  }
}

TEST(Gravity, TwoBodyClosedForm) {
  // Separated pair: a_1 = G m_2 / d^2 toward 2; overlapping pair: HK89 spline.
  const std::vector<double> m = {3.0, 5.0}, r = {0.5, 0.25};
  for (double d : {2.0, 0.6, 0.2}) {
    const std::vector<Vec3> x = {Vec3::Zero(), Vec3(0.0, d, 0.0)};
    std::vector<Vec3> acc(2);
    std::vector<double> pot(2);
    GravityOptions opt;
    opt.G = 2.0;
    Gravity g(opt);
    g.compute(x, m, r, acc, pot);
    const double h = 0.75, eps = h / 2, u = d / eps;
    double frac, phi;  // enclosed fraction g r^3 and phi * r (GRAVITY.md section 1)
    if (d >= h) {
      frac = 1.0;
      phi = 1.0;
    } else if (u >= 1.0) {
      frac = -1.0 / 15 + 8.0 / 3 * std::pow(u, 3) - 3 * std::pow(u, 4) + 1.2 * std::pow(u, 5) -
             std::pow(u, 6) / 6;
      phi = d * (-1.0 / (15 * d) + (1.6 - 4.0 / 3 * u * u + std::pow(u, 3) - 0.3 * std::pow(u, 4) +
                                    std::pow(u, 5) / 30) / eps);
    } else {
      frac = std::pow(u, 3) * (4.0 / 3 - 1.2 * u * u + 0.5 * std::pow(u, 3));
      phi = d * (1.4 - 2.0 / 3 * u * u + 0.3 * std::pow(u, 4) - 0.1 * std::pow(u, 5)) / eps;
    }
    constexpr double kRel = 1e-13;
    EXPECT_NEAR(acc[0].y(), opt.G * m[1] * frac / (d * d), kRel * opt.G * m[1] / (d * d)) << d;
    EXPECT_NEAR(acc[1].y(), -opt.G * m[0] * frac / (d * d), kRel * opt.G * m[0] / (d * d)) << d;
    EXPECT_EQ(acc[0].x(), 0.0);
    EXPECT_NEAR(pot[0], -opt.G * m[1] * phi / d, kRel * opt.G * m[1] / d) << d;
  }
}

TEST(Gravity, BadInputIsAnError) {
  GravityOptions bad;
  bad.theta = 1.5;
  EXPECT_THROW(Gravity g(bad), cairn::Error);
  bad.theta = -0.1;
  EXPECT_THROW(Gravity g(bad), cairn::Error);
  Gravity g(GravityOptions{});
  std::vector<Vec3> x(10, Vec3::Zero()), acc(9);
  std::vector<double> m(10, 1.0), r(10, 1.0);
  EXPECT_THROW(g.compute(x, m, r, acc), cairn::Error);
  x[3] = Vec3(0.0, NAN, 0.0);
  std::vector<Vec3> acc10(10);
  EXPECT_THROW(g.compute(x, m, r, acc10), cairn::Error);
  x[3] = Vec3::Zero();
  std::vector<Vec3> one_acc(1);
  g.compute(std::span<const Vec3>(x.data(), 1), std::span<const double>(m.data(), 1),
            std::span<const double>(r.data(), 1), one_acc);
  EXPECT_EQ(one_acc[0], Vec3::Zero());
}

}  // namespace
