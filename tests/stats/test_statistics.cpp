// Statistics against hand-computed values (see each comment for the arithmetic).
#include <cmath>
#include <vector>

#include <gtest/gtest.h>

#include "core/error.hpp"
#include "stats/statistics.hpp"

using namespace cairn::stats;

TEST(StandardError, SampleStandardDeviationWithDdofOne) {
  // {1,2,3,4}: mean 2.5, sum of squares 5, s^2 = 5/3, SE = sqrt(5/3/4) = sqrt(5/12).
  const std::vector<double> v = {1, 2, 3, 4};
  const auto s = mean_and_standard_error(v);
  ASSERT_TRUE(s.mean && s.standard_error);
  EXPECT_DOUBLE_EQ(*s.mean, 2.5);
  EXPECT_NEAR(*s.standard_error, std::sqrt(5.0 / 12.0), 1e-15);
  EXPECT_EQ(s.n, 4u);
}

TEST(StandardError, DdofOneNotZero) {
  // {0,2}: s = sqrt(2) (ddof = 1) so SE = 1 exactly; ddof = 0 would give 1/sqrt(2).
  const std::vector<double> v = {0, 2};
  const auto s = mean_and_standard_error(v);
  ASSERT_TRUE(s.standard_error);
  EXPECT_DOUBLE_EQ(*s.standard_error, 1.0);
}

TEST(StandardError, OneValueIsUndefinedNotZero) {
  const std::vector<double> v = {7};
  const auto s = mean_and_standard_error(v);
  ASSERT_TRUE(s.mean);
  EXPECT_DOUBLE_EQ(*s.mean, 7.0);
  EXPECT_FALSE(s.standard_error.has_value());
}

TEST(StandardError, EmptyAndConstant) {
  const auto empty = mean_and_standard_error(std::vector<double>{});
  EXPECT_FALSE(empty.mean.has_value());
  EXPECT_FALSE(empty.standard_error.has_value());
  const auto c = mean_and_standard_error(std::vector<double>{3, 3, 3});
  ASSERT_TRUE(c.standard_error);
  EXPECT_EQ(*c.standard_error, 0.0);
}

TEST(Wilson, FourOfFiveAtOneSigma) {
  // centre (4 + 1/2)/6 = 0.75; half = sqrt(5)/6 * sqrt(0.16 + 0.05) = 0.1707825...
  const Interval iv = wilson_interval(4, 5, 1.0);
  EXPECT_NEAR(iv.low, 0.5792, 5e-5);
  EXPECT_NEAR(iv.high, 0.9208, 5e-5);
  const double half = std::sqrt(5.0) / 6.0 * std::sqrt(0.21);
  EXPECT_NEAR(iv.low, 0.75 - half, 1e-15);
  EXPECT_NEAR(iv.high, 0.75 + half, 1e-15);
}

TEST(Wilson, NotTheWaldInterval) {
  // k = 1, n = 5 at z = 1: centre 1.5/6 = 0.25, half as for k = 4 -> [0.0792175, 0.4207825];
  // the Wald interval 0.2 +- sqrt(0.16/5) would be [0.0211, 0.3789].
  const Interval iv = wilson_interval(1, 5, 1.0);
  EXPECT_NEAR(iv.low, 0.0792175, 1e-6);
  EXPECT_NEAR(iv.high, 0.4207825, 1e-6);
  EXPECT_GT(std::abs(iv.low - (0.2 - std::sqrt(0.16 / 5.0))), 0.05);
}

TEST(Wilson, Boundaries) {
  // k = 0, n = 5, z = 1: centre 1/12, half sqrt(5)/6 * sqrt(1/20) = 1/12 -> [0, 1/6].
  const Interval zero = wilson_interval(0, 5, 1.0);
  EXPECT_EQ(zero.low, 0.0);
  EXPECT_NEAR(zero.high, 1.0 / 6.0, 1e-15);
  // k = n = 5: mirror image [5/6, 1].
  const Interval all = wilson_interval(5, 5, 1.0);
  EXPECT_EQ(all.high, 1.0);
  EXPECT_NEAR(all.low, 5.0 / 6.0, 1e-15);
}

TEST(Wilson, ZIsAParameter) {
  // k = 2, n = 4, z = 2: centre 4/8 = 0.5, half = 2*2/8 * sqrt(0.25 + 4/16) = 0.5 sqrt(0.5).
  const Interval iv = wilson_interval(2, 4, 2.0);
  EXPECT_NEAR(iv.low, 0.5 - 0.5 * std::sqrt(0.5), 1e-15);
  EXPECT_NEAR(iv.high, 0.5 + 0.5 * std::sqrt(0.5), 1e-15);
}

TEST(Wilson, RejectsBadInput) {
  EXPECT_THROW(wilson_interval(0, 0, 1.0), cairn::Error);
  EXPECT_THROW(wilson_interval(6, 5, 1.0), cairn::Error);
  EXPECT_THROW(wilson_interval(1, 5, 0.0), cairn::Error);
}

namespace {
// Primary fractions and multiplicities: triple at 0.5, binary and single at 0.2,
// single at 0.05, quadruple at 0.01.
std::vector<SystemPoint> constructed_systems() {
  return {{0.5, 3}, {0.2, 2}, {0.2, 1}, {0.05, 1}, {0.01, 4}};
}
}  // namespace

TEST(Multiplicity, CumulativeFractionsOnConstructedSystems) {
  const auto systems = constructed_systems();
  const std::vector<double> x = {0.5, 0.2, 0.05, 0.01};
  const auto pts = cumulative_multiplicity(systems, x, 1.0);
  ASSERT_EQ(pts.size(), 4u);
  // >= 0.5: {triple}
  EXPECT_EQ(pts[0].n_systems, 1u);
  EXPECT_DOUBLE_EQ(*pts[0].mf, 1.0);
  EXPECT_DOUBLE_EQ(*pts[0].hmf, 1.0);
  // >= 0.2 (inclusive, so both 0.2 systems): 3 systems, 2 multiple, 1 high
  EXPECT_EQ(pts[1].n_systems, 3u);
  EXPECT_DOUBLE_EQ(*pts[1].mf, 2.0 / 3.0);
  EXPECT_DOUBLE_EQ(*pts[1].hmf, 1.0 / 3.0);
  // >= 0.05: 4 systems, 2 multiple, 1 high
  EXPECT_DOUBLE_EQ(*pts[2].mf, 0.5);
  EXPECT_DOUBLE_EQ(*pts[2].hmf, 0.25);
  // >= 0.01: 5 systems, 3 multiple, 2 high
  EXPECT_DOUBLE_EQ(*pts[3].mf, 0.6);
  EXPECT_DOUBLE_EQ(*pts[3].hmf, 0.4);
  for (const auto& p : pts) EXPECT_LE(*p.hmf, *p.mf);
  // Wilson band at >= 0.2: k = 2, n = 3 contains the point estimate.
  EXPECT_LT(pts[1].mf_interval->low, 2.0 / 3.0);
  EXPECT_GT(pts[1].mf_interval->high, 2.0 / 3.0);
}

TEST(Multiplicity, ThresholdIsInclusive) {
  const auto systems = constructed_systems();
  const std::vector<double> x = {0.2, std::nextafter(0.2, 1.0)};
  const auto pts = cumulative_multiplicity(systems, x, 1.0);
  EXPECT_EQ(pts[0].n_systems, 3u);
  EXPECT_EQ(pts[1].n_systems, 1u);
}

TEST(Multiplicity, EmptyTailIsUndefined) {
  const auto systems = constructed_systems();
  const std::vector<double> x = {0.6};
  const auto pts = cumulative_multiplicity(systems, x, 1.0);
  EXPECT_EQ(pts[0].n_systems, 0u);
  EXPECT_FALSE(pts[0].mf.has_value());
  EXPECT_FALSE(pts[0].hmf.has_value());
  EXPECT_FALSE(pts[0].mf_interval.has_value());
}

TEST(Multiplicity, StepThresholdsAreDistinctDescending) {
  const auto systems = constructed_systems();
  const auto x = step_thresholds(systems);
  ASSERT_EQ(x.size(), 4u);
  EXPECT_EQ(x[0], 0.5);
  EXPECT_EQ(x[1], 0.2);
  EXPECT_EQ(x[3], 0.01);
}

TEST(Multiplicity, MassCutPrunesMembers) {
  // Members of 500, 40, 12 particles in a cloud of 1e18 kg.
  const std::vector<Member> m = {{500, 5e17}, {40, 4e16}, {12, 1.2e16}};
  auto p10 = prune_system(m, 10, 1e18);
  ASSERT_TRUE(p10);
  EXPECT_EQ(p10->multiplicity, 3u);
  EXPECT_DOUBLE_EQ(p10->primary_mass_fraction, 0.5);
  EXPECT_EQ(prune_system(m, 30, 1e18)->multiplicity, 2u);
  EXPECT_EQ(prune_system(m, 40, 1e18)->multiplicity, 2u);   // inclusive: 40 >= 40
  EXPECT_EQ(prune_system(m, 100, 1e18)->multiplicity, 1u);
  EXPECT_FALSE(prune_system(m, 1000, 1e18).has_value());
  // The primary is the most massive member left, in any order.
  const std::vector<Member> shuffled = {{12, 1.2e16}, {40, 4e16}};
  EXPECT_DOUBLE_EQ(prune_system(shuffled, 10, 1e18)->primary_mass_fraction, 0.04);
}

TEST(Distributions, CumulativeCountAtLeast) {
  const std::vector<double> d = {3, 1, 2, 2};
  const auto c = cumulative_count_at_least(d);
  ASSERT_EQ(c.size(), 3u);
  EXPECT_EQ(c[0].value, 3);
  EXPECT_EQ(c[0].n_at_least, 1u);
  EXPECT_EQ(c[1].value, 2);
  EXPECT_EQ(c[1].n_at_least, 3u);
  EXPECT_EQ(c[2].n_at_least, 4u);
}

TEST(Distributions, EmpiricalCdf) {
  const std::vector<double> v = {4, 2, 1, 2};
  const auto c = empirical_cdf(v);
  ASSERT_EQ(c.size(), 3u);
  EXPECT_EQ(c[0].value, 1);
  EXPECT_DOUBLE_EQ(c[0].fraction_at_most, 0.25);
  EXPECT_DOUBLE_EQ(c[0].fraction_above, 0.75);
  EXPECT_DOUBLE_EQ(c[1].fraction_at_most, 0.75);
  EXPECT_DOUBLE_EQ(c[2].fraction_at_most, 1.0);
  EXPECT_DOUBLE_EQ(c[2].fraction_above, 0.0);
}

TEST(MovingAverage, LogWindowOnConstructedData) {
  // sigma = 0.5: window [c/2, 2c].
  const std::vector<double> x = {1, 2, 4, 8}, y = {10, 20, 40, 80};
  const std::vector<double> centres = {1, 2, 4, 8, 100};
  const auto m = moving_average_log_window(x, y, centres, 0.5);
  ASSERT_EQ(m.size(), 5u);
  EXPECT_DOUBLE_EQ(*m[0].mean, 15.0);          // {1, 2}
  EXPECT_DOUBLE_EQ(*m[1].mean, 70.0 / 3.0);    // {1, 2, 4}
  EXPECT_DOUBLE_EQ(*m[2].mean, 140.0 / 3.0);   // {2, 4, 8}
  EXPECT_DOUBLE_EQ(*m[3].mean, 60.0);          // {4, 8}
  EXPECT_EQ(m[1].n_in_window, 3u);
  EXPECT_EQ(m[4].n_in_window, 0u);
  EXPECT_FALSE(m[4].mean.has_value());
}

TEST(MovingAverage, PaperSigmaWindowEndsAreInclusive) {
  // sigma = 0.75 around 1: [0.75, 4/3]; both ends are in, 1.34 is out.
  const std::vector<double> x = {0.75, 1.0, 4.0 / 3.0, 1.34}, y = {1, 2, 3, 100};
  const std::vector<double> c = {1.0};
  const auto m = moving_average_log_window(x, y, c, 0.75);
  EXPECT_EQ(m[0].n_in_window, 3u);
  EXPECT_DOUBLE_EQ(*m[0].mean, 2.0);
  EXPECT_THROW(moving_average_log_window(x, y, c, 1.5), cairn::Error);
}

TEST(OrbitClasses, BoundsBelongToTheUpperClass) {
  EXPECT_EQ(orbit_class(0.0), OrbitClass::ultra_tight);
  EXPECT_EQ(orbit_class(0.0299), OrbitClass::ultra_tight);
  EXPECT_EQ(orbit_class(0.03), OrbitClass::tight);
  EXPECT_EQ(orbit_class(0.0499), OrbitClass::tight);
  EXPECT_EQ(orbit_class(0.05), OrbitClass::wide);
  EXPECT_EQ(orbit_class(0.0699), OrbitClass::wide);
  EXPECT_EQ(orbit_class(0.07), OrbitClass::ultra_wide);
  EXPECT_EQ(orbit_class(0.6), OrbitClass::ultra_wide);
  EXPECT_STREQ(orbit_class_name(orbit_class(0.04)), "tight");
  EXPECT_THROW(orbit_class(-0.01), cairn::Error);
  EXPECT_THROW(orbit_class(std::nan("")), cairn::Error);
}
