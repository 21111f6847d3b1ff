// Cell-grid contact search against the O(N^2) oracle.
#include <algorithm>
#include <cmath>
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

// A dense clump plus escapers far away (late in a collapse): the hashed cells of the
// shared search find every contact of the clump, with and without a tolerance, and the
// escapers add none.
TEST(Neighbours, DenseClumpWithFarEscapersMatchesTheOracle) {
  std::mt19937_64 rng(17);
  std::vector<Vec3> x;
  std::vector<double> r;
  for (int i = 0; i < 12; ++i)
    for (int j = 0; j < 12; ++j)
      for (int k = 0; k < 12; ++k) {
        x.push_back(1.99 * Vec3(i, j, k) + 0.01 * Vec3(uniform(rng), uniform(rng), uniform(rng)));
        r.push_back(1.0);
      }
  const std::size_t n_clump = x.size();
  for (int e = 0; e < 40; ++e) {
    x.push_back(Vec3(1e5 * (e + 1), -3e4 * e, 7e4 + 1e3 * e));
    r.push_back(0.5 + 0.01 * e);
  }
  const std::span<const Vec3> clump_x(x.data(), n_clump);
  const std::span<const double> clump_r(r.data(), n_clump);
  for (double tol : {0.0, 0.02}) {
    const auto brute = find_touching_pairs_brute(x, r, tol);
    EXPECT_GT(brute.size(), 3u * n_clump - 500u) << "about three lattice bonds per sphere";
    EXPECT_EQ(find_touching_pairs(x, r, tol), brute) << "tol " << tol;
    EXPECT_EQ(find_touching_pairs(clump_x, clump_r, tol), brute) << "escapers touch nothing";
  }
  // The strict-overlap form of the same search (the contact solver's) agrees with its oracle.
  NeighbourSearchBuffers buffers;
  std::vector<IndexPair> overlap;
  find_pairs_within(x, r, PairReach::overlap, 0.0, buffers, overlap);
  EXPECT_EQ(overlap, find_pairs_within_brute(x, r, PairReach::overlap, 0.0));
  EXPECT_FALSE(overlap.empty());
}

// A run that blew up: positions of 1e30 m and beyond (and one not finite) beside a compact
// set. The search must neither overflow its cell indices (it did: a cell count past
// max_size) nor lose the compact set's pairs.
TEST(Neighbours, AbsurdAndNonFinitePositionsDoNotBreakTheSearch) {
  std::vector<Vec3> x = {Vec3(0, 0, 0), Vec3(1.5, 0, 0), Vec3(10, 0, 0), Vec3(11.9, 0, 0),
                         Vec3(1e30, -1e30, 3e29), Vec3(1e30 + 1.0, -1e30, 3e29), Vec3(-1e300, 0, 0)};
  std::vector<double> r(x.size(), 1.0);
  const auto brute = find_touching_pairs_brute(x, r, 0.0);
  EXPECT_EQ(find_touching_pairs(x, r, 0.0), brute);
  EXPECT_NE(std::find(brute.begin(), brute.end(), IndexPair{0, 1}), brute.end());
  EXPECT_NE(std::find(brute.begin(), brute.end(), IndexPair{2, 3}), brute.end());
  x.push_back(Vec3(std::nan(""), 0, 0));
  r.push_back(1.0);
  std::vector<IndexPair> pairs;
  NeighbourSearchBuffers buffers;
  ASSERT_NO_THROW(find_pairs_within(x, r, PairReach::overlap, 0.0, buffers, pairs));
  EXPECT_NE(std::find(pairs.begin(), pairs.end(), IndexPair{0, 1}), pairs.end());
  EXPECT_NE(std::find(pairs.begin(), pairs.end(), IndexPair{2, 3}), pairs.end());
}
