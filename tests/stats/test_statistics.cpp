// Statistics against hand-computed values (see each comment for the arithmetic).
#include <cmath>
#include <cstdio>
#include <fstream>
#include <functional>
#include <sstream>
#include <string>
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

TEST(StandardError, PaperConventionDdofZero) {
  // Table 3's row (f = 0.4, eps = 0.9, mu = 0): counts (0, 0, 1) print 0.3 +- 0.8.
  // ddof = 0: variance = (2 (1/3)^2 + (2/3)^2)/3 = 2/9, SE = sqrt(2/27), 3 SE = 0.8165.
  // ddof = 1: variance 1/3, SE = 1/3, 3 SE = 1.0 - not what the paper prints.
  const std::vector<double> v = {0, 0, 1};
  ASSERT_EQ(kPaperTableDdof, 0);
  const auto s0 = mean_and_standard_error(v, kPaperTableDdof);
  ASSERT_TRUE(s0.mean && s0.standard_error);
  EXPECT_NEAR(*s0.mean, 1.0 / 3.0, 1e-15);
  EXPECT_NEAR(3.0 * *s0.standard_error, 3.0 * std::sqrt(2.0 / 27.0), 1e-15);
  EXPECT_NEAR(3.0 * *s0.standard_error, 0.82, 0.005);
  const auto s1 = mean_and_standard_error(v, 1);
  EXPECT_NEAR(3.0 * *s1.standard_error, 1.0, 1e-15);
  // One value stays undefined with ddof = 0 too (its population spread 0 says nothing).
  EXPECT_FALSE(mean_and_standard_error(std::vector<double>{4}, 0).standard_error.has_value());
  EXPECT_THROW(mean_and_standard_error(v, 2), cairn::Error);
  EXPECT_NE(ddof_description(0).find("ddof = 0"), std::string::npos);
  EXPECT_NE(ddof_description(1).find("ddof = 1"), std::string::npos);
}

namespace {
// Whether some integer counts 0..max_count per run reproduce a printed mean +- 3 SE
// (one decimal each) with the given ddof.
bool printable(double mean, double three_se, int n_runs, int ddof) {
  std::vector<double> c(static_cast<std::size_t>(n_runs), 0.0);
  const int max_count = 16;
  std::function<bool(int, int)> search = [&](int k, int lo) -> bool {
    if (k == n_runs) {
      const auto s = mean_and_standard_error(c, ddof);
      return std::abs(*s.mean - mean) <= 0.05 + 1e-9 && std::abs(3.0 * *s.standard_error - three_se) <= 0.05 + 1e-9;
    }
    for (int x = lo; x <= max_count; ++x) {  // counts in non-decreasing order: order does not matter
      c[static_cast<std::size_t>(k)] = x;
      if (search(k + 1, x)) return true;
    }
    return false;
  };
  return search(0, 0);
}
}  // namespace

TEST(StandardError, TableThreeFitsDdofZeroInEveryRow) {
  // The published Table 3 (data/paper/): 5 runs per suite-1 row, 3 per suite-2 row.
  std::ifstream in(std::string(CAIRN_SOURCE_DIR) + "/data/paper/table3_binaries_per_cloud.csv");
  ASSERT_TRUE(in.good());
  std::string line;
  int rows = 0, fit0 = 0, fit1 = 0;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#' || line.rfind("suite", 0) == 0) continue;
    std::vector<std::string> cell;
    std::stringstream ss(line);
    std::string x;
    while (std::getline(ss, x, ',')) cell.push_back(x);
    ASSERT_GE(cell.size(), 6u) << line;
    const int n = cell[0] == "1" ? 5 : 3;
    const double mean = std::stod(cell[4]), se3 = std::stod(cell[5]);
    ++rows;
    fit0 += printable(mean, se3, n, 0);
    fit1 += printable(mean, se3, n, 1);
  }
  EXPECT_EQ(rows, 14);
  EXPECT_EQ(fit0, 14);  // every row has counts that print as published with ddof = 0
  EXPECT_LE(fit1, 4);   // ddof = 1 cannot print at least ten of them
  std::printf("  Table 3 rows reproducible: ddof = 0: %d of %d, ddof = 1: %d of %d\n", fit0, rows, fit1, rows);
}

TEST(Multiplicity, TripleMembersAreMultipleSystemMembers) {
  // A triple of 125, 125 and 12 particles: all three are members of a multiple system
  // (the third is not a single in the period distributions).
  const std::vector<Member> triple = {{125, 5.2e15}, {125, 5.2e15}, {12, 5e14}};
  EXPECT_EQ(multiple_system_members(triple, 10), (std::vector<bool>{true, true, true}));
  // At a cut of 30 the moon drops out; the other two still form a binary.
  EXPECT_EQ(multiple_system_members(triple, 30), (std::vector<bool>{true, true, false}));
  // A primary with a below-cut companion is a single after the cut: nobody is a member.
  const std::vector<Member> lone = {{125, 5.2e15}, {5, 2e14}};
  EXPECT_EQ(multiple_system_members(lone, 10), (std::vector<bool>{false, false}));
  // A bouncing group is one member: a system that is only a bouncing pair is a single.
  const std::vector<Member> bouncing = {{20, 8e14, 0}, {15, 6e14, 0}};
  EXPECT_EQ(multiple_system_members(bouncing, 10), (std::vector<bool>{false, false}));
  const auto p = prune_system(bouncing, 10, 1e16);
  ASSERT_TRUE(p);
  EXPECT_EQ(p->multiplicity, 1u);
  EXPECT_NEAR(p->primary_mass_fraction, 1.4e15 / 1e16, 1e-15);  // the group's whole mass
  // Two 6-particle bouncing aggregates pass a cut of 10 together.
  const std::vector<Member> small_group = {{100, 4e15}, {6, 2.4e14, 3}, {6, 2.4e14, 3}};
  EXPECT_EQ(prune_system(small_group, 10, 1e16)->multiplicity, 2u);
  EXPECT_EQ(multiple_system_members(small_group, 10), (std::vector<bool>{true, true, true}));
}
