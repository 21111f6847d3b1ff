// Contacts -> aggregates: Boost union-find against an independent O(N^2) + BFS oracle,
// chains, rings, the tolerance edge, input-order invariance and the sidecar path.
#include <algorithm>
#include <queue>
#include <random>

#include <gtest/gtest.h>

#include "analysis/aggregates.hpp"
#include "core/error.hpp"
#include "core/units.hpp"

namespace cairn {
namespace {

// Oracle: brute-force pairs and breadth-first components, labelled by smallest member index.
std::vector<std::size_t> oracle_components(const Particles& p, double tol) {
  const std::size_t n = p.size();
  std::vector<std::vector<std::size_t>> adj(n);
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t j = i + 1; j < n; ++j) {
      const double reach = (p.radius_m[i] + p.radius_m[j]) * (1.0 + tol);
      if ((p.position_m[i] - p.position_m[j]).squaredNorm() <= reach * reach) {
        adj[i].push_back(j);
        adj[j].push_back(i);
      }
    }
  std::vector<std::size_t> label(n, n);
  for (std::size_t s = 0; s < n; ++s) {
    if (label[s] != n) continue;
    std::queue<std::size_t> q;
    q.push(s);
    label[s] = s;
    while (!q.empty()) {
      const std::size_t i = q.front();
      q.pop();
      for (std::size_t j : adj[i])
        if (label[j] == n) {
          label[j] = s;
          q.push(j);
        }
    }
  }
  return label;
}

// Same partition: i ~ j in one iff i ~ j in the other (checked through canonical labels).
void expect_same_partition(const Aggregates& a, const std::vector<std::size_t>& oracle) {
  const std::size_t n = oracle.size();
  ASSERT_EQ(a.aggregate_of.size(), n);
  std::vector<std::size_t> first_of_agg(a.size(), n);
  for (std::size_t i = 0; i < n; ++i)
    first_of_agg[a.aggregate_of[i]] = std::min(first_of_agg[a.aggregate_of[i]], i);
  for (std::size_t i = 0; i < n; ++i) ASSERT_EQ(first_of_agg[a.aggregate_of[i]], oracle[i]) << i;
}

Particles random_packing(std::size_t n, double box, std::uint32_t seed, bool polydisperse) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0.0, box), rr(0.5, 1.5);
  Particles p;
  for (std::size_t i = 0; i < n; ++i) {
    const double r = polydisperse ? rr(rng) : 1.0;
    p.push_back(1000 + 7 * i, r * r * r, r, Vec3(u(rng), u(rng), u(rng)), Vec3::Zero());
  }
  return p;
}

TEST(Aggregates, MatchesBruteForceOracleOnRandomPackings) {
  // Densities around the percolation threshold give many mid-sized clusters.
  for (std::uint32_t seed : {1u, 2u, 3u}) {
    for (bool poly : {false, true}) {
      for (double box : {14.0, 18.0, 25.0}) {
        const Particles p = random_packing(600, box, seed, poly);
        for (double tol : {0.0, 0.01, 0.1}) {
          const Aggregates a = find_aggregates(p, {tol, 10});
          expect_same_partition(a, oracle_components(p, tol));
        }
      }
    }
  }
}

TEST(Aggregates, NumberingIsByMassThenCountThenSmallestIdAndOrderFree) {
  Particles p = random_packing(500, 16.0, 11, true);
  const Aggregates a = find_aggregates(p, {});
  for (std::size_t k = 1; k < a.size(); ++k) EXPECT_GE(a.mass_kg[k - 1], a.mass_kg[k]);
  // Reversed input: same aggregates (as sets of particle ids) under the same numbers.
  Particles q;
  for (std::size_t i = p.size(); i-- > 0;)
    q.push_back(p.id[i], p.mass_kg[i], p.radius_m[i], p.position_m[i], p.velocity_m_s[i]);
  const Aggregates b = find_aggregates(q, {});
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t k = 0; k < a.size(); ++k) {
    ASSERT_EQ(a.members[k].size(), b.members[k].size());
    EXPECT_EQ(a.mass_kg[k], b.mass_kg[k]);  // summed in id order: bitwise equal
    for (std::size_t j = 0; j < a.members[k].size(); ++j)
      EXPECT_EQ(p.id[a.members[k][j]], q.id[b.members[k][j]]);
  }
}

TEST(Aggregates, ChainAndRingAreOneAggregateEach) {
  Particles p;
  // Chain of 20 touching spheres along x, then a ring of 24 touching spheres far away.
  for (int i = 0; i < 20; ++i) p.push_back(i, 1.0, 1.0, Vec3(2.0 * i, 0, 0), Vec3::Zero());
  const int n_ring = 24;
  const double R = 1.0 / std::sin(units::pi / n_ring);  // neighbour distance 2R sin(pi/n) = 2
  for (int i = 0; i < n_ring; ++i) {
    const double t = 2.0 * units::pi * i / n_ring;
    p.push_back(100 + i, 1.0, 1.0, Vec3(500.0 + R * std::cos(t), R * std::sin(t), 0.0), Vec3::Zero());
  }
  const Aggregates a = find_aggregates(p, {1e-9, 10});
  ASSERT_EQ(a.size(), 2u);
  EXPECT_EQ(a.members[0].size(), 24u);  // heavier ring first
  EXPECT_EQ(a.members[1].size(), 20u);
  EXPECT_EQ(count_planetesimals(a, 10), 2u);
  EXPECT_EQ(count_planetesimals(a, 21), 1u);
  // Opening one chain link splits the chain (particles 10..19 shift by 0.5 along x);
  // pulling ring particle 20 out by 0.5 opens its two links: it detaches, and the other
  // 23 stay one aggregate (a ring opened at one place is still connected).
  for (int i = 10; i < 20; ++i) p.position_m[i].x() += 0.5;
  const Aggregates b = find_aggregates(p, {1e-9, 10});
  ASSERT_EQ(b.size(), 3u);
  EXPECT_EQ(b.members[0].size(), 24u);
  EXPECT_EQ(b.members[1].size(), 10u);
  EXPECT_EQ(b.members[2].size(), 10u);
  p.position_m[20].x() += 0.5;  // ring particle 0 sits at angle 0: radially outwards
  const Aggregates c = find_aggregates(p, {1e-9, 10});
  ASSERT_EQ(c.size(), 4u);  // particle 20 now touches neither neighbour...
  EXPECT_EQ(c.members[0].size(), 23u);  // ...and the rest of the ring is a chain of 23
}

TEST(Aggregates, ToleranceEdgeTouchingButNotOverlapping) {
  const double tol = 0.01;
  const double reach = 2.0 * (1.0 + tol);
  // Exactly at the reach: linked (<=); one part in 1e9 beyond: not linked.
  for (auto [d, linked] : {std::pair{reach, true}, std::pair{reach * (1.0 + 1e-9), false},
                           std::pair{2.0, true}, std::pair{1.5, true}}) {
    Particles p;
    p.push_back(1, 1.0, 1.0, Vec3::Zero(), Vec3::Zero());
    p.push_back(2, 1.0, 1.0, Vec3(d, 0.0, 0.0), Vec3::Zero());
    EXPECT_EQ(find_aggregates(p, {tol, 10}).size(), linked ? 1u : 2u) << d;
  }
  // Zero tolerance: exact touching (d = r1 + r2) links, a 1e-12 gap does not.
  Particles p;
  p.push_back(1, 1.0, 0.75, Vec3::Zero(), Vec3::Zero());
  p.push_back(2, 1.0, 1.25, Vec3(0.0, 2.0, 0.0), Vec3::Zero());
  EXPECT_EQ(find_aggregates(p, {0.0, 10}).size(), 1u);
  p.position_m[1].y() = 2.0 + 1e-12;
  EXPECT_EQ(find_aggregates(p, {0.0, 10}).size(), 2u);
}

TEST(Aggregates, SidecarContactsAreUsedAsGivenAndChecked) {
  Particles p;
  for (int i = 0; i < 4; ++i) p.push_back(i, 1.0, 1.0, Vec3(10.0 * i, 0, 0), Vec3::Zero());  // none touch
  const std::vector<IndexPair> pairs = {{0, 3}, {1, 2}};
  const Aggregates a = group_aggregates(p, pairs);
  ASSERT_EQ(a.size(), 2u);
  EXPECT_EQ(a.aggregate_of[0], a.aggregate_of[3]);
  EXPECT_EQ(a.aggregate_of[1], a.aggregate_of[2]);
  EXPECT_NE(a.aggregate_of[0], a.aggregate_of[1]);
  EXPECT_EQ(a.aggregate_of[0], 0u);  // equal masses and counts: smallest id (0) first
  const std::vector<IndexPair> bad = {{0, 4}};
  EXPECT_THROW(group_aggregates(p, bad), Error);
  EXPECT_THROW(find_aggregates(p, {-1.0, 10}), Error);
  EXPECT_THROW(find_aggregates(p, {0.01, 0}), Error);
}

TEST(Aggregates, EmptyAndSingleParticle) {
  Particles p;
  EXPECT_EQ(find_aggregates(p, {}).size(), 0u);
  p.push_back(42, 2.0, 1.0, Vec3::Zero(), Vec3::Zero());
  const Aggregates a = find_aggregates(p, {});
  ASSERT_EQ(a.size(), 1u);
  EXPECT_EQ(a.mass_kg[0], 2.0);
  EXPECT_EQ(count_planetesimals(a, 10), 0u);
}

}  // namespace
}  // namespace cairn
