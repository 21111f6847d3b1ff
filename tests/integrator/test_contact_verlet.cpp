// The contact search's Verlet list (integrator/contact_search.hpp, SEARCH.md): the pairs
// it returns are exactly a fresh search's at every step of a collapsing cloud, for any
// thread count, the rebuild criterion fires when (and only when) it must, and the list
// is actually reused.
#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

#include <gtest/gtest.h>

#ifdef _OPENMP
#include <omp.h>
#endif

#include "core/neighbours.hpp"
#include "core/particles.hpp"
#include "core/scene.hpp"
#include "integrator/contact_search.hpp"
#include "integrator/contacts.hpp"
#include "integrator/leapfrog.hpp"

namespace cairn {
namespace {

void set_threads(int t) {
#ifdef _OPENMP
  omp_set_num_threads(t);
#else
  (void)t;
#endif
}

// A cold, self-gravitating ball of n unit spheres (1 kg, 1 m) at volume filling 0.2 with
// G scaled so the free-fall time is ~300 steps of 0.5 s; frictionless soft contacts
// (tau ~ 10 steps). It collapses into a dense clump within the test.
struct CollapsingCloud {
  Particles p;
  StepperOptions options;
};

CollapsingCloud collapsing_cloud(std::size_t n, std::uint64_t seed) {
  CollapsingCloud c;
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const double r = 1.0, ball = std::cbrt(static_cast<double>(n) / 0.2) * r;
  std::vector<Vec3> placed;
  while (placed.size() < n) {
    const Vec3 x(u(rng) * ball, u(rng) * ball, u(rng) * ball);
    if (x.norm() > ball) continue;
    bool clear = true;  // no initial overlaps (a brute check is fine at this size)
    for (const Vec3& y : placed) clear = clear && (x - y).squaredNorm() >= 4.2 * r * r;
    if (clear) placed.push_back(x);
  }
  for (std::size_t i = 0; i < n; ++i)
    c.p.push_back(i + 1, 1.0, r, placed[i], 0.002 * Vec3(u(rng), u(rng), u(rng)), Vec3::Zero());
  const double mass = static_cast<double>(n), volume = 4.0 / 3.0 * 3.141592653589793 * ball * ball * ball;
  const double t_ff = 150.0;  // s; t_ff = sqrt(3 pi / (32 G rho))
  c.options.dt_s = 0.5;
  GravityOptions g;
  g.G = 3.0 * 3.141592653589793 / (32.0 * t_ff * t_ff * (mass / volume));
  c.options.gravity = g;
  ContactParams cp;
  cp.k_n = 0.2;  // tau = sqrt(0.5 / 0.2) sqrt(pi^2 + ln^2 0.5) = 5.1 s: ten steps
  cp.eps_n = 0.3;
  cp.min_steps_per_collision = 5.0;
  c.options.contacts = make_contact_model(cp, c.p);
  return c;
}

TEST(ContactVerlet, EqualsAFreshSearchAtEveryStepOfACollapsingCloud) {
  set_threads(2);
  CollapsingCloud cloud = collapsing_cloud(1500, 7);
  Particles& p = cloud.p;
  Stepper stepper(cloud.options);
  stepper.compute_initial_accelerations(p, 0, false);
  ContactSearchBuffers list;  // our own list, following the stepper's trajectory
  std::vector<IndexPair> pairs;
  std::size_t max_pairs = 0;
  const int steps = 360;
  for (int s = 0; s < steps; ++s) {
    stepper.advance(p, static_cast<std::uint64_t>(s), false);
    find_overlapping_pairs(p.position_m, p.radius_m, list, pairs);
    const std::vector<IndexPair> oracle = find_overlapping_pairs_brute(p.position_m, p.radius_m);
    ASSERT_EQ(pairs, oracle) << "step " << s;
    // The solver inside the stepper (its own list) saw the same contacts.
    ASSERT_EQ(stepper.last_contact_stats().n_contacts, oracle.size()) << "step " << s;
    max_pairs = std::max(max_pairs, oracle.size());
  }
  // The test means something only if the cloud did collapse into touching spheres.
  EXPECT_GT(max_pairs, p.size()) << "the cloud never got dense";
  // The list was reused, and rebuilt as the cloud moved.
  EXPECT_EQ(list.searches, static_cast<std::uint64_t>(steps));
  EXPECT_GE(list.rebuilds, 3u);
  EXPECT_LT(list.rebuilds, list.searches / 3);
}

// A clump of 6000 touching spheres, every one moved by a random walk each step (steps
// of up to 0.2 r, so the list is rebuilt every few steps): the threaded filter and
// rebuild give the same pairs for one and two threads, and those of a fresh search.
TEST(ContactVerlet, ResultsDoNotDependOnTheThreadCount) {
  const std::size_t n = 6000;
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::vector<Vec3> x0;
  std::vector<double> r;
  const int side = 19;  // 19^3 = 6859 lattice sites, spacing 1.96 r: neighbours overlap
  for (int i = 0; i < side && x0.size() < n; ++i)
    for (int j = 0; j < side && x0.size() < n; ++j)
      for (int k = 0; k < side && x0.size() < n; ++k) {
        x0.push_back(1.96 * Vec3(i, j, k) + 0.02 * Vec3(u(rng), u(rng), u(rng)));
        r.push_back(1.0 + 0.02 * u(rng));
      }
  std::vector<std::vector<Vec3>> path;
  std::vector<Vec3> x = x0;
  for (int s = 0; s < 40; ++s) {
    for (Vec3& y : x) y += 0.1 * Vec3(u(rng), u(rng), u(rng));
    path.push_back(x);
  }
  std::vector<std::vector<IndexPair>> by_threads[2];
  std::uint64_t rebuilds[2] = {0, 0};
  for (int t : {1, 2}) {
    set_threads(t);
    ContactSearchBuffers list;
    NeighbourSearchBuffers fresh_buf;
    std::vector<IndexPair> pairs, fresh;
    for (const auto& xs : path) {
      find_overlapping_pairs(xs, r, list, pairs);
      find_pairs_within(xs, r, PairReach::overlap, 0.0, fresh_buf, fresh);
      ASSERT_EQ(pairs, fresh);
      by_threads[t - 1].push_back(pairs);
    }
    rebuilds[t - 1] = list.rebuilds;
    EXPECT_GT(pairs.size(), n);  // a dense pack: more than one contact per sphere
  }
  EXPECT_EQ(by_threads[0], by_threads[1]);
  EXPECT_EQ(rebuilds[0], rebuilds[1]);
  EXPECT_GT(rebuilds[0], 4u);   // the threaded rebuild ran several times
  EXPECT_LT(rebuilds[0], 30u);  // and the threaded filter on reused lists
  set_threads(2);
}

// Two spheres of radius 1 with the default skin s = 1 (r_max): the list holds pairs
// closer than r_i + r_j + s = 3 at the rebuild.
TEST(ContactVerlet, RebuildsExactlyWhenTheTwoLargestMovesExceedTheSkin) {
  const std::vector<double> r = {1.0, 1.0, 1.0};
  // Start: particles 0 and 1 are 3.2 apart (not candidates); particle 2 far away.
  std::vector<Vec3> x = {Vec3(0, 0, 0), Vec3(3.2, 0, 0), Vec3(100, 0, 0)};
  ContactSearchBuffers list;
  std::vector<IndexPair> pairs;
  find_overlapping_pairs(x, r, list, pairs);
  EXPECT_TRUE(pairs.empty());
  EXPECT_EQ(list.rebuilds, 1u);
  EXPECT_TRUE(list.candidates.empty());
  EXPECT_DOUBLE_EQ(list.skin_m, 1.0);

  // Both move 0.45 towards each other (sum 0.9 < s): no rebuild, and indeed no overlap
  // is possible (distance 2.3 > 2), which is what the criterion guarantees.
  x[0].x() = 0.45;
  x[1].x() = 2.75;
  find_overlapping_pairs(x, r, list, pairs);
  EXPECT_TRUE(pairs.empty());
  EXPECT_EQ(list.rebuilds, 1u);

  // One particle moves far (1.2 > s) while the other stays: a single large move must
  // trigger a rebuild too, and the new overlap is found.
  x[0].x() = 1.25;  // |dx0| = 1.25, distance to particle 1 now 1.5 < 2
  find_overlapping_pairs(x, r, list, pairs);
  EXPECT_EQ(list.rebuilds, 2u);
  EXPECT_EQ(pairs, (std::vector<IndexPair>{{0, 1}}));

  // Moves of 0.6 and 0.5 (sum 1.1 > s, each below s): rebuilt (the sum is the criterion,
  // not each move against s / 2 alone nor against s alone).
  x[0].x() += 0.6;
  x[2].x() += 0.5;
  find_overlapping_pairs(x, r, list, pairs);
  EXPECT_EQ(list.rebuilds, 3u);
  // Moves of 0.3 and 0.3 (sum 0.6): reused.
  x[0].x() -= 0.3;
  x[1].x() += 0.3;
  find_overlapping_pairs(x, r, list, pairs);
  EXPECT_EQ(list.rebuilds, 3u);
  EXPECT_EQ(pairs, find_overlapping_pairs_brute(x, r));

  // A changed radius or particle count rebuilds whatever the moves.
  std::vector<double> r2 = r;
  r2[2] = 1.5;
  find_overlapping_pairs(x, r2, list, pairs);
  EXPECT_EQ(list.rebuilds, 4u);
  x.push_back(Vec3(50, 0, 0));
  r2.push_back(1.0);
  find_overlapping_pairs(x, r2, list, pairs);
  EXPECT_EQ(list.rebuilds, 5u);
  EXPECT_EQ(pairs, find_overlapping_pairs_brute(x, r2));
}

// A pair 1e-5 m inside r_i + r_j + (allowed skin) when the list is built, at the paper
// cloud's coordinates (large offsets), then moved together by the whole allowed skin: it
// overlaps by 1e-5 m, the list is reused (no rebuild) and still holds it.
TEST(ContactVerlet, PairsAtTheEdgeOfTheSkinAreKept) {
  const std::vector<double> r = {2150.0, 2150.0, 2150.0};
  const Vec3 far(7.9e6, -3.1e6, 2.2e6);
  ContactSearchBuffers list;
  std::vector<IndexPair> pairs;
  // A third sphere fixes r_max and the skin s = 2150 m before the pair is placed.
  std::vector<Vec3> x = {far, far + Vec3(1e5, 0, 0), far + Vec3(-1e5, 0, 0)};
  find_overlapping_pairs(x, r, list, pairs);
  const double allowed = list.allowed_m;
  ASSERT_GT(allowed, 0.999 * 2150.0);
  ASSERT_LT(allowed, 2150.0);
  list.reset();
  x[1] = far + Vec3(2.0 * 2150.0 + allowed - 1e-5, 0, 0);
  find_overlapping_pairs(x, r, list, pairs);
  EXPECT_TRUE(pairs.empty());
  ASSERT_EQ(list.candidates.size(), 1u);
  const std::uint64_t rebuilds = list.rebuilds;
  const double d = 0.5 * allowed * (1.0 - 1e-12);
  x[0].x() += d;
  x[1].x() -= d;
  find_overlapping_pairs(x, r, list, pairs);
  EXPECT_EQ(list.rebuilds, rebuilds) << "the list should have been reused";
  EXPECT_EQ(pairs, find_overlapping_pairs_brute(x, r));
  EXPECT_EQ(pairs, (std::vector<IndexPair>{{0, 1}}));
}

TEST(ContactVerlet, ZeroSkinIsAFreshSearchAndNaNsForceARebuild) {
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(0.0, 20.0);
  std::vector<Vec3> x;
  std::vector<double> r;
  for (int i = 0; i < 800; ++i) {
    x.emplace_back(u(rng), u(rng), u(rng));
    r.push_back(0.5 + 0.05 * u(rng));
  }
  ContactSearchBuffers none;
  none.skin_over_radius = 0.0;
  std::vector<IndexPair> pairs;
  find_overlapping_pairs(x, r, none, pairs);
  EXPECT_EQ(pairs, find_overlapping_pairs_brute(x, r));
  EXPECT_EQ(none.rebuilds, 0u);
  EXPECT_TRUE(none.candidates.empty());

  ContactSearchBuffers list;
  find_overlapping_pairs(x, r, list, pairs);
  EXPECT_EQ(pairs, find_overlapping_pairs_brute(x, r));
  x[3].x() = std::nan("");
  find_overlapping_pairs(x, r, list, pairs);
  EXPECT_EQ(list.rebuilds, 2u);
}

TEST(NeighbourSkin, CandidatesMatchTheBruteForceOracle) {
  for (double skin : {0.0, 0.3, 1.0, 2.5}) {
    std::mt19937_64 rng(17);
    std::uniform_real_distribution<double> u(0.0, 25.0), rad(0.3, 1.5);
    std::vector<Vec3> x;
    std::vector<double> r;
    for (int i = 0; i < 1500; ++i) {
      x.emplace_back(u(rng), u(rng), u(rng));
      r.push_back(rad(rng));
    }
    x.emplace_back(1e6, 0, 0);  // far outlier: the hashed cells
    r.push_back(1.0);
    x.emplace_back(1e6 + 1.9 + 0.9 * skin, 0, 0);
    r.push_back(1.0);
    NeighbourSearchBuffers buf;
    std::vector<IndexPair> pairs;
    find_pairs_within_skin(x, r, skin, buf, pairs);
    const auto oracle = find_pairs_within_skin_brute(x, r, skin);
    EXPECT_EQ(pairs, oracle) << skin;
    EXPECT_EQ(pairs.back(), IndexPair(1500, 1501)) << skin;
    if (skin == 0.0) {
      EXPECT_EQ(oracle, find_overlapping_pairs_brute(x, r));
    }
  }
}

// update_pair_candidates, the list alone (used by gravity_near.hpp with its own test): its
// candidates are sorted pairs i < j that hold every overlapping pair, at every step of a
// moving cloud; it reports a rebuild exactly when the candidates changed.
TEST(ContactVerlet, CandidatesHoldEveryOverlapAndReportTheirRebuilds) {
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> u(0.0, 20.0), w(-1.0, 1.0);
  std::vector<Vec3> x, v;
  std::vector<double> r;
  for (int i = 0; i < 800; ++i) {
    x.emplace_back(u(rng), u(rng), u(rng));
    v.emplace_back(w(rng), w(rng), w(rng));
    r.push_back(0.5 + 0.05 * u(rng));
  }
  ContactSearchBuffers list;
  std::uint64_t rebuilt = 0, kept = 0;
  for (int step = 0; step < 60; ++step) {
    const std::vector<IndexPair> before = list.candidates;
    const std::uint64_t rebuilds_before = list.rebuilds;
    const bool was_rebuilt = update_pair_candidates(x, r, list);
    (was_rebuilt ? rebuilt : kept) += 1;
    EXPECT_EQ(list.rebuilds, rebuilds_before + (was_rebuilt ? 1u : 0u)) << step;
    if (!was_rebuilt) {
      EXPECT_EQ(list.candidates, before) << step;
    }
    EXPECT_TRUE(std::is_sorted(list.candidates.begin(), list.candidates.end())) << step;
    for (const auto& [i, j] : list.candidates) ASSERT_LT(i, j) << step;
    for (const IndexPair& pair : find_overlapping_pairs_brute(x, r))
      ASSERT_TRUE(std::binary_search(list.candidates.begin(), list.candidates.end(), pair))
          << "step " << step << ": overlap " << pair.first << "-" << pair.second << " missing";
    for (std::size_t i = 0; i < x.size(); ++i) x[i] += 0.02 * v[i];
  }
  EXPECT_GT(rebuilt, 1u);
  EXPECT_GT(kept, 10u) << "the list should mostly be reused";
}

}  // namespace
}  // namespace cairn
