// The paper's collapsing cloud (integrator/initial_conditions.hpp).
#include <cmath>
#include <string>

#include <Eigen/Geometry>
#include <gtest/gtest.h>

#include "core/error.hpp"
#include "core/particles.hpp"
#include "core/units.hpp"
#include "integrator/contacts.hpp"
#include "integrator/initial_conditions.hpp"

namespace cairn {
namespace {

constexpr double G = units::G_SI;

TEST(InitialConditions, HillRadiusAndCircularFrequencyOfThePaperCloud) {
  const double M = 4.19e18, a = 1.0 * units::AU_m;
  // From the formulas with the constants of core/units.hpp ...
  const double r_hill = a * std::cbrt(M / (3.0 * 1.98847e30));
  const double omega_circ = std::sqrt(6.67430e-11 * M / std::pow(0.6 * r_hill, 3));
  EXPECT_DOUBLE_EQ(hill_radius_m(M, a), r_hill);
  EXPECT_DOUBLE_EQ(circular_frequency_rad_s(G, M, 0.6 * r_hill), omega_circ);
  // ... and against numbers worked out independently (40-digit decimal arithmetic):
  // R_Hill = 1.32979079e7 m, Omega_circ = 7.42007025e-7 rad/s.
  constexpr double kHandRel = 1e-8;  // the hand values carry 9 significant digits
  EXPECT_NEAR(hill_radius_m(M, a) / 1.32979079e7, 1.0, kHandRel);
  EXPECT_NEAR(circular_frequency_rad_s(G, M, 0.6 * r_hill) / 7.42007025e-7, 1.0, kHandRel);
  // Cross-check independent of M: Omega_circ^2 = G M / (0.6 R_H)^3 = 3 Omega_orb^2 / 0.6^3.
  EXPECT_NEAR(circular_frequency_rad_s(G, M, 0.6 * r_hill) /
                  (orbital_frequency_rad_s(G, a) * std::sqrt(3.0 / 0.216)),
              1.0, 1e-14);
  // Against the IAU heliocentric GM_sun = 1.32712440018e20 m^3/s^2: G M_sun from the
  // core/units.hpp constants is 4.3e-5 larger, so the frequencies agree to half of that.
  constexpr double kGMsunRel = 3e-5;
  EXPECT_NEAR(orbital_frequency_rad_s(G, a) / std::sqrt(1.32712440018e20 / (a * a * a)), 1.0, kGMsunRel);
  // The paper's super-particles: M/N = 4.19e13 kg, r_p ~ 2.15 km (quoted to 3 digits).
  EXPECT_NEAR(sphere_radius_m(M / 1e5, 1000.0), 2150.0, 5.0);
}

TEST(InitialConditions, UniformDoublesAreInUnitIntervalAndUseTheTopBits) {
  std::mt19937_64 rng(42);
  std::mt19937_64 copy(42);
  for (int i = 0; i < 1000; ++i) {
    const double u = uniform_01(rng);
    ASSERT_GE(u, 0.0);
    ASSERT_LT(u, 1.0);
    EXPECT_EQ(u, static_cast<double>(copy() >> 11) / 9007199254740992.0);  // 2^53
  }
}

CloudParams small_cloud() {
  CloudParams c;
  c.n_particles = 2000;
  c.mass_kg = 4.19e18;
  c.particle_density_kg_m3 = 1000.0;
  c.a_sun_au = 1.0;
  c.radius_over_rhill = 0.6;
  c.f_rotation = 0.6;
  c.spacing_margin = 0.05;
  return c;
}

TEST(InitialConditions, CloudHasTheRequestedParticlesMassCentreAndRotation) {
  const CloudParams c = small_cloud();
  const CloudSetup s = make_cloud(c, 7, G);
  const Particles& p = s.particles;
  ASSERT_EQ(p.size(), c.n_particles);
  const double r_cloud = 0.6 * hill_radius_m(c.mass_kg, units::AU_m);
  const double m = c.mass_kg / 2000.0;
  const double r = std::cbrt(3.0 * m / (4.0 * units::pi * 1000.0));
  EXPECT_NEAR(total_mass_kg(p) / c.mass_kg, 1.0, 1e-13);
  EXPECT_DOUBLE_EQ(s.info.radius_m, r_cloud);
  EXPECT_DOUBLE_EQ(s.info.a_sun_m, units::AU_m);
  EXPECT_EQ(s.info.f_rotation, 0.6);
  const double omega = 0.6 * std::sqrt(G * c.mass_kg / std::pow(r_cloud, 3));
  EXPECT_DOUBLE_EQ(s.rotation_rad_s, omega);

  // Centre of mass at the origin, no net momentum: round-off of N terms of size R or v.
  constexpr double kRoundOff = 1e-12;
  EXPECT_LT(centre_of_mass_m(p).norm(), kRoundOff * r_cloud);
  EXPECT_LT(centre_of_mass_velocity_m_s(p).norm(), kRoundOff * omega * r_cloud);

  double max_radius_ratio = 0.0;
  Vec3 l = Vec3::Zero();
  for (std::size_t i = 0; i < p.size(); ++i) {
    EXPECT_EQ(p.id[i], i);
    EXPECT_EQ(p.mass_kg[i], m);
    EXPECT_NEAR(p.radius_m[i] / r, 1.0, 1e-14);
    EXPECT_EQ(p.spin_rad_s[i], Vec3::Zero());
    // Solid-body rotation about +z: v = Omega z x r for every particle.
    const Vec3 expected = Vec3(0, 0, omega).cross(p.position_m[i]);
    EXPECT_LT((p.velocity_m_s[i] - expected).norm(), kRoundOff * omega * r_cloud) << i;
    max_radius_ratio = std::max(max_radius_ratio, p.position_m[i].norm() / r_cloud);
    l += p.mass_kg[i] * p.position_m[i].cross(p.velocity_m_s[i]);
  }
  // Centres inside the cloud up to the shift that moved the sample's centre of mass to
  // the origin (~ R sqrt(3/5) / sqrt(N) = 0.017 R per axis; 0.05 is three sigma in norm),
  // and filling it: the largest of 2000 uniform radii is within 1% of R with probability
  // 1 - 0.97^2000.
  constexpr double kComShift = 0.05;
  EXPECT_LE(max_radius_ratio, 1.0 + kComShift);
  EXPECT_GT(max_radius_ratio, 0.99);
  // The recorded direction is that of the total angular momentum (here all orbital:
  // zero spins, centre of mass at rest at the origin). For a finite sample it tilts off
  // +z by the products of inertia, ~ 1/sqrt(N).
  EXPECT_LT((s.info.angular_momentum_direction - l.normalized()).norm(), 1e-12);
  EXPECT_GT(s.info.angular_momentum_direction.z(), 0.999);
  // Uniform sphere: L = 2/5 M R^2 Omega; a 2000-point sample matches to a few percent.
  constexpr double kSampleRel = 0.05;
  EXPECT_NEAR(l.z() / (0.4 * c.mass_kg * r_cloud * r_cloud * omega), 1.0, kSampleRel);
}

TEST(InitialConditions, NoTwoParticlesCloserThanTheSpacingMargin) {
  CloudParams c = small_cloud();
  // Dense enough that the rejection matters: an exclusion filling fraction near 0.1.
  c.radius_over_rhill = 0.0265;
  const CloudSetup s = make_cloud(c, 3, G);
  const Particles& p = s.particles;
  ASSERT_EQ(p.size(), c.n_particles);
  double min_ratio = 1e300;
  for (std::size_t i = 0; i < p.size(); ++i)  // O(N^2) oracle
    for (std::size_t j = i + 1; j < p.size(); ++j)
      min_ratio = std::min(min_ratio, (p.position_m[i] - p.position_m[j]).norm() /
                                          (p.radius_m[i] + p.radius_m[j]));
  EXPECT_GE(min_ratio, 1.0 + c.spacing_margin * (1 - 1e-12));
  EXPECT_LT(min_ratio, 1.2);  // it was dense enough to reject some candidates
  EXPECT_NO_THROW(check_no_overlaps(p, "cloud"));  // the contact search agrees
}

TEST(InitialConditions, SameSeedSameCloudOtherSeedOtherCloud) {
  const CloudParams c = small_cloud();
  const CloudSetup a = make_cloud(c, 11, G), b = make_cloud(c, 11, G), d = make_cloud(c, 12, G);
  EXPECT_EQ(a.particles.position_m, b.particles.position_m);
  EXPECT_EQ(a.particles.velocity_m_s, b.particles.velocity_m_s);
  EXPECT_NE(a.particles.position_m, d.particles.position_m);
}

TEST(InitialConditions, ImpossibleFillingFractionFailsNamingTheKeys) {
  CloudParams c = small_cloud();
  c.radius_over_rhill = 0.005;  // 2000 spheres of 17 km in a 66 km ball
  try {
    make_cloud(c, 1, G);
    FAIL() << "expected SceneError";
  } catch (const SceneError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("n_particles"), std::string::npos) << what;
    EXPECT_NE(what.find("radius_over_rhill"), std::string::npos) << what;
    EXPECT_NE(what.find("filling fraction"), std::string::npos) << what;
  }
}

}  // namespace
}  // namespace cairn
