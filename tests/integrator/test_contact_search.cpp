// Contact search: the threaded cell grid against the O(N^2) oracle.
#include <gtest/gtest.h>

#include <random>

#ifdef _OPENMP
#include <omp.h>
#endif

#include "integrator/contact_search.hpp"

using namespace cairn;

namespace {

struct Cloud {
  std::vector<Vec3> x;
  std::vector<double> r;
};

// N spheres with radii in [r_lo, r_hi] uniformly in a cube of side L.
Cloud random_cloud(std::size_t n, double r_lo, double r_hi, double side, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> pos(0.0, side), rad(r_lo, r_hi);
  Cloud c;
  for (std::size_t i = 0; i < n; ++i) {
    c.x.emplace_back(pos(rng), pos(rng), pos(rng));
    c.r.push_back(rad(rng));
  }
  return c;
}

std::vector<IndexPair> fast(const Cloud& c) {
  ContactSearchBuffers buffers;
  std::vector<IndexPair> pairs;
  find_overlapping_pairs(c.x, c.r, buffers, pairs);
  return pairs;
}

}  // namespace

TEST(ContactSearch, MatchesBruteForceOnRandomPackings) {
  // Dense (many overlaps per particle), moderate, and sparse; mono- and polydisperse.
  for (double side : {8.0, 15.0, 60.0})
    for (auto [lo, hi] : {std::pair{1.0, 1.0}, {0.3, 1.5}}) {
      const Cloud c = random_cloud(2000, lo, hi, side, 11);
      const auto oracle = find_overlapping_pairs_brute(c.x, c.r);
      EXPECT_EQ(fast(c), oracle) << side << " " << lo;
      if (side < 10.0) {
        EXPECT_GT(oracle.size(), 2000u);  // the dense case has contacts
      }
    }
}

TEST(ContactSearch, HandlesOneHugeSphereAndDistantOutliers) {
  Cloud c = random_cloud(500, 0.5, 1.0, 20.0, 3);
  c.x.emplace_back(10.0, 10.0, 10.0);
  c.r.push_back(8.0);         // overlaps many
  c.x.emplace_back(1e6, -1e6, 3e5);
  c.r.push_back(1.0);         // far away: the cells are hashed, not widened
  c.x.emplace_back(1e6 + 1.5, -1e6, 3e5);
  c.r.push_back(1.0);         // ... and still find this pair
  const auto oracle = find_overlapping_pairs_brute(c.x, c.r);
  EXPECT_EQ(fast(c), oracle);
  EXPECT_EQ(oracle.back(), IndexPair(501, 502));
}

// A dense clump plus a few escapers far away (late in a collapse): the hashed
// cells must find every contact of the clump, as the dense grid does without them.
TEST(ContactSearch, DenseClumpWithEscapersMatchesTheOracle) {
  Cloud c = random_cloud(3000, 0.5, 1.0, 12.0, 5);
  const Cloud clump = c;
  for (int k = 0; k < 5; ++k) {
    c.x.emplace_back(1e5 * (k + 1), -3e4 * k, 7e4);
    c.r.push_back(0.7);
  }
  const auto oracle = find_overlapping_pairs_brute(c.x, c.r);
  EXPECT_GT(oracle.size(), 3000u);
  EXPECT_EQ(fast(c), oracle);
  EXPECT_EQ(fast(clump), oracle) << "escapers touch nothing, so the pairs are the clump's";
}

// Exactly touching (d = r_i + r_j) is not an overlap; each pair appears once, i < j.
TEST(ContactSearch, StrictOverlapEachPairOnce) {
  Cloud c;
  c.x = {Vec3(0, 0, 0), Vec3(2, 0, 0), Vec3(3.999, 0, 0), Vec3(0, 1, 0)};
  c.r = {1.0, 1.0, 1.0, 0.5};
  const std::vector<IndexPair> expected = {{0, 3}, {1, 2}};
  EXPECT_EQ(fast(c), expected);
  EXPECT_EQ(find_overlapping_pairs_brute(c.x, c.r), expected);
}

TEST(ContactSearch, IndependentOfTheThreadCount) {
#ifdef _OPENMP
  const Cloud c = random_cloud(20000, 0.5, 1.0, 40.0, 9);
  const int saved = omp_get_max_threads();
  omp_set_num_threads(1);
  const auto one = fast(c);
  omp_set_num_threads(2);
  const auto two = fast(c);
  omp_set_num_threads(3);
  const auto three = fast(c);
  omp_set_num_threads(saved);
  EXPECT_EQ(one, two);
  EXPECT_EQ(one, three);
  EXPECT_GT(one.size(), 1000u);
#else
  GTEST_SKIP() << "built without OpenMP";
#endif
}
