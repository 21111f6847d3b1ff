// Spin states of rigid and non-rigid aggregates against closed forms.
#include <cmath>
#include <numeric>
#include <random>

#include <gtest/gtest.h>

#include "analysis/spin.hpp"
#include "analysis/testing_clumps.hpp"
#include "core/units.hpp"

namespace cairn {
namespace {

// Sums of products of O(1) numbers and one 3x3 eigen-solve: ~1e-15 each.
constexpr double kRigid = 1e-12;

std::vector<std::uint32_t> all(const Particles& p) {
  std::vector<std::uint32_t> m(p.size());
  std::iota(m.begin(), m.end(), 0u);
  return m;
}

// Rigid motion: v_i = w x x_i (COM at the origin), particle spins w.
void spin_rigidly(Particles& p, const Vec3& w) {
  for (std::size_t i = 0; i < p.size(); ++i) {
    p.velocity_m_s[i] = w.cross(p.position_m[i]);
    p.spin_rad_s[i] = w;
  }
}

// Spheres of radius r on a cubic lattice of spacing 2r (touching) inside the ellipsoid
// with semi-axes (A, B, C) along (x, y, z): mirror-symmetric about the three planes.
Particles ellipsoidal_lattice(double A, double B, double C, double r) {
  Particles p;
  std::uint64_t id = 0;
  const int n = static_cast<int>(std::ceil(A / (2 * r))) + 1;
  for (int i = -n; i <= n; ++i)
    for (int j = -n; j <= n; ++j)
      for (int k = -n; k <= n; ++k) {
        const Vec3 x(2 * r * i, 2 * r * j, 2 * r * k);
        if (std::pow(x.x() / A, 2) + std::pow(x.y() / B, 2) + std::pow(x.z() / C, 2) <= 1.0)
          p.push_back(id++, testing::sphere_mass(r), r, x, Vec3::Zero());
      }
  return p;
}

// Diagonal inertia of a mirror-symmetric set by direct sums (independent of the library).
Vec3 diagonal_inertia(const Particles& p) {
  Vec3 I = Vec3::Zero();
  for (std::size_t i = 0; i < p.size(); ++i) {
    const Vec3& x = p.position_m[i];
    const double m = p.mass_kg[i], s = 0.4 * m * p.radius_m[i] * p.radius_m[i];
    I += Vec3(m * (x.y() * x.y() + x.z() * x.z()) + s, m * (x.x() * x.x() + x.z() * x.z()) + s,
              m * (x.x() * x.x() + x.y() * x.y()) + s);
  }
  return I;
}

TEST(Spin, RigidDumbbellAboutItsShortAxisIsPrincipalWithKnownPeriod) {
  const double r = 1000.0, m = testing::sphere_mass(r), w = 2.0 * units::pi / (7.0 * 3600.0);
  Particles p;
  p.push_back(1, m, r, Vec3(-r, 0, 0), Vec3::Zero());
  p.push_back(2, m, r, Vec3(r, 0, 0), Vec3::Zero());
  spin_rigidly(p, Vec3(0, 0, w));
  const RigidSpin s = rigid_spin(p, all(p));
  // I_perp = 2 (m r^2 + 2/5 m r^2), I_axis = 2 (2/5 m r^2).
  EXPECT_NEAR(s.principal_moments_kg_m2[0] / (0.8 * m * r * r), 1.0, kRigid);
  EXPECT_NEAR(s.principal_moments_kg_m2[2] / (2.8 * m * r * r), 1.0, kRigid);
  EXPECT_NEAR(s.angular_momentum_kg_m2_s.z() / (2.8 * m * r * r * w), 1.0, kRigid);
  EXPECT_NEAR(s.period_s / (7.0 * 3600.0), 1.0, kRigid);
  EXPECT_NEAR(s.non_rigidity, 0.0, kRigid);
  // Dumbbell is prolate (I2 = I3): spin about the short axis is PA -> coarse "SAM".
  EXPECT_EQ(s.state, SpinState::pa_short);
  EXPECT_STREQ(rotation_mode_name(s.state), "SAM");
  // Particle spins carry 2 (2/5 m r^2) w of the total.
  EXPECT_NEAR(s.particle_spin_angular_momentum_kg_m2_s.z() / (0.8 * m * r * r * w), 1.0, kRigid);
}

TEST(Spin, DumbbellTiltedSpinIsLamBecauseProlateHasNoSamRange) {
  const double r = 1.0, m = 1.0;
  Particles p;
  p.push_back(1, m, r, Vec3(-r, 0, 0), Vec3::Zero());
  p.push_back(2, m, r, Vec3(r, 0, 0), Vec3::Zero());
  spin_rigidly(p, Vec3(0.3, 0.0, 1.0));
  const RigidSpin s = rigid_spin(p, all(p));
  EXPECT_EQ(s.state, SpinState::lam);
  // I_d = sum I_k^2 w_k^2 / sum I_k w_k^2 with I = (0.8, 2.8, 2.8).
  const double expected = (0.64 * 0.09 + 7.84) / (0.8 * 0.09 + 2.8);
  EXPECT_NEAR(s.I_d_kg_m2 / expected, 1.0, kRigid);
}

class EllipsoidSpin : public ::testing::Test {
 protected:
  void SetUp() override {
    p = ellipsoidal_lattice(9.0, 6.0, 4.0, 1.0);
    I = diagonal_inertia(p);  // (I_x, I_y, I_z) = (I1, I2, I3) for A > B > C
    ASSERT_LT(I.x(), I.y());
    ASSERT_LT(I.y(), I.z());
  }
  RigidSpin spin_with(const Vec3& w) {
    spin_rigidly(p, w);
    return rigid_spin(p, all(p));
  }
  double expected_I_d(const Vec3& w) const {
    const Vec3 L = I.cwiseProduct(w);
    return L.squaredNorm() / L.dot(w);  // L^2/(2E), E = 1/2 w.I w
  }
  Particles p;
  Vec3 I;
};

TEST_F(EllipsoidSpin, PrincipalRotationAboutShortAxisHasKnownPeriod) {
  const double w = 2.0 * units::pi / 36000.0;
  const RigidSpin s = spin_with(Vec3(0, 0, w));
  EXPECT_NEAR(s.principal_moments_kg_m2[0] / I.x(), 1.0, kRigid);
  EXPECT_NEAR(s.principal_moments_kg_m2[1] / I.y(), 1.0, kRigid);
  EXPECT_NEAR(s.principal_moments_kg_m2[2] / I.z(), 1.0, kRigid);
  EXPECT_NEAR(s.period_s / 36000.0, 1.0, kRigid);
  EXPECT_NEAR(s.I_d_kg_m2 / I.z(), 1.0, kRigid);
  EXPECT_EQ(s.state, SpinState::pa_short);
}

TEST_F(EllipsoidSpin, PrincipalRotationAboutLongAxis) {
  const RigidSpin s = spin_with(Vec3(1e-4, 0, 0));
  EXPECT_EQ(s.state, SpinState::pa_long);
  EXPECT_STREQ(rotation_mode_name(s.state), "LAM");
  EXPECT_NEAR(s.period_s / (2.0 * units::pi / 1e-4), 1.0, kRigid);
}

TEST_F(EllipsoidSpin, TumblingSamAndLam) {
  // Mostly about z with some x: I2 < I_d < I3 -> SAM. Mostly about x with some z: LAM.
  for (auto [w, mode] : {std::pair{Vec3(0.4, 0.1, 1.0), SpinState::sam},
                         std::pair{Vec3(1.0, 0.1, 0.3), SpinState::lam}}) {
    const RigidSpin s = spin_with(1e-4 * w);
    const double Id = expected_I_d(w);
    EXPECT_NEAR(s.I_d_kg_m2 / Id, 1.0, kRigid);
    EXPECT_EQ(s.state, mode) << "I_d/I2 = " << Id / I.y();
    EXPECT_EQ(mode == SpinState::sam, Id > I.y());  // the scenario is what it claims
    // The rigid fit recovers the body's own angular velocity.
    EXPECT_LT((s.omega_rad_s - 1e-4 * w).norm(), kRigid * 1e-4 * w.norm());
    EXPECT_NEAR(s.non_rigidity, 0.0, kRigid);
  }
}

TEST_F(EllipsoidSpin, SeparatrixWhenIdEqualsI2) {
  // Pick w_x, w_z so that L^2 / (2E) = I2 exactly: I1 (I1 - I2) wx^2 + I3 (I3 - I2) wz^2 = 0.
  const double wz = 1.0, wx = std::sqrt(I.z() * (I.z() - I.y()) / (I.x() * (I.y() - I.x())));
  const RigidSpin s = spin_with(1e-4 * Vec3(wx, 0.0, wz));
  EXPECT_NEAR(s.I_d_kg_m2 / I.y(), 1.0, kRigid);
  EXPECT_EQ(s.state, SpinState::separatrix);
}

TEST_F(EllipsoidSpin, NonRigidityFromZeroAngularMomentumInternalMotion) {
  // Add a homologous expansion u = eps x: carries no L and no momentum, so the rigid fit
  // is unchanged and E_raw - E_rb = 1/2 eps^2 sum m |x|^2 exactly.
  const Vec3 w = 1e-4 * Vec3(0.4, 0.1, 1.0);
  const RigidSpin rigid = spin_with(w);
  const double eps = 5e-5;
  double sum_mx2 = 0.0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    p.velocity_m_s[i] += eps * p.position_m[i];
    sum_mx2 += p.mass_kg[i] * p.position_m[i].squaredNorm();
  }
  const RigidSpin s = rigid_spin(p, all(p));
  EXPECT_NEAR(s.I_d_kg_m2 / rigid.I_d_kg_m2, 1.0, kRigid);
  EXPECT_EQ(s.state, rigid.state);
  const double expected = 0.5 * eps * eps * sum_mx2 / rigid.rigid_energy_J;
  EXPECT_GT(expected, 0.1);  // the perturbation is not negligible
  EXPECT_NEAR(s.non_rigidity / expected, 1.0, 1e-9);
}

TEST(Spin, SphericalClumpIsIsotropicAndRestIsNonRotating) {
  Particles p;
  std::uint64_t id = 0;
  testing::add_clump(p, Vec3(5.0, -3.0, 2.0), Vec3(1.0, 2.0, 3.0), 1.0, id, Vec3(0.0, 0.0, 1e-3));
  const RigidSpin s = rigid_spin(p, all(p));
  EXPECT_EQ(s.state, SpinState::isotropic);
  EXPECT_NEAR(s.period_s / (2.0 * units::pi / 1e-3), 1.0, kRigid);
  EXPECT_LT((s.com_m - Vec3(5.0, -3.0, 2.0)).norm(), 1e-14);
  EXPECT_LT((s.velocity_m_s - Vec3(1.0, 2.0, 3.0)).norm(), 1e-14);
  EXPECT_NEAR(s.bounding_radius_m, 3.0, 1e-14);

  // A single sphere is isotropic too.
  const std::vector<std::uint32_t> one = {0};
  EXPECT_EQ(rigid_spin(p, one).state, SpinState::isotropic);

  // A dumbbell at rest: L = 0, infinite period.
  Particles q;
  q.push_back(1, 1.0, 1.0, Vec3(-1, 0, 0), Vec3(5, 5, 5));
  q.push_back(2, 1.0, 1.0, Vec3(1, 0, 0), Vec3(5, 5, 5));
  const RigidSpin r = rigid_spin(q, all(q));
  EXPECT_EQ(r.state, SpinState::non_rotating);
  EXPECT_STREQ(rotation_mode_name(r.state), "none");
  EXPECT_TRUE(std::isinf(r.period_s));
}

TEST(Spin, OblateSquareTiltedSpinIsSam) {
  // Four touching spheres in a square in the xy plane: I_x = I_y < I_z (oblate).
  Particles p;
  for (int k = 0; k < 4; ++k)
    p.push_back(k, 1.0, 1.0, Vec3(k % 2 ? 1.0 : -1.0, k / 2 ? 1.0 : -1.0, 0.0), Vec3::Zero());
  spin_rigidly(p, Vec3(0.5, 0.2, 1.0));
  EXPECT_EQ(rigid_spin(p, all(p)).state, SpinState::sam);
}

TEST(Spin, ClassifierTableAndClamping) {
  const SpinParams params;
  const Eigen::Vector3d I(1.0, 2.0, 3.0);
  EXPECT_EQ(classify_rotation(I, false, 3.0 + 1e-9, params), SpinState::pa_short);  // clamped
  EXPECT_EQ(classify_rotation(I, false, 1.0 - 1e-9, params), SpinState::pa_long);
  EXPECT_EQ(classify_rotation(I, false, 2.5, params), SpinState::sam);
  EXPECT_EQ(classify_rotation(I, false, 1.5, params), SpinState::lam);
  EXPECT_EQ(classify_rotation(I, false, 2.0 + 1e-5, params), SpinState::separatrix);
  EXPECT_EQ(classify_rotation(I, true, 2.5, params), SpinState::non_rotating);
  EXPECT_EQ(classify_rotation(Eigen::Vector3d(2.0, 2.0, 2.0), false, 2.0, params), SpinState::isotropic);
  EXPECT_EQ(classify_rotation(Eigen::Vector3d(1.0, 3.0, 3.0), false, 2.0, params), SpinState::lam);
  EXPECT_EQ(classify_rotation(Eigen::Vector3d(1.0, 1.0, 3.0), false, 2.0, params), SpinState::sam);
}

TEST(Spin, ResultIndependentOfMemberOrderUpToRoundOff) {
  Particles p = ellipsoidal_lattice(5.0, 4.0, 3.0, 1.0);
  spin_rigidly(p, Vec3(1e-3, 2e-4, 5e-4));
  std::vector<std::uint32_t> m = all(p);
  const RigidSpin a = rigid_spin(p, m);
  std::mt19937 rng(5);
  std::shuffle(m.begin(), m.end(), rng);
  const RigidSpin b = rigid_spin(p, m);
  EXPECT_NEAR(b.period_s / a.period_s, 1.0, kRigid);
  EXPECT_NEAR(b.I_d_kg_m2 / a.I_d_kg_m2, 1.0, kRigid);
  EXPECT_EQ(a.state, b.state);
}

}  // namespace
}  // namespace cairn
