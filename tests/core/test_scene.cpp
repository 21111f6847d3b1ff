// Scene parsing: defaults, every key's type and range, unknown keys with a
// suggestion, and the cross-section rules of docs/scene.md.
#include <gtest/gtest.h>

#include "core/error.hpp"
#include "core/scene.hpp"
#include "testing/scene_errors.hpp"

using namespace cairn;

namespace {

const char* kMinimal = R"(
[run]
t_end_s = 100.0
dt_s = 1.0
[cloud]
)";

std::string error_of(const std::string& text) { return ::cairn::testing::scene_error_of(text); }

}  // namespace

TEST(Scene, DesignExampleMapsOntoTheStructs) {
  const Scene s = parse_scene_text(R"(
initial = "ics.h5"
[run]
t_end_s = 3.0e6
dt_s = 17.0
output_every_s = 1.0e5
seed = 1
[cloud]
n_particles = 2000
mass_kg = 4.19e18
particle_density_kg_m3 = 1000.0
a_sun_au = 1.0
radius_over_rhill = 0.6
f_rotation = 0.6
[gravity]
theta = 0.5
[contacts]
k_n = 1.0e11
eps_n = 0.5
eps_t = 1.0
mu_s = 0.0
mu_r = 0.0
mu_t = 0.0
beta = 0.5
steps_per_collision = 20
[tides]
enabled = false
)", "design.toml");
  EXPECT_EQ(s.initial.value(), "ics.h5");
  EXPECT_EQ(s.run.t_end_s, 3.0e6);
  EXPECT_EQ(s.run.dt_s.value(), 17.0);
  EXPECT_EQ(s.run.output_every_s, 1.0e5);
  EXPECT_EQ(s.cloud->n_particles, 2000u);
  EXPECT_EQ(s.cloud->mass_kg, 4.19e18);
  EXPECT_EQ(s.gravity->theta, 0.5);
  EXPECT_EQ(s.contacts->k_n.value(), 1.0e11);
  EXPECT_EQ(s.contacts->steps_per_collision, 20.0);
  EXPECT_FALSE(s.tides.has_value()) << "tides disabled means the physics is off";
}

TEST(Scene, AbsentSectionsSwitchPhysicsOffAndDefaultsApply) {
  const Scene s = parse_scene_text(kMinimal, "m.toml");
  EXPECT_FALSE(s.gravity || s.contacts || s.tides);
  ASSERT_TRUE(s.cloud);
  EXPECT_EQ(s.cloud->n_particles, 2000u);
  EXPECT_EQ(s.run.output_every_s, 100.0) << "output interval defaults to the run length";
  EXPECT_EQ(s.run.seed, 1u);
}

TEST(Scene, AutoStepNeedsContacts) {
  EXPECT_NE(error_of("[run]\nt_end_s = 1.0\ndt_s = \"auto\"\n[cloud]\n").find("needs a [contacts] section"),
            std::string::npos);
  const Scene s = parse_scene_text(
      "[run]\nt_end_s = 1.0\ndt_s = \"auto\"\n[cloud]\n[contacts]\nk_n = 1e11\n", "a.toml");
  EXPECT_FALSE(s.run.dt_s.has_value());
}

TEST(Scene, UnknownKeysAreErrorsWithASuggestion) {
  EXPECT_EQ(error_of(std::string(kMinimal) + "n_particls = 5\n"),
            "s.toml: [cloud] unknown key \"n_particls\" (did you mean \"n_particles\"?)");
  EXPECT_NE(error_of(std::string(kMinimal) + "[gravty]\ntheta = 0.5\n").find("did you mean \"gravity\""),
            std::string::npos);
  EXPECT_NE(error_of("[run]\nt_end_s = 1.0\ndt_s = 1.0\nsede = 3\n[cloud]\n").find("did you mean \"seed\""),
            std::string::npos);
}

TEST(Scene, WrongTypesNameTheKeyAndValue) {
  EXPECT_EQ(error_of("[run]\nt_end_s = \"long\"\ndt_s = 1.0\n[cloud]\n"),
            "s.toml: [run] t_end_s = \"long\" has the wrong type: expected a number");
  EXPECT_EQ(error_of(std::string(kMinimal) + "n_particles = 2.5\n"),
            "s.toml: [cloud] n_particles = 2.5 has the wrong type: expected an integer");
  EXPECT_NE(error_of(std::string(kMinimal) + "[tides]\nenabled = 1\n").find("expected true or false"),
            std::string::npos);
}

TEST(Scene, OutOfRangeValuesNameKeyValueAndRange) {
  EXPECT_EQ(error_of(std::string(kMinimal) + "[contacts]\nk_n = 1e11\neps_n = 1.5\n"),
            "s.toml: [contacts] eps_n = 1.5 is out of range (allowed 0 <= eps_n <= 1)");
  EXPECT_EQ(error_of("[run]\nt_end_s = -3\ndt_s = 1.0\n[cloud]\n"),
            "s.toml: [run] t_end_s = -3 is out of range (allowed 0 < t_end_s)");
  EXPECT_NE(error_of(std::string(kMinimal) + "[gravity]\ntheta = 2\n").find("allowed 0 <= theta <= 1)"),
            std::string::npos);
  EXPECT_NE(error_of(std::string(kMinimal) + "[gravity]\nmethod = \"p3m\"\n").find("allowed: \"tree\", \"direct\", \"fmm\""),
            std::string::npos);
}

TEST(Scene, StiffnessIsEitherSpringConstantOrOverlapTarget) {
  EXPECT_NE(error_of(std::string(kMinimal) + "[contacts]\neps_n = 0.5\n").find("missing stiffness"),
            std::string::npos);
  EXPECT_NE(error_of(std::string(kMinimal) + "[contacts]\nk_n = 1e11\nmax_overlap = 0.2\n").find("not both"),
            std::string::npos);
  EXPECT_NE(error_of(std::string(kMinimal) + "[contacts]\nmax_overlap = 0.2\n").find("needs reference_speed_m_s"),
            std::string::npos);
  const Scene s = parse_scene_text(
      std::string(kMinimal) + "[contacts]\nmax_overlap = 0.2\nreference_speed_m_s = 3.0\nslip_rule = \"coulomb\"\n",
      "x.toml");
  EXPECT_EQ(s.contacts->max_overlap.value(), 0.2);
  EXPECT_EQ(s.contacts->slip_rule, SlipRule::coulomb);
}

TEST(Scene, MissingRunOrParticlesAndBadTomlAreErrors) {
  EXPECT_NE(error_of("[cloud]\n").find("missing section [run]"), std::string::npos);
  EXPECT_NE(error_of("[run]\nt_end_s = 1.0\ndt_s = 1.0\n").find("no particles"), std::string::npos);
  EXPECT_NE(error_of("[run\nt_end_s = 1").find("s.toml: not valid TOML"), std::string::npos);
  // A bad byte inside a string: toml11 3.7 reads past its buffer reporting it (fuzz_scene),
  // so the parser refuses non-UTF-8 text first.
  EXPECT_EQ(error_of("[run]\nt_end_s = 1.0\nx = 'ab\xff'\n"),
            "s.toml: line 3, column 8: not valid UTF-8 (a TOML file must be UTF-8 text)");
  EXPECT_EQ(error_of("[run]\nt_end_s = 1.0\ndt_s = 1.0\n[cloud]\n").find("(no error)"), 0u);
}

TEST(Scene, EmbeddedDefaultSceneParses) {
  const Scene s = parse_scene_text(default_scene_text(), "default");
  EXPECT_TRUE(s.cloud && s.gravity && s.contacts);
  EXPECT_FALSE(s.run.dt_s.has_value());
}
