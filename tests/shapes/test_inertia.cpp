// Inertia ellipsoid of aggregates: closed forms, sampled and packed ellipsoids,
// rotation invariance, degenerate inputs.
#include <cmath>
#include <vector>

#include <Eigen/Geometry>
#include <gtest/gtest.h>

#include "core/error.hpp"
#include "core/units.hpp"
#include "packing.hpp"
#include "shapes/shapes.hpp"

namespace {

using namespace cairn;
using test::Aggregate;
constexpr double pi = units::pi;

// Round-off in sums of O(1e5) terms, relative.
constexpr double kRoundoffRel = 1e-12;

void expect_orthonormal_right_handed(const Eigen::Matrix3d& axes) {
  EXPECT_LT((axes.transpose() * axes - Eigen::Matrix3d::Identity()).norm(), 1e-12);
  EXPECT_NEAR(axes.determinant(), 1.0, 1e-12);
}

TEST(InertiaEllipsoid, SingleSphereIsItself) {
  const std::vector<Vec3> x = {Vec3(1.0, -2.0, 3.0)};
  const std::vector<double> m = {5.0}, r = {0.7};
  const InertiaEllipsoid e = inertia_ellipsoid(x, m, r);
  EXPECT_DOUBLE_EQ(e.mass_kg, 5.0);
  EXPECT_LT((e.com_m - x[0]).norm(), 1e-15);
  EXPECT_NEAR(e.a_m, 0.7, 1e-15);
  EXPECT_NEAR(e.b_m, 0.7, 1e-15);
  EXPECT_NEAR(e.c_m, 0.7, 1e-15);
  EXPECT_NEAR(e.beta, 0.0, 1e-15);
  EXPECT_NEAR(e.gamma, 0.0, 1e-15);
  EXPECT_NEAR(e.principal_moments_kg_m2[0], 0.4 * 5.0 * 0.49, 1e-14);
  expect_orthonormal_right_handed(e.axes);
}

TEST(InertiaEllipsoid, TwoTouchingSpheresClosedForm) {
  // Spheres (m, r) at +-r on a tilted line: I_long = 2 (2/5) m r^2, I_perp = I_long + 2 m r^2,
  // so a^2 = 5/(4m) (2 I_perp - I_long) = 6 r^2 and b = c = r.
  const double r = 0.3, m = 2.0;
  const Vec3 u = Vec3(1.0, 2.0, -0.5).normalized();
  const std::vector<Vec3> x = {Vec3(10.0, 0, 0) + r * u, Vec3(10.0, 0, 0) - r * u};
  const std::vector<double> ms = {m, m}, rs = {r, r};
  const InertiaEllipsoid e = inertia_ellipsoid(x, ms, rs);
  EXPECT_NEAR(e.a_m, std::sqrt(6.0) * r, 1e-14);
  EXPECT_NEAR(e.b_m, r, 1e-14);
  EXPECT_NEAR(e.c_m, r, 1e-14);
  EXPECT_NEAR(std::abs(e.axes.col(0).dot(u)), 1.0, 1e-14);
  EXPECT_NEAR(e.beta, 1.0 - 1.0 / std::sqrt(6.0), 1e-14);
  EXPECT_NEAR(e.gamma, e.beta, 1e-14);
  expect_orthonormal_right_handed(e.axes);
  // Stress for this prolate shape is finite and needs friction (b = c < a).
  const cairn::EllipsoidStress s = cairn::ellipsoid_stress(e.beta, e.gamma, 0.0);
  ASSERT_TRUE(s.phi_min_deg.has_value());
  EXPECT_GT(*s.phi_min_deg, 0.0);
}

TEST(InertiaEllipsoid, UniformSamplesRecoverTheEllipsoid) {
  // N = 200000 points: a^2 = 5 <x^2> with x = a u, <u^2> = 1/5, var(u^2) = 4/175, so the
  // relative sampling error of a is (1/2) 5 sqrt(4/(175 N)) = 0.085% (1 sigma); 1% is ~12 sigma.
  const double a = 3.0, b = 2.0, c = 1.0;
  const std::vector<Vec3> x = cairn::test::uniform_in_ellipsoid(a, b, c, 200000, 12345);
  const std::vector<double> m(x.size(), 1.0), r(x.size(), 0.0);
  const InertiaEllipsoid e = inertia_ellipsoid(x, m, r);
  EXPECT_NEAR(e.a_m / a, 1.0, 0.01);
  EXPECT_NEAR(e.b_m / b, 1.0, 0.01);
  EXPECT_NEAR(e.c_m / c, 1.0, 0.01);
  EXPECT_GT(std::abs(e.axes.col(0).x()), 0.999);
  EXPECT_GT(std::abs(e.axes.col(2).z()), 0.999);
}

TEST(InertiaEllipsoid, PackedSpheresRecoverTheEllipsoid) {
  // ~36000 touching spheres (r = 0.05) on a cubic lattice filling (3, 2, 1.5). The
  // lattice misses the cell variance d^2/12 and adds r^2/5 per sphere: a relative shift in
  // a^2 of 5 (r^2/5 - d^2/12)/a^2 < 0.1%; boundary granularity is of order (d/c)^2 ~ 0.5%.
  const double a = 3.0, b = 2.0, c = 1.5, r = 0.05;
  const Aggregate g = cairn::test::cubic_packing(cairn::test::inside_ellipsoid(a, b, c), r, a);
  ASSERT_GT(g.position_m.size(), 30000u);
  const InertiaEllipsoid e = inertia_ellipsoid(g.position_m, g.mass_kg, g.radius_m);
  EXPECT_NEAR(e.a_m / a, 1.0, 0.01);
  EXPECT_NEAR(e.b_m / b, 1.0, 0.01);
  EXPECT_NEAR(e.c_m / c, 1.0, 0.01);
  // Rescaled to the packing's own mean density the size is unchanged; to any density the
  // volume times density is the mass and the ratios are kept.
  const double rho_bulk = e.mass_kg / (4.0 / 3.0 * pi * a * b * c);
  const cairn::Semiaxes s = cairn::rescale_to_density(e, rho_bulk);
  EXPECT_NEAR(s.a_m / a, 1.0, 0.01);
  const cairn::Semiaxes s660 = cairn::rescale_to_density(e);
  EXPECT_NEAR(4.0 / 3.0 * pi * s660.a_m * s660.b_m * s660.c_m * 660.0, e.mass_kg, kRoundoffRel * e.mass_kg);
  EXPECT_NEAR(s660.b_m / s660.a_m, e.b_m / e.a_m, 1e-14);
  EXPECT_NEAR(s660.c_m / s660.a_m, e.c_m / e.a_m, 1e-14);
}

TEST(InertiaEllipsoid, RotationChangesOnlyTheAxes) {
  const Aggregate g = cairn::test::cubic_packing(cairn::test::inside_ellipsoid(1.0, 0.7, 0.4), 0.05, 1.0);
  const Eigen::Matrix3d R = Eigen::AngleAxisd(0.7, Vec3(1.0, -2.0, 0.5).normalized()).toRotationMatrix();
  const Vec3 shift(100.0, -50.0, 7.0);
  std::vector<Vec3> moved;
  for (const Vec3& x : g.position_m) moved.push_back(R * x + shift);
  const InertiaEllipsoid e0 = inertia_ellipsoid(g.position_m, g.mass_kg, g.radius_m);
  const InertiaEllipsoid e1 = inertia_ellipsoid(moved, g.mass_kg, g.radius_m);
  EXPECT_NEAR(e1.a_m, e0.a_m, 1e-10 * e0.a_m);
  EXPECT_NEAR(e1.b_m, e0.b_m, 1e-10 * e0.a_m);
  EXPECT_NEAR(e1.c_m, e0.c_m, 1e-10 * e0.a_m);
  EXPECT_NEAR(e1.beta, e0.beta, 1e-10);
  EXPECT_NEAR(e1.gamma, e0.gamma, 1e-10);
  EXPECT_LT((e1.com_m - (R * e0.com_m + shift)).norm(), 1e-9);
  for (int k = 0; k < 3; ++k) {
    EXPECT_NEAR(std::abs(e1.axes.col(k).dot(R * e0.axes.col(k))), 1.0, 1e-9) << "axis " << k;
  }
  expect_orthonormal_right_handed(e1.axes);
  // World-frame tensor rotates as R I R^T.
  EXPECT_LT((e1.inertia_world_kg_m2 - R * e0.inertia_world_kg_m2 * R.transpose()).norm(),
            1e-9 * e0.inertia_world_kg_m2.norm());
}

TEST(InertiaEllipsoid, CollinearParticlesAreFinite) {
  std::vector<Vec3> x;
  for (int i = 0; i < 7; ++i) x.emplace_back(0.1 * i, 0.2 * i, -0.3 * i);
  const std::vector<double> m(7, 1.0), r0(7, 0.0), r1(7, 0.05);
  // Point masses on a line: a line segment, c = b = 0, gamma = 1 (rejected by the stress code).
  const InertiaEllipsoid e0 = inertia_ellipsoid(x, m, r0);
  EXPECT_TRUE(std::isfinite(e0.a_m) && std::isfinite(e0.b_m) && std::isfinite(e0.c_m));
  EXPECT_GT(e0.a_m, 0.0);
  EXPECT_NEAR(e0.b_m, 0.0, 1e-7 * e0.a_m);
  EXPECT_NEAR(e0.gamma, 1.0, 1e-7);
  EXPECT_THROW(cairn::rescale_to_density(e0), cairn::Error);
  // With radii: b = c = r exactly (each sphere adds (2/5) m r^2 about every axis).
  const InertiaEllipsoid e1 = inertia_ellipsoid(x, m, r1);
  EXPECT_NEAR(e1.b_m, 0.05, 1e-12);
  EXPECT_NEAR(e1.c_m, 0.05, 1e-12);
  EXPECT_TRUE(std::isfinite(e1.beta) && std::isfinite(e1.gamma));
  EXPECT_LT(e1.gamma, 1.0);
}

TEST(InertiaEllipsoid, BadInputIsAnError) {
  const std::vector<Vec3> none;
  const std::vector<double> empty;
  EXPECT_THROW(inertia_ellipsoid(none, empty, empty), cairn::Error);
  const std::vector<Vec3> x = {Vec3::Zero(), Vec3::UnitX()};
  const std::vector<double> m1 = {1.0}, m2 = {1.0, -1.0}, r = {0.1, 0.1};
  EXPECT_THROW(inertia_ellipsoid(x, m1, r), cairn::Error);
  try {
    inertia_ellipsoid(x, m2, r);
    ADD_FAILURE();
  } catch (const cairn::Error& e) {
    EXPECT_NE(std::string(e.what()).find("particle 1"), std::string::npos);
  }
  const std::vector<Vec3> xn = {Vec3::Zero(), Vec3(std::nan(""), 0, 0)};
  EXPECT_THROW(inertia_ellipsoid(xn, std::vector<double>{1.0, 1.0}, r), cairn::Error);
}

}  // namespace
