// The near part of sphere gravity (integrator/gravity_near.hpp, GRAVITY.md sec. 8.2): the
// switch S is 1 inside, 0 outside and C^1 across its taper; the near accelerations are the
// O(N^2) sum of S(d / (r_i + r_j)) times the pair force of gravity_kernel.hpp; they conserve
// momentum; and they depend neither on the state of the pair list nor on the thread count.
#include <cmath>
#include <random>
#include <vector>

#include <gtest/gtest.h>

#include "core/error.hpp"
#include "core/particles.hpp"
#include "core/units.hpp"
#include "gravity_testing.hpp"
#include "integrator/gravity_kernel.hpp"
#include "integrator/gravity_near.hpp"

namespace cairn {
namespace {

constexpr double G = units::G_SI;

// A dense clump: n spheres of ~1 km (0.7-1.3 km) in a cube of 20 km per 1000 (a 12 km cube
// at n = 600), many within a few (r_i + r_j) of each other, some overlapping.
Particles clump(std::uint64_t seed, std::uint64_t n = 600) {
  std::mt19937_64 rng(seed);
  const double half = 0.5 * 20000.0 * std::cbrt(static_cast<double>(n) / 1000.0);
  std::uniform_real_distribution<double> u(-half, half), s(0.7, 1.3);
  Particles p;
  for (std::uint64_t i = 0; i < n; ++i) {
    const double r = 1000.0 * s(rng);
    p.push_back(i, 4.19e12 * r * r * r / 1e9, r, Vec3(u(rng), u(rng), u(rng)), Vec3::Zero());
  }
  return p;
}

// The same sum, every pair, written from the header's formula.
std::vector<Vec3> brute_near(const Particles& p, const NearGravity& near) {
  std::vector<Vec3> a(p.size(), Vec3::Zero());
  for (std::size_t i = 0; i < p.size(); ++i)
    for (std::size_t j = 0; j < p.size(); ++j) {
      if (i == j) continue;
      const Vec3 d = p.position_m[j] - p.position_m[i];
      const double h = p.radius_m[i] + p.radius_m[j];
      a[i] += near.weight(d.norm() / h) * G * p.mass_kg[j] * gravity_kernel::pair_terms(d.squaredNorm(), h).g_per_m3 * d;
    }
  return a;
}

TEST(NearGravity, TheSwitchIsOneInsideZeroOutsideAndSmoothAcrossTheTaper) {
  const NearGravity near(G, 3.0, 1.0);  // x_in = 2, x_out = 3
  EXPECT_EQ(near.weight(0.0), 1.0);
  EXPECT_EQ(near.weight(2.0), 1.0);
  EXPECT_EQ(near.weight(3.0), 0.0);
  EXPECT_EQ(near.weight(7.0), 0.0);
  EXPECT_DOUBLE_EQ(near.weight(2.5), 0.5);  // the smoothstep's midpoint
  // C^1: the slope vanishes at both ends of the taper, and S falls monotonically between.
  const double e = 1e-6;
  EXPECT_NEAR((near.weight(2.0 + e) - near.weight(2.0)) / e, 0.0, 1e-5);
  EXPECT_NEAR((near.weight(3.0) - near.weight(3.0 - e)) / e, 0.0, 1e-5);
  for (double x = 2.0; x < 3.0; x += 0.01) EXPECT_LE(near.weight(x + 0.01), near.weight(x)) << x;
  EXPECT_THROW(NearGravity(G, 1.0, 1.0), Error);
  EXPECT_THROW(NearGravity(G, 1.0, 0.0), Error);
}

TEST(NearGravity, IsTheSwitchedPairSumAndConservesMomentum) {
  const Particles p = clump(3);
  NearGravity near(G, 2.5, 1.0);
  std::vector<Vec3> a(p.size(), Vec3::Zero());
  near.add(p, 1.0, a);
  const std::vector<Vec3> ref = brute_near(p, near);
  double scale = 0.0, worst = 0.0;
  Vec3 momentum_rate = Vec3::Zero();
  std::size_t touched = 0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    scale = std::max(scale, ref[i].norm());
    worst = std::max(worst, (a[i] - ref[i]).norm());
    momentum_rate += p.mass_kg[i] * a[i];
    if (ref[i].norm() > 0.0) ++touched;
  }
  EXPECT_GT(touched, p.size() / 4) << "the clump should have near pairs";
  EXPECT_LT(worst, 1e-13 * scale);
  double force_scale = 0.0;
  for (std::size_t i = 0; i < p.size(); ++i) force_scale += p.mass_kg[i] * a[i].norm();
  EXPECT_LT(momentum_rate.norm(), 1e-14 * force_scale);
  // The sign: add(-1) removes exactly what add(+1) put in.
  near.add(p, -1.0, a);
  for (std::size_t i = 0; i < p.size(); ++i) EXPECT_LT(a[i].norm(), 1e-15 * scale) << i;
}

// One NearGravity kept across moving positions (its list reused, then rebuilt) gives bit for
// bit what a fresh one gives at every step, with 1 and 2 threads (6000 spheres: the sum runs
// in parallel): a restart, which starts with a fresh list, continues exactly.
TEST(NearGravity, DoesNotDependOnTheListStateOrTheThreads) {
  Particles p = clump(4, 6000);
  std::mt19937_64 rng(1);
  std::normal_distribution<double> n01;
  for (std::size_t i = 0; i < p.size(); ++i) p.velocity_m_s[i] = 10.0 * Vec3(n01(rng), n01(rng), n01(rng));
  NearGravity kept(G, 3.0, 1.0);
  std::uint64_t pairs_seen = 0;
  for (int step = 0; step < 20; ++step) {
    std::vector<Vec3> a(p.size(), Vec3::Zero()), b(p.size(), Vec3::Zero()), c(p.size(), Vec3::Zero());
    test::set_threads(2);
    kept.add(p, 1.0, a);
    pairs_seen = std::max<std::uint64_t>(pairs_seen, kept.pairs_in_list());
    NearGravity fresh(G, 3.0, 1.0);
    fresh.add(p, 1.0, b);
    test::set_threads(1);
    NearGravity serial(G, 3.0, 1.0);
    serial.add(p, 1.0, c);
    ASSERT_TRUE(test::bitwise_equal(a, b)) << "step " << step;
    ASSERT_TRUE(test::bitwise_equal(a, c)) << "step " << step;
    for (std::size_t i = 0; i < p.size(); ++i) p.position_m[i] += 10.0 * p.velocity_m_s[i];  // 100 m a step
  }
  EXPECT_GT(pairs_seen, 0u);
  test::set_threads(2);
}

}  // namespace
}  // namespace cairn
