// The "pkdgrav" contact scheme reproduces the results of the code before the scheme
// switch bit for bit: a frictional clump stepped by the Stepper (contacts only) for
// both slip rules is hashed, and the hashes were recorded from that code (commit
// 913d95e, before the new default scheme).
#include <cstdint>

#include <gtest/gtest.h>

#include "integrator/leapfrog.hpp"
#include "tests/integrator/contact_testing.hpp"

namespace cairn {
namespace {

using namespace cairn::testing;

std::uint64_t run_clump(SlipRule rule) {
  const double r = 1.0;
  Particles p = lattice_clump(4, r, 0.02, 0.05, 0.05, 7, 0.1);
  ContactModel m = simple_model(1.0e5, 0.5, 0.5, 0.7, 0.1, 0.1, 0.5);
  m.slip_rule = rule;
  m.scheme = ContactScheme::pkdgrav;
  StepperOptions o;
  o.dt_s = 0.1 * std::sqrt(500.0 / 1.0e5);  // ~tau/30 for the lightest pair
  o.contacts = m;
  Stepper s(o);
  s.compute_initial_accelerations(p, 0, false);
  for (std::uint64_t k = 0; k < 400; ++k) s.advance(p, k, false);
  return state_hash(p);
}

TEST(ContactPkdgravScheme, ReproducesThePreSwitchCodeBitForBit) {
  RecordProperty("pkdgrav", std::to_string(run_clump(SlipRule::pkdgrav)));
  RecordProperty("coulomb", std::to_string(run_clump(SlipRule::coulomb)));
  std::printf("hash pkdgrav %llu coulomb %llu\n",
              static_cast<unsigned long long>(run_clump(SlipRule::pkdgrav)),
              static_cast<unsigned long long>(run_clump(SlipRule::coulomb)));
  EXPECT_EQ(run_clump(SlipRule::pkdgrav), 10165347901595450293ULL);
  EXPECT_EQ(run_clump(SlipRule::coulomb), 12750977838939956346ULL);
}

}  // namespace
}  // namespace cairn
