// Cell-grid contact search against the O(N^2) oracle.
#include <random>

#include <gtest/gtest.h>

#include "core/neighbours.hpp"

using namespace cairn;

namespace {
double uniform(std::mt19937_64& rng) { return static_cast<double>(rng() >> 11) * 0x1.0p-53; }
}  // namespace

TEST(Neighbours, GridMatchesBruteForceOnRandomPolydispersePackings) {
  for (unsigned seed = 1; seed <= 5; ++seed) {
    std::mt19937_64 rng(seed);
    const std::size_t n = 1500;
    std::vector<Vec3> x(n);
    std::vector<double> r(n);
    for (std::size_t i = 0; i < n; ++i) {
      x[i] = Vec3(uniform(rng), uniform(rng), uniform(rng)) * 30.0;
      r[i] = 0.5 + uniform(rng);  // radii 0.5..1.5
    }
    x[7] = Vec3(1e4, 0, 0);  // a far outlier stretches the box
    for (double tol : {0.0, 0.01, 0.3}) {
      const auto fast = find_touching_pairs(x, r, tol);
      const auto brute = find_touching_pairs_brute(x, r, tol);
      EXPECT_EQ(fast, brute) << "seed " << seed << " tol " << tol;
      EXPECT_GT(brute.size(), 100u);
    }
  }
}

TEST(Neighbours, TouchingExactlyAtTheToleranceEdgeCounts) {
  std::vector<Vec3> x = {Vec3(0, 0, 0), Vec3(2.0, 0, 0), Vec3(4.0 * 1.01, 0, 0)};
  std::vector<double> r = {1.0, 1.0, 1.0};
  EXPECT_EQ(find_touching_pairs(x, r, 0.0), (std::vector<IndexPair>{{0, 1}}));
  // 2 and 3 are 2.04 apart: inside (r_i + r_j)(1 + tol) only for tol >= 0.02.
  EXPECT_EQ(find_touching_pairs(x, r, 0.019).size(), 1u);
  EXPECT_EQ(find_touching_pairs(x, r, 0.021).size(), 2u);
}

TEST(Neighbours, DegenerateInputs) {
  EXPECT_TRUE(find_touching_pairs({}, {}, 0.0).empty());
  std::vector<Vec3> one = {Vec3(1, 2, 3)};
  std::vector<double> r1 = {1.0};
  EXPECT_TRUE(find_touching_pairs(one, r1, 0.0).empty());
  std::vector<Vec3> same = {Vec3(0, 0, 0), Vec3(0, 0, 0)};
  std::vector<double> r0 = {0.0, 0.0};  // coincident point masses touch
  EXPECT_EQ(find_touching_pairs(same, r0, 0.0).size(), 1u);
}
