// Resolution scaling as a scene rule ([cloud] scale_contacts_with_n): the derived k_n
// against the closed form k_ref (N_ref/N)^(1/3), against the m/r^2 ratio computed from the
// particle mass and radius, against the demo suite's hand-scaled value, and the errors.
#include <cmath>
#include <string>

#include <gtest/gtest.h>

#include "core/astro.hpp"
#include "core/error.hpp"
#include "core/resolution.hpp"
#include "core/scene.hpp"
#include "testing/scene_errors.hpp"

using namespace cairn;

namespace {

constexpr double kRelTol = 1e-12;

std::string scaled_scene(double n, const std::string& extra_cloud = "", const std::string& extra_contacts = "",
                         const std::string& dt = "\"auto\"") {
  return "[run]\nt_end_s = 100.0\ndt_s = " + dt + "\n[cloud]\nn_particles = " +
         std::to_string(static_cast<long long>(n)) + "\nmass_kg = 4.19e18\nscale_contacts_with_n = true\n" +
         extra_cloud + "[contacts]\neps_n = 0.5\nsteps_per_collision = 10\n" + extra_contacts;
}

std::string error_of(const std::string& text) { return ::cairn::testing::scene_error_of(text); }

}  // namespace

TEST(Resolution, ScaledKnFollowsTheCubeRootOfTheParticleNumber) {
  for (double n : {1.0e3, 2.0e3, 5.0e3, 1.0e4, 3.0e4, 1.0e5}) {
    const Scene s = parse_scene_text(scaled_scene(n), "s.toml");
    ASSERT_TRUE(s.contacts && s.contacts->k_n) << n;
    const double expected = 1.0e11 * std::pow(1.0e5 / n, 1.0 / 3.0);
    EXPECT_NEAR(*s.contacts->k_n, expected, kRelTol * expected) << "N = " << n;
  }
}

TEST(Resolution, KnScalesAsParticleMassOverRadiusSquared) {
  // Independent of the cube-root form: k_n(N) / k_n(N_ref) = (m/r^2)(N) / (m/r^2)(N_ref),
  // with m = M/N and r from the particle density (the cloud's own spheres).
  const double mass = 4.19e18, rho = 1000.0;
  const auto m_over_r2 = [&](double n) {
    const double m = mass / n, r = sphere_radius_m(m, rho);
    return m / (r * r);
  };
  for (double n : {1.0e3, 1.0e4, 1.0e5}) {
    const Scene s = parse_scene_text(scaled_scene(n), "s.toml");
    const double expected = 1.0e11 * m_over_r2(n) / m_over_r2(1.0e5);
    EXPECT_NEAR(*s.contacts->k_n, expected, 1e-10 * expected) << "N = " << n;
  }
}

TEST(Resolution, MatchesTheDemoSuitesHandScaledStiffness) {
  // k_n = 4.64e11 at N = 1000: the value data/suites/demo.toml set by hand before issue 21 (3 digits).
  const Scene s = parse_scene_text(scaled_scene(1000), "s.toml");
  EXPECT_NEAR(*s.contacts->k_n, 4.64e11, 0.0005 * 4.64e11);
  // data/scenes/small.toml: 3.684e11 at N = 2000.
  const Scene small = parse_scene_text(scaled_scene(2000), "s.toml");
  EXPECT_NEAR(*small.contacts->k_n, 3.684e11, 0.0005 * 3.684e11);
}

TEST(Resolution, ReferenceKeysAreHonoured) {
  const Scene s = parse_scene_text(
      scaled_scene(8000, "reference_n_particles = 1000\nreference_k_n = 2.0e10\n"), "s.toml");
  EXPECT_NEAR(*s.contacts->k_n, 2.0e10 * 0.5, kRelTol * 1e10);  // (1000/8000)^(1/3) = 1/2
  EXPECT_NEAR(scaled_time_ratio(8000, 1000), 0.5, kRelTol);
  EXPECT_NEAR(scaled_k_n(1.0e5, 1.0e5, 1.0e11), 1.0e11, kRelTol * 1e11);
}

TEST(Resolution, OffByDefaultAndTheGivenStiffnessIsKept) {
  const Scene s = parse_scene_text(
      "[run]\nt_end_s = 1.0\ndt_s = \"auto\"\n[cloud]\nn_particles = 1000\n[contacts]\nk_n = 7.0e11\n", "s.toml");
  EXPECT_FALSE(s.cloud->scale_contacts_with_n);
  EXPECT_EQ(*s.contacts->k_n, 7.0e11);
  EXPECT_EQ(s.cloud->reference_n_particles, 1.0e5);
  EXPECT_EQ(s.cloud->reference_k_n, 1.0e11);
  // Without the rule a stiffness is still required.
  EXPECT_NE(error_of("[run]\nt_end_s = 1.0\ndt_s = \"auto\"\n[cloud]\n[contacts]\neps_n = 0.5\n")
                .find("missing stiffness"),
            std::string::npos);
}

TEST(Resolution, ConflictingOrMissingInputsAreNamed) {
  EXPECT_NE(error_of(scaled_scene(1000, "", "k_n = 1e11\n")).find("remove k_n"), std::string::npos);
  EXPECT_NE(error_of(scaled_scene(1000, "", "max_overlap = 0.2\nreference_speed_m_s = 1.0\n")).find("max_overlap"),
            std::string::npos);
  const std::string dt = error_of(scaled_scene(1000, "", "", "5.0"));
  EXPECT_NE(dt.find("s.toml: [cloud] scale_contacts_with_n = true needs [run] dt_s = \"auto\""), std::string::npos)
      << dt;
  EXPECT_NE(error_of("[run]\nt_end_s = 1.0\ndt_s = 1.0\n[cloud]\nscale_contacts_with_n = true\n")
                .find("needs a [contacts] section"),
            std::string::npos);
  EXPECT_NE(error_of(scaled_scene(1000, "reference_k_n = 0\n")).find("reference_k_n"), std::string::npos);
  EXPECT_NE(error_of(scaled_scene(1000, "scale_contacts_with_n = 1\n")).find("scale_contacts_with_n"),
            std::string::npos);
}
