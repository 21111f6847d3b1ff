// Shape classes of constructed aggregates, and the features behind them.
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <random>
#include <string>
#include <vector>

#include <Eigen/Geometry>
#include <gtest/gtest.h>

#include "core/error.hpp"
#include "packing.hpp"
#include "shapes/classify.hpp"

namespace {

using cairn::ShapeClass;
using cairn::ShapeClassifierParams;
using cairn::Vec3;
using cairn::test::Aggregate;
using cairn::test::cubic_packing;
using cairn::test::inside_ellipsoid;

constexpr double r = 0.05;  // particle radius; bodies are ~1 m across, so 10^3..10^4 spheres

struct Result {
  cairn::ShapeFeatures f;
  ShapeClass c;
};
Result classify(const Aggregate& g, const ShapeClassifierParams& p = {}) {
  const cairn::InertiaEllipsoid e = cairn::inertia_ellipsoid(g.position_m, g.mass_kg, g.radius_m);
  const Result res{cairn::shape_features(e, g.position_m, g.radius_m, p),
                   cairn::classify_shape(e, g.position_m, g.radius_m, p)};
  std::printf("  n=%zu beta=%.4f gamma=%.4f ridge=%.4f skew=%.4f class=%s\n", g.position_m.size(),
              res.f.beta, res.f.gamma, res.f.ridge, res.f.end_skewness, cairn::shape_class_name(res.c));
  return res;
}

// Egg: half-ellipsoid of length l_plus on x > 0 and l_minus on x < 0, round section radius w.
std::function<bool(const Vec3&)> inside_egg(double l_plus, double l_minus, double w) {
  return [=](const Vec3& x) {
    const double l = x.x() >= 0.0 ? l_plus : l_minus;
    return (x.x() / l) * (x.x() / l) + (x.y() * x.y() + x.z() * x.z()) / (w * w) <= 1.0;
  };
}

// Oblate spheroid (1, 1, c) with an equatorial ridge: union with a thin double cone of
// equatorial radius R and half-height h.
std::function<bool(const Vec3&)> inside_ridged(double c, double R, double h) {
  const auto spheroid = inside_ellipsoid(1.0, 1.0, c);
  return [=](const Vec3& x) {
    const double rho = std::hypot(x.x(), x.y());
    return spheroid(x) || rho / R + std::abs(x.z()) / h <= 1.0;
  };
}

TEST(ShapeClass, SphereOfPackedSpheresIsSpherical) {
  const Result res = classify(cubic_packing(inside_ellipsoid(1.0, 1.0, 1.0), r, 1.0));
  EXPECT_LT(res.f.gamma, 0.05);
  EXPECT_NEAR(res.f.end_skewness, 0.0, 1e-9);  // centred lattice: mirror-symmetric
  EXPECT_EQ(res.c, ShapeClass::spherical);
}

TEST(ShapeClass, PackedProlateEllipsoidIsProlate) {
  const Result res = classify(cubic_packing(inside_ellipsoid(1.0, 0.5, 0.45), r, 1.0));
  // c = 0.45 is only 4.5 lattice spacings: granularity shifts c/a by a few percent.
  EXPECT_NEAR(res.f.beta, 0.5, 0.04);
  EXPECT_NEAR(res.f.gamma, 0.55, 0.04);
  EXPECT_EQ(res.c, ShapeClass::prolate);
}

TEST(ShapeClass, PackedOblateSpheroidIsOblateWithoutARidge) {
  const Result res = classify(cubic_packing(inside_ellipsoid(1.0, 1.0, 0.7), r, 1.0));
  EXPECT_NEAR(res.f.gamma, 0.3, 0.02);
  EXPECT_LT(std::abs(res.f.ridge), 0.05);  // an ellipsoid's envelope is flat in normalised latitude
  EXPECT_EQ(res.c, ShapeClass::oblate);
}

TEST(ShapeClass, FlattenedBody) {
  const Result res = classify(cubic_packing(inside_ellipsoid(1.0, 0.9, 0.5), r, 1.0));
  EXPECT_EQ(res.c, ShapeClass::flattened);
}

TEST(ShapeClass, OblateBodyWithEquatorialRidgeIsTopShaped) {
  const Aggregate g = cubic_packing(inside_ridged(0.7, 1.3, 0.35), r, 1.4);
  const Result res = classify(g);
  EXPECT_GE(res.f.gamma, 0.2);
  EXPECT_LT(res.f.gamma, 0.4);
  EXPECT_GT(res.f.ridge, 0.15);
  EXPECT_EQ(res.c, ShapeClass::top_shaped);
  // The threshold is a real parameter: raise it above the feature and the body is oblate.
  ShapeClassifierParams strict;
  strict.ridge_min = res.f.ridge + 0.01;
  EXPECT_EQ(classify(g, strict).c, ShapeClass::oblate);
}

TEST(ShapeClass, EggIsEggShapedWithTheExpectedSkewness) {
  // Two half-ellipsoids of lengths 2 and 1: the volume along x has moments
  // int_0^l x^k (1 - x^2/l^2) dx = l^(k+1) (1/(k+1) - 1/(k+3)) on each side, giving a
  // skewness of 0.1782 (DERIVATION.md sec. 6). Lattice granularity: tolerance 0.02.
  const double lp = 2.0, lm = 1.0;
  double mom[4];
  for (int k = 0; k < 4; ++k) {
    const double c = 1.0 / (k + 1) - 1.0 / (k + 3);
    mom[k] = (std::pow(lp, k + 1) + (k % 2 == 0 ? 1 : -1) * std::pow(lm, k + 1)) * c;
  }
  const double mu = mom[1] / mom[0], ex2 = mom[2] / mom[0], ex3 = mom[3] / mom[0];
  const double var = ex2 - mu * mu, mu3 = ex3 - 3 * mu * ex2 + 2 * mu * mu * mu;
  const double skew = mu3 / std::pow(var, 1.5);
  ASSERT_NEAR(skew, 0.1782, 1e-3);

  const Result res = classify(cubic_packing(inside_egg(lp, lm, 0.9), r, 2.0));
  EXPECT_NEAR(std::abs(res.f.end_skewness), skew, 0.02);
  EXPECT_EQ(res.c, ShapeClass::egg_shaped);
  // The symmetric body of the same size is not an egg.
  const Result sym = classify(cubic_packing(inside_egg(1.5, 1.5, 0.9), r, 2.0));
  EXPECT_LT(std::abs(sym.f.end_skewness), 1e-9);
  EXPECT_NE(sym.c, ShapeClass::egg_shaped);
}

TEST(ShapeClass, ClassDoesNotDependOnOrientation) {
  const Aggregate g = cubic_packing(inside_egg(2.0, 1.0, 0.9), r, 2.0);
  const Eigen::Matrix3d R = Eigen::AngleAxisd(2.0, Vec3(0.4, 0.1, -1.0).normalized()).toRotationMatrix();
  Aggregate moved = g;
  for (Vec3& x : moved.position_m) x = R * x + Vec3(-5, 6, 7);
  const Result a = classify(g), b = classify(moved);
  EXPECT_EQ(a.c, b.c);
  EXPECT_NEAR(std::abs(a.f.end_skewness), std::abs(b.f.end_skewness), 1e-9);
}

TEST(ShapeClass, JitteredCoarsePackingsKeepTheirClass) {
  // A few hundred spheres (r = 0.1), each moved by up to 0.3 r at random: the classes above
  // must not hinge on the lattice's exact symmetry. (Measured over 50 seeds: |skewness| <=
  // 0.03 for the symmetric bodies, about 0.18 for the egg; DERIVATION.md sec. 6.)
  const double rr = 0.1;
  const std::vector<std::pair<std::function<bool(const Vec3&)>, ShapeClass>> cases = {
      {inside_ellipsoid(1.0, 1.0, 1.0), ShapeClass::spherical},
      {inside_ellipsoid(1.0, 1.0, 0.7), ShapeClass::oblate},
      {inside_ellipsoid(1.0, 0.5, 0.45), ShapeClass::prolate},
      {inside_egg(2.0, 1.0, 0.9), ShapeClass::egg_shaped}};
  for (std::size_t k = 0; k < cases.size(); ++k) {
    for (std::uint64_t seed = 1; seed <= 3; ++seed) {
      Aggregate g = cubic_packing(cases[k].first, rr, 2.0);
      std::mt19937_64 rng(seed);
      const auto u = [&rng] { return 2.0 * (static_cast<double>(rng() >> 11) * 0x1.0p-53) - 1.0; };
      for (Vec3& x : g.position_m) x += 0.3 * rr * Vec3(u(), u(), u());
      EXPECT_EQ(classify(g).c, cases[k].second) << "case " << k << " seed " << seed;
    }
  }
}

TEST(ShapeClass, FeaturesFromFigure14Ranges) {
  // Pure beta/gamma decisions with neutral features.
  cairn::ShapeFeatures f;
  f.beta = 0.05;
  f.gamma = 0.1;
  EXPECT_EQ(cairn::classify_features(f), ShapeClass::spherical);
  f.gamma = 0.3;
  EXPECT_EQ(cairn::classify_features(f), ShapeClass::oblate);
  f.gamma = 0.5;
  EXPECT_EQ(cairn::classify_features(f), ShapeClass::flattened);
  f.beta = 0.5;
  f.gamma = 0.6;
  EXPECT_EQ(cairn::classify_features(f), ShapeClass::prolate);
}

TEST(ShapeClass, NamesAndBadParams) {
  EXPECT_EQ(std::string(cairn::shape_class_name(ShapeClass::top_shaped)), "top-shaped");
  EXPECT_EQ(std::string(cairn::shape_class_name(ShapeClass::egg_shaped)), "egg-shaped");
  EXPECT_EQ(std::string(cairn::shape_class_name(ShapeClass::spherical)), "spherical");
  ShapeClassifierParams bad;
  bad.ridge_mid_lat_hi_deg = 20.0;
  EXPECT_THROW(cairn::classify_features(cairn::ShapeFeatures{}, bad), cairn::Error);
}

TEST(ShapeClass, TinyAggregatesAreFinite) {
  // One sphere, two touching spheres: features finite, a class is returned.
  Aggregate one;
  one.add(Vec3::Zero(), 1.0, r);
  const Result a = classify(one);
  EXPECT_EQ(a.c, ShapeClass::spherical);
  Aggregate two = one;
  two.add(Vec3(2 * r, 0, 0), 1.0, r);
  const Result b = classify(two);
  EXPECT_TRUE(std::isfinite(b.f.ridge) && std::isfinite(b.f.end_skewness));
  EXPECT_EQ(b.c, ShapeClass::prolate);
}

}  // namespace

TEST(ShapeClass, PaperOrderProlateBoxBeforeEggAndEachBoundary) {
  // Each rule of classify.hpp at its boundary (inclusive lower bounds), with the
  // thresholds taken from the defaults so a changed default moves the test with it.
  const ShapeClassifierParams p;
  auto cls = [&](double beta, double gamma, double skew, double ridge = 0.0) {
    cairn::ShapeFeatures f;
    f.beta = beta;
    f.gamma = gamma;
    f.end_skewness = skew;
    f.ridge = ridge;
    return cairn::classify_features(f, p);
  };
  const double egg = p.egg_skewness_min, below = -1e-12;
  // Spherical below gamma 0.2, whatever the skewness.
  EXPECT_EQ(cls(0.1, p.oblate_gamma_min + below, egg), ShapeClass::spherical);
  // The paper's prolate box (beta >= 0.4, gamma >= 0.5) wins over a skewed body: the
  // demo's egg-shaped bodies at beta 0.45-0.62, gamma 0.56-0.70 are prolate.
  EXPECT_EQ(cls(p.prolate_beta_min, p.prolate_gamma_min, egg), ShapeClass::prolate);
  EXPECT_EQ(cls(0.59, 0.70, 0.3), ShapeClass::prolate);
  // Just outside the box, the skewed body is egg-shaped (egg range beta 0.1-0.5, gamma 0.3-0.6).
  EXPECT_EQ(cls(p.prolate_beta_min, p.prolate_gamma_min + below, egg), ShapeClass::egg_shaped);
  EXPECT_EQ(cls(p.prolate_beta_min + below, p.prolate_gamma_min, egg), ShapeClass::egg_shaped);
  EXPECT_EQ(cls(p.egg_beta_min, p.egg_gamma_min, egg), ShapeClass::egg_shaped);
  EXPECT_EQ(cls(p.egg_beta_min, p.egg_gamma_min, -egg), ShapeClass::egg_shaped);  // sign arbitrary
  // Below the egg range's lower bounds or the skewness threshold: not an egg.
  EXPECT_EQ(cls(p.egg_beta_min + below, 0.35, egg), ShapeClass::oblate);
  EXPECT_EQ(cls(0.2, p.egg_gamma_min + below, egg), ShapeClass::oblate);
  EXPECT_EQ(cls(0.2, 0.35, egg + below), ShapeClass::oblate);
  // Elongated with symmetric ends outside the box: prolate, before flattened.
  EXPECT_EQ(cls(p.prolate_beta_min, 0.45, 0.0), ShapeClass::prolate);
  EXPECT_EQ(cls(p.prolate_beta_min + below, 0.45, 0.0), ShapeClass::flattened);
  // Flattened from gamma 0.4, before the ridge test; top-shaped needs the ridge.
  EXPECT_EQ(cls(0.1, p.flattened_gamma_min, 0.0, 1.0), ShapeClass::flattened);
  EXPECT_EQ(cls(0.1, p.flattened_gamma_min + below, 0.0, p.ridge_min), ShapeClass::top_shaped);
  EXPECT_EQ(cls(0.1, 0.3, 0.0, p.ridge_min + below), ShapeClass::oblate);
}
