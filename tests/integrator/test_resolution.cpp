// Resolution scaling checked through the contact model and a simulated collision: tau and
// the "auto" step follow (N_ref/N)^(1/3) at the same steps per collision, and a head-on
// pair at a fixed speed reaches the same peak overlap fraction at two N (the purpose of the
// rule), while a fixed k_n does not.
#include <algorithm>
#include <cmath>
#include <optional>
#include <string>

#include <gtest/gtest.h>

#include "core/astro.hpp"
#include "core/scene.hpp"
#include "integrator/contact_testing.hpp"
#include "integrator/contacts.hpp"

using namespace cairn;
using namespace cairn::testing;

namespace {

constexpr double kCloudMass_kg = 4.19e18, kDensity = 1000.0, kEps = 0.5;

Scene scaled_scene(double n) {
  return parse_scene_text("[run]\nt_end_s = 100.0\ndt_s = \"auto\"\n[cloud]\nn_particles = " +
                              std::to_string(static_cast<long long>(n)) +
                              "\nmass_kg = 4.19e18\nscale_contacts_with_n = true\n[contacts]\neps_n = 0.5\n"
                              "steps_per_collision = 20\n",
                          "s.toml");
}

double particle_mass(double n) { return kCloudMass_kg / n; }
double particle_radius(double n) { return sphere_radius_m(particle_mass(n), kDensity); }

// Two equal spheres of the cloud at resolution n, touching, approaching at v0.
Particles pair_at(double n, double v0) {
  return head_on_pair(particle_mass(n), particle_mass(n), particle_radius(n), particle_radius(n), v0);
}

// Largest overlap / radius over one collision of the pair, simulated with the solver.
double simulated_peak_overlap_fraction(double n, double k_n, double v0) {
  const double mu = 0.5 * particle_mass(n);
  const double dt = contact_time(k_n, mu, kEps) / 200.0;
  KdkLoop loop(pair_at(n, v0), simple_model(k_n, kEps), dt);
  loop.initial_forces();
  double peak = 0.0;
  for (int s = 0; s < 400; ++s) {
    loop.advance();
    peak = std::max(peak, loop.stats.max_overlap_fraction);
  }
  return peak;
}

}  // namespace

TEST(ResolutionScaling, CollisionTimeAndStepFollowTheRule) {
  // Reference: the paper's N = 1e5 spheres with k_n = 1e11, independent closed form.
  const double tau_ref = contact_time(1.0e11, 0.5 * particle_mass(1.0e5), kEps);
  for (double n : {1.0e3, 3.0e3, 1.0e4, 1.0e5}) {
    const Scene s = scaled_scene(n);
    const ContactModel model = make_contact_model(*s.contacts, pair_at(n, 0.0));
    const double tau_expected = tau_ref * std::pow(1.0e5 / n, 1.0 / 3.0);
    EXPECT_NEAR(model.collision_time_s, tau_expected, 1e-9 * tau_expected) << "N = " << n;
    const double dt = choose_timestep_s(*s.contacts, model, s.run.dt_s);
    EXPECT_NEAR(dt, tau_expected / 20.0, 1e-9 * tau_expected) << "N = " << n;
    EXPECT_NEAR(model.collision_time_s / dt, 20.0, 1e-9) << "N = " << n;
  }
}

TEST(ResolutionScaling, HeadOnPeakOverlapFractionIsTheSameAtTwoN) {
  const double v0 = 3.0;  // m/s, a typical impact speed in the collapsed cloud
  const double k_low = *scaled_scene(500).contacts->k_n, k_high = *scaled_scene(1.0e5).contacts->k_n;
  const double f_low = simulated_peak_overlap_fraction(500, k_low, v0);
  const double f_high = simulated_peak_overlap_fraction(1.0e5, k_high, v0);
  ASSERT_GT(f_high, 1e-3);
  EXPECT_NEAR(f_low / f_high, 1.0, 1e-3) << f_low << " vs " << f_high;
  // The closed form of the damped oscillator agrees with the simulation, to the scheme's
  // first-order dashpot error at 200 steps per collision (~0.3 %, test_contact_normal.cpp).
  EXPECT_NEAR(f_high, peak_overlap(k_high, 0.5 * particle_mass(1.0e5), kEps, v0) / particle_radius(1.0e5),
              1e-2 * f_high);
  // Control: keeping k_n = 1e11 at N = 500 gives (1e5/500)^(1/6) = 2.42 times the fraction.
  const double f_fixed = simulated_peak_overlap_fraction(500, 1.0e11, v0);
  EXPECT_NEAR(f_fixed / f_high, std::pow(1.0e5 / 500.0, 1.0 / 6.0), 0.01);
}
