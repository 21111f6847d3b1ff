// data/scenes/*.toml: they parse, carry the paper's parameters, and their step resolves
// the contacts as documented in their comments.
#include <cmath>
#include <string>

#include <gtest/gtest.h>

#include "core/scene.hpp"
#include "core/units.hpp"
#include "integrator/contacts.hpp"
#include "integrator/initial_conditions.hpp"

namespace cairn {
namespace {

std::string scene_path(const std::string& name) {
  return std::string(CAIRN_SOURCE_DIR) + "/data/scenes/" + name;
}

// A representative particle set of a scene's cloud without placing N spheres: two equal
// spheres of the cloud's particle mass and radius (the lightest pair).
Particles pair_of(const CloudParams& c) {
  const double m = c.mass_kg / static_cast<double>(c.n_particles);
  const double r = sphere_radius_m(m, c.particle_density_kg_m3);
  Particles p;
  p.push_back(0, m, r, Vec3(0, 0, 0), Vec3::Zero());
  p.push_back(1, m, r, Vec3(10 * r, 0, 0), Vec3::Zero());
  return p;
}

// tau = sqrt(mu / k_n) sqrt(pi^2 + ln^2 eps_n) for a linear spring-dashpot with reduced
// mass mu (Schwartz et al. 2012, eq. 11 inverted).
double collision_time(double m, double k_n, double eps_n) {
  const double l = std::log(eps_n);
  return std::sqrt(0.5 * m / k_n) * std::sqrt(units::pi * units::pi + l * l);
}

TEST(Scenes, PaperSceneHoldsThePublishedParameters) {
  const Scene s = parse_scene_file(scene_path("paper.toml"));
  ASSERT_TRUE(s.cloud && s.gravity && s.contacts);
  EXPECT_EQ(s.cloud->n_particles, 100000u);
  EXPECT_EQ(s.cloud->mass_kg, 4.19e18);
  EXPECT_EQ(s.cloud->particle_density_kg_m3, 1000.0);
  EXPECT_EQ(s.cloud->a_sun_au, 1.0);
  EXPECT_EQ(s.cloud->radius_over_rhill, 0.6);
  EXPECT_EQ(s.gravity->theta, 0.5);
  ASSERT_TRUE(s.contacts->k_n.has_value());
  EXPECT_EQ(*s.contacts->k_n, 1.0e11);
  EXPECT_EQ(s.contacts->eps_n, 0.5);
  EXPECT_EQ(s.contacts->eps_t, 1.0);
  EXPECT_EQ(s.contacts->mu_s, 0.0);
  ASSERT_TRUE(s.run.dt_s.has_value());
  EXPECT_EQ(*s.run.dt_s, 4.7);
  EXPECT_NEAR(s.run.t_end_s / units::year_s, 1.0, 0.02);
  EXPECT_FALSE(s.tides.has_value());

  // The documented tau/dt = 9.9: accepted thanks to min_steps_per_collision = 9.
  const Particles pair = pair_of(*s.cloud);
  const ContactModel model = make_contact_model(*s.contacts, pair);
  const double tau = collision_time(pair.mass_kg[0], 1.0e11, 0.5);
  EXPECT_NEAR(model.collision_time_s / tau, 1.0, 1e-9);
  EXPECT_NEAR(tau / 4.7, 9.9, 0.05);
  EXPECT_EQ(choose_timestep_s(*s.contacts, model, s.run.dt_s), 4.7);
}

TEST(Scenes, SmallSceneIsThePaperCloudWithScaledStiffness) {
  const Scene paper = parse_scene_file(scene_path("paper.toml"));
  const Scene small = parse_scene_file(scene_path("small.toml"));
  ASSERT_TRUE(small.cloud && small.gravity && small.contacts);
  EXPECT_EQ(small.cloud->n_particles, 2000u);
  // Same cloud, same contact coefficients.
  EXPECT_EQ(small.cloud->mass_kg, paper.cloud->mass_kg);
  EXPECT_EQ(small.cloud->particle_density_kg_m3, paper.cloud->particle_density_kg_m3);
  EXPECT_EQ(small.cloud->radius_over_rhill, paper.cloud->radius_over_rhill);
  EXPECT_EQ(small.cloud->f_rotation, paper.cloud->f_rotation);
  EXPECT_EQ(small.contacts->eps_n, paper.contacts->eps_n);
  EXPECT_EQ(small.contacts->eps_t, paper.contacts->eps_t);
  // k_n scaled by the radius ratio (N ratio^(1/3)) keeps x_max / r fixed.
  const double radius_ratio = std::cbrt(100000.0 / 2000.0);
  EXPECT_NEAR(*small.contacts->k_n / (*paper.contacts->k_n * radius_ratio), 1.0, 1e-3);
  // And the step keeps ~10 steps per collision without lowering the default floor.
  const Particles pair = pair_of(*small.cloud);
  const ContactModel model = make_contact_model(*small.contacts, pair);
  const double steps = model.collision_time_s / *small.run.dt_s;
  EXPECT_GE(steps, 10.0);
  EXPECT_LT(steps, 10.5);
  EXPECT_NO_THROW(choose_timestep_s(*small.contacts, model, small.run.dt_s));
  // Its cloud can be built.
  EXPECT_EQ(make_cloud(*small.cloud, small.run.seed, units::G_SI).particles.size(), 2000u);
}

}  // namespace
}  // namespace cairn
