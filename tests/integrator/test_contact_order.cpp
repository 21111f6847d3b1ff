// The contact-local order (integrator/SSDEM.md sec. 5.7): the solver may work on copies of
// the particles in Morton order. Which slots it chose, and since when, must not change a
// bit of the result; it takes them only when the caller's order scatters the contacts.
#include <algorithm>
#include <numeric>
#include <random>
#include <vector>

#include <gtest/gtest.h>

#ifdef _OPENMP
#include <omp.h>
#endif

#include "integrator/contacts.hpp"
#include "contact_testing.hpp"

using namespace cairn;
using namespace cairn::testing;

namespace {

// The same particles in a random index order (ids, masses, radii and states move together).
Particles shuffled(const Particles& p, std::uint64_t seed) {
  std::vector<std::size_t> order(p.size());
  std::iota(order.begin(), order.end(), std::size_t{0});
  std::mt19937_64 rng(seed);
  std::shuffle(order.begin(), order.end(), rng);
  Particles q;
  for (const std::size_t k : order)
    q.push_back(p.id[k], p.mass_kg[k], p.radius_m[k], p.position_m[k], p.velocity_m_s[k], p.spin_rad_s[k]);
  return q;
}

// The reach scaled to the clumps' size (1000 spheres: 64 slots, as 4096 is to 1e5).
ContactModel order_model(ContactScheme scheme, double mu) {
  ContactModel m = simple_model(1.0e6, 0.5, mu, 0.5, mu > 0.0 ? 0.2 : 0.0, mu > 0.0 ? 0.3 : 0.0, 0.5, scheme);
  m.local_order_reach = 64;
  return m;
}

double clump_step(const ContactModel& m) {
  const double mu = 0.5 * 1000.0;  // two spheres of radius ~1 m and 1000 kg/m^3 r^3
  return contact_time(m.k_n, mu, m.eps_n) / 30.0;
}

// A 1000-sphere clump in a random index order takes the Morton slots from its second step.
// A fresh solver given the history (a restart) starts in the caller's order and takes them
// one step later: its pairs then sit in other slots, in another order. Both runs must stay
// bit-identical, for both schemes, with and without friction; the test fails if any sum
// over pairs ran in slot order.
TEST(ContactLocalOrder, OtherSlotsGiveBitIdenticalResults) {
  for (const ContactScheme scheme : {ContactScheme::trapezoid, ContactScheme::pkdgrav})
    for (const double mu : {0.0, 0.5}) {
      SCOPED_TRACE(std::string(scheme == ContactScheme::trapezoid ? "trapezoid" : "pkdgrav") +
                   " mu " + std::to_string(mu));
      const ContactModel model = order_model(scheme, mu);
      KdkLoop a(shuffled(lattice_clump(10, 1.0, 0.03, 0.02, 0.05, 21, 0.2), 5), model, clump_step(model));
      a.initial_forces();
      for (int s = 0; s < 20; ++s) a.advance();
      ASSERT_TRUE(a.stats.local_order);
      ASSERT_GT(a.stats.n_contacts, 1000u);

      KdkLoop b = restarted(a);
      for (int s = 0; s < 30; ++s) {
        a.advance();
        b.advance();
        if (s == 0) {
          EXPECT_FALSE(b.stats.local_order);  // its first step: the caller's order
        } else {
          EXPECT_TRUE(b.stats.local_order);
        }
        ASSERT_EQ(a.stats.dissipated_normal_J, b.stats.dissipated_normal_J) << "step " << s;
        ASSERT_EQ(a.stats.elastic_J, b.stats.elastic_J) << "step " << s;
        ASSERT_EQ(a.stats.max_overlap_id_a, b.stats.max_overlap_id_a) << "step " << s;
      }
      EXPECT_EQ(bit_differences(a, b), "");
    }
}

// In the Morton order the result does not depend on the thread count either: a 14^3 clump
// (2744 spheres, ~7000 contacts: every particle and pair loop threaded) for 1 and 2 threads.
TEST(ContactLocalOrder, ResultsDoNotDependOnTheThreadCount) {
#ifdef _OPENMP
  for (const ContactScheme scheme : {ContactScheme::trapezoid, ContactScheme::pkdgrav}) {
    const ContactModel model = order_model(scheme, 0.5);
    const Particles start = shuffled(lattice_clump(14, 1.0, 0.03, 0.02, 0.05, 21, 0.2), 9);
    std::vector<KdkLoop> runs;
    for (const int threads : {1, 2}) {
      omp_set_num_threads(threads);
      KdkLoop loop(start, model, clump_step(model));
      loop.initial_forces();
      for (int s = 0; s < 15; ++s) loop.advance();
      EXPECT_TRUE(loop.stats.local_order);
      runs.push_back(std::move(loop));
    }
    omp_set_num_threads(2);
    EXPECT_EQ(bit_differences(runs[0], runs[1]), "");
    EXPECT_EQ(runs[0].stats.dissipated_normal_J, runs[1].stats.dissipated_normal_J);
  }
#else
  GTEST_SKIP() << "built without OpenMP";
#endif
}

// The caller's order is kept where it already holds a contact's two particles near in
// memory (a 4^3 lattice: index distance <= 21 against the reach of 64), and taken over by
// the Morton order where it does not (10^3 built row by row: x neighbours 100 apart); at
// the default reach (4096) a 1000-sphere clump always keeps the caller's order.
TEST(ContactLocalOrder, KeepsAnOrderedCallerOnlyWhereItIsNear) {
  const ContactModel model = order_model(ContactScheme::trapezoid, 0.5);
  for (const int side : {4, 10}) {
    KdkLoop loop(lattice_clump(side, 1.0, 0.03, 0.02, 0.05, 21, 0.2), model, clump_step(model));
    loop.initial_forces();
    for (int s = 0; s < 3; ++s) loop.advance();
    EXPECT_EQ(loop.stats.local_order, side == 10) << side;
  }
  ContactModel default_reach = model;
  default_reach.local_order_reach = ContactModel{}.local_order_reach;
  KdkLoop loop(shuffled(lattice_clump(10, 1.0, 0.03, 0.02, 0.05, 21, 0.2), 5), default_reach,
               clump_step(model));
  loop.initial_forces();
  for (int s = 0; s < 3; ++s) loop.advance();
  EXPECT_FALSE(loop.stats.local_order);
}

// The physics does not depend on the order either: a shuffled clump follows the ordered one
// to round-off (the sums run in each caller's index order, so the bits differ), and the
// contact network is the same.
TEST(ContactLocalOrder, AShuffledClumpFollowsTheOrderedOneToRoundOff) {
  const ContactModel model = order_model(ContactScheme::trapezoid, 0.5);
  const Particles ordered = lattice_clump(10, 1.0, 0.03, 0.02, 0.05, 21, 0.2);
  KdkLoop a(ordered, model, clump_step(model));
  KdkLoop b(shuffled(ordered, 5), model, clump_step(model));
  a.initial_forces();
  b.initial_forces();
  for (int s = 0; s < 40; ++s) {
    a.advance();
    b.advance();
    ASSERT_EQ(a.stats.n_contacts, b.stats.n_contacts) << "step " << s;
  }
  double worst = 0.0, scale = 0.0;
  for (std::size_t i = 0; i < a.p.size(); ++i) {
    const auto j = static_cast<std::size_t>(
        std::find(b.p.id.begin(), b.p.id.end(), a.p.id[i]) - b.p.id.begin());
    ASSERT_LT(j, b.p.size());
    worst = std::max(worst, (a.p.velocity_m_s[i] - b.p.velocity_m_s[j]).norm());
    scale = std::max(scale, a.p.velocity_m_s[i].norm());
  }
  EXPECT_GT(worst, 0.0);            // the bits do differ (another order of the sums)
  EXPECT_LT(worst, 1e-6 * scale);   // by round-off grown over 40 steps of a dense clump
}

}  // namespace
