// Hull measures against analytic volumes of inflated points, segments, squares and cubes.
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
constexpr double rho_p = 1000.0;

// Exact (Steiner) path: only round-off in CGAL's sums and the degenerate-direction projection.
constexpr double kExactRel = 1e-10;

double ball(double r) { return 4.0 / 3.0 * pi * r * r * r; }

Aggregate cube_packing(int n, double r) {
  Aggregate g;
  const double m = rho_p * ball(r);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j)
      for (int k = 0; k < n; ++k) g.add(Vec3(2 * r * i, 2 * r * j, 2 * r * k), m, r);
  return g;
}

TEST(HullMeasures, SingleSphere) {
  const double r = 0.37;
  const std::vector<Vec3> x = {Vec3(1, 2, 3)};
  const std::vector<double> m = {rho_p * ball(r)}, rs = {r};
  const HullMeasures h = hull_measures(x, m, rs, rho_p);
  EXPECT_TRUE(h.exact);
  EXPECT_NEAR(h.volume_m3, ball(r), kExactRel * ball(r));
  EXPECT_NEAR(h.packing_fraction, 1.0, kExactRel);
  EXPECT_NEAR(h.bulk_density_kg_m3, rho_p, kExactRel * rho_p);
}

TEST(HullMeasures, CollinearSpheresMakeACapsule) {
  const double r = 0.5;
  for (const int n : {2, 5}) {
    Aggregate g;
    const Vec3 u = Vec3(1, 1, 1).normalized();
    for (int i = 0; i < n; ++i) g.add(2 * r * i * u, rho_p * ball(r), r);
    const double length = 2 * r * (n - 1);
    const double v = pi * r * r * length + ball(r);  // cylinder + two half balls
    const HullMeasures h = hull_measures(g.position_m, g.mass_kg, g.radius_m, rho_p);
    EXPECT_NEAR(h.volume_m3, v, kExactRel * v) << n;
    EXPECT_NEAR(h.packing_fraction, n * ball(r) / v, kExactRel) << n;
  }
}

TEST(HullMeasures, PlanarLayerMakesARoundedSlab) {
  // Square of side L inflated by r: slab 2 r L^2, four half-cylinders (pi/2) 4 L r^2, ball.
  const double r = 0.2;
  const int n = 6;
  Aggregate g;
  const Eigen::Matrix3d R = Eigen::AngleAxisd(0.3, Vec3(0.2, 1.0, -0.4).normalized()).toRotationMatrix();
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) g.add(R * Vec3(2 * r * i, 2 * r * j, 0.0), rho_p * ball(r), r);
  const double L = 2 * r * (n - 1);
  const double v = 2 * r * L * L + 0.5 * pi * 4 * L * r * r + ball(r);
  const HullMeasures h = hull_measures(g.position_m, g.mass_kg, g.radius_m, rho_p);
  EXPECT_NEAR(h.volume_m3, v, kExactRel * v);
}

TEST(HullMeasures, DenseCubicPackingMakesARoundedCube) {
  // Cube of side L inflated by r: L^3 + 6 L^2 r + 3 pi L r^2 + (4/3) pi r^3.
  const double r = 0.1;
  for (const int n : {2, 4, 8}) {
    const Aggregate g = cube_packing(n, r);
    const double L = 2 * r * (n - 1);
    const double v = L * L * L + 6 * L * L * r + 3 * pi * L * r * r + ball(r);
    const HullMeasures h = hull_measures(g.position_m, g.mass_kg, g.radius_m, rho_p);
    EXPECT_NEAR(h.volume_m3, v, kExactRel * v) << n;
    EXPECT_NEAR(h.packing_fraction, n * n * n * ball(r) / v, kExactRel) << n;
    // The rounded hull is smaller than the lattice's cubic cells, so the fraction tends to
    // simple cubic packing's pi/6 from above as n grows.
    EXPECT_GT(h.packing_fraction, pi / 6.0);
  }
}

TEST(HullMeasures, VolumeIsRotationInvariant) {
  const Aggregate g = cube_packing(5, 0.1);
  const Eigen::Matrix3d R = Eigen::AngleAxisd(1.1, Vec3(0.3, -0.2, 0.9).normalized()).toRotationMatrix();
  std::vector<Vec3> moved;
  for (const Vec3& x : g.position_m) moved.push_back(R * x + Vec3(3, 4, 5));
  const double v0 = hull_measures(g.position_m, g.mass_kg, g.radius_m, rho_p).volume_m3;
  const double v1 = hull_measures(moved, g.mass_kg, g.radius_m, rho_p).volume_m3;
  EXPECT_NEAR(v1, v0, kExactRel * v0);
}

TEST(HullMeasures, SampledSurfacesForUnequalRadii) {
  // A small sphere inside a big one: the hull is the big sphere, which the calibrated
  // sampling reproduces up to round-off (the calibration is exactly this case).
  const double R = 1.0;
  const std::vector<Vec3> x = {Vec3::Zero(), Vec3(0.3, 0, 0)};
  const std::vector<double> m = {rho_p * ball(R), rho_p * ball(0.2)}, rs = {R, 0.2};
  const HullMeasures h = hull_measures(x, m, rs, rho_p);
  EXPECT_FALSE(h.exact);
  EXPECT_NEAR(h.volume_m3, ball(R), 1e-12 * ball(R));
}

TEST(HullMeasures, SampledAgreesWithExactForNearlyEqualRadii) {
  // Radii differing by 1e-9 take the sampled path; the exact answer is the rounded cube.
  Aggregate g = cube_packing(4, 0.1);
  g.radius_m[0] *= 1.0 + 1e-9;
  const double r = 0.1, L = 2 * r * 3;
  const double v = L * L * L + 6 * L * L * r + 3 * pi * L * r * r + ball(r);
  // Tolerance: the calibrated polytopes leave a residual far below the raw ~6/K = 2%
  // deficit at K = 256; 0.5% bounds it (measured in DERIVATION.md sec. 5).
  const HullMeasures h = hull_measures(g.position_m, g.mass_kg, g.radius_m, rho_p);
  EXPECT_FALSE(h.exact);
  EXPECT_NEAR(h.volume_m3, v, 0.005 * v);
  // Two spheres of different radii: hull = cap + cone frustum between the tangent circles
  // + cap. Tangent cone: sin(alpha) = (R1 - R2)/d; circle i at x = c_i + R_i sin(alpha),
  // radius R_i cos(alpha); cap heights R1 (1 + sin alpha), R2 (1 - sin alpha).
  const double R1 = 1.0, R2 = 0.5, d = 3.0;
  const std::vector<Vec3> x2 = {Vec3::Zero(), Vec3(d, 0, 0)};
  const std::vector<double> m2 = {1.0, 1.0}, r2 = {R1, R2};
  const double sa = (R1 - R2) / d, ca = std::sqrt(1.0 - sa * sa);
  const double h1 = R1 * (1.0 + sa), h2 = R2 * (1.0 - sa);
  const double cap1 = pi * h1 * h1 * (3.0 * R1 - h1) / 3.0, cap2 = pi * h2 * h2 * (3.0 * R2 - h2) / 3.0;
  const double rho1 = R1 * ca, rho2 = R2 * ca, len = (d + R2 * sa) - R1 * sa;
  const double v2 = cap1 + cap2 + pi * len * (rho1 * rho1 + rho1 * rho2 + rho2 * rho2) / 3.0;
  EXPECT_NEAR(hull_measures(x2, m2, r2, rho_p).volume_m3, v2, 0.005 * v2);
  EXPECT_NEAR(hull_measures(x2, m2, r2, rho_p, 4096).volume_m3, v2, 0.0005 * v2);
}

TEST(HullMeasures, MixedRadiiLieBetweenTheEqualRadiusBounds) {
  // H + B(r_min) is inside the hull of the spheres, which is inside H + B(r_max) (H: hull of
  // centres); both bounds are exact. Sampling tolerance 0.5% as above.
  const std::vector<Vec3> x = cairn::test::uniform_in_ellipsoid(3.0, 2.0, 1.5, 400, 99);
  std::vector<double> m(x.size(), 1.0), rs(x.size());
  for (std::size_t i = 0; i < x.size(); ++i) rs[i] = 0.2 + 0.1 * static_cast<double>(i % 7) / 6.0;
  const std::vector<double> lo(x.size(), 0.2), hi(x.size(), 0.3);
  const double v = hull_measures(x, m, rs, rho_p).volume_m3;
  const double v_lo = hull_measures(x, m, lo, rho_p).volume_m3;
  const double v_hi = hull_measures(x, m, hi, rho_p).volume_m3;
  EXPECT_GT(v, v_lo * (1.0 - 0.005));
  EXPECT_LT(v, v_hi * (1.0 + 0.005));
  EXPECT_GT(v_hi, v_lo * 1.02);  // the bounds differ by much more than the tolerance
}

TEST(HullMeasures, BadInputIsAnError) {
  const std::vector<Vec3> x = {Vec3::Zero(), Vec3::UnitX(), Vec3::UnitY()};
  const std::vector<double> m(3, 1.0), r0(3, 0.0), r(3, 0.1);
  EXPECT_THROW(hull_measures(x, m, r0, rho_p), cairn::Error);  // point particles in a plane
  EXPECT_THROW(hull_measures(x, m, r, 0.0), cairn::Error);
  EXPECT_THROW(hull_measures(std::vector<Vec3>{}, std::vector<double>{}, std::vector<double>{}, rho_p),
               cairn::Error);
  const std::vector<double> rneg = {0.1, -0.1, 0.1};
  EXPECT_THROW(hull_measures(x, m, rneg, rho_p), cairn::Error);
}

}  // namespace
