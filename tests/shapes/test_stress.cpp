// Oracle and closed-form tests of ellipsoid_stress: Carlson R_D against direct GSL
// quadrature, the fluid (Maclaurin, Jacobi) sequences computed here from their own
// defining conditions, Mohr-Coulomb limits, and extreme inputs.
#include <algorithm>
#include <cmath>
#include <functional>
#include <optional>
#include <string>
#include <tuple>
#include <vector>

#include <gsl/gsl_errno.h>
#include <gsl/gsl_integration.h>
#include <gsl/gsl_roots.h>
#include <gtest/gtest.h>

#include "core/error.hpp"
#include "core/units.hpp"
#include "shapes/shapes.hpp"

namespace {

using cairn::EllipsoidStress;
using cairn::ellipsoid_stress;
constexpr double pi = cairn::units::pi;

// ---- Independent oracle: the defining integrals by adaptive quadrature -------------
// With a = 1, b = q, c = p: A_i = q p int_0^inf ds / ((s + a_i^2) Delta(s)),
// Delta = sqrt((s+1)(s+q^2)(s+p^2)) (Chandrasekhar 1969, Ellipsoidal Figures of Equilibrium, ch. 3).
struct Shape {
  double q, p, ai2;
};

double integrand(double s, void* params) {
  const auto* sh = static_cast<const Shape*>(params);
  const double delta = std::sqrt((s + 1.0) * (s + sh->q * sh->q) * (s + sh->p * sh->p));
  return sh->q * sh->p / ((s + sh->ai2) * delta);
}

// A_i by gsl_integration_qagiu over [0, inf), tightly converged.
double A_quadrature(double q, double p, double ai2) {
  gsl_set_error_handler_off();
  Shape sh{q, p, ai2};
  gsl_function f{&integrand, &sh};
  gsl_integration_workspace* ws = gsl_integration_workspace_alloc(2000);
  double result = 0.0, abserr = 0.0;
  const int status = gsl_integration_qagiu(&f, 0.0, 0.0, 1e-13, 2000, ws, &result, &abserr);
  gsl_integration_workspace_free(ws);
  EXPECT_EQ(status, GSL_SUCCESS) << "qagiu failed for q=" << q << " p=" << p << " ai2=" << ai2;
  return result;
}

struct Coefficients {
  double A_a, A_b, A_c;
};
Coefficients A_all(double q, double p) {
  return {A_quadrature(q, p, 1.0), A_quadrature(q, p, q * q), A_quadrature(q, p, p * p)};
}

// Brent root of f on [lo, hi] to |dx| <= 1e-15 (sign change required).
double brent_root(const std::function<double(double)>& fun, double lo, double hi) {
  gsl_set_error_handler_off();
  gsl_function f{[](double x, void* p) { return (*static_cast<const std::function<double(double)>*>(p))(x); },
                 const_cast<std::function<double(double)>*>(&fun)};
  gsl_root_fsolver* s = gsl_root_fsolver_alloc(gsl_root_fsolver_brent);
  EXPECT_EQ(gsl_root_fsolver_set(s, &f, lo, hi), GSL_SUCCESS);
  double root = 0.5 * (lo + hi);
  for (int it = 0; it < 200; ++it) {
    gsl_root_fsolver_iterate(s);
    root = gsl_root_fsolver_root(s);
    if (gsl_root_test_interval(gsl_root_fsolver_x_lower(s), gsl_root_fsolver_x_upper(s), 1e-15, 0.0) ==
        GSL_SUCCESS)
      break;
  }
  gsl_root_fsolver_free(s);
  return root;
}

// ---- Tolerances ---------------------------------------------------------------------
// Carlson vs quadrature: the requirement; both are near 1e-14 on their own.
constexpr double kCarlsonTol = 1e-10;
// Fluid equilibria: the requirement; measured phi <= 4e-12 deg on both sequences.
constexpr double kFluidPhiTolDeg = 1e-6;

TEST(EllipsoidStress, SphereHasUnitCoefficientsAndNeedsNoFriction) {
  const EllipsoidStress s = ellipsoid_stress(0.0, 0.0, 0.0);
  EXPECT_NEAR(s.E_a, 1.0, 1e-14);
  EXPECT_NEAR(s.E_b, 1.0, 1e-14);
  EXPECT_NEAR(s.E_c, 1.0, 1e-14);
  EXPECT_NEAR(s.sigma_a, -1.0, 1e-14);
  ASSERT_TRUE(s.phi_min_deg.has_value());
  EXPECT_NEAR(*s.phi_min_deg, 0.0, 1e-6);
}

TEST(EllipsoidStress, SpinningSphereClosedForm) {
  // sigma_a = sigma_b = -(1 - Omega^2), sigma_c = -1, so sin(phi) = Omega^2 / (2 - Omega^2).
  for (const double W : {0.2, 0.5, 0.8, 0.99}) {
    const EllipsoidStress s = ellipsoid_stress(0.0, 0.0, W);
    ASSERT_TRUE(s.phi_min_deg.has_value());
    EXPECT_NEAR(std::sin(*s.phi_min_deg * pi / 180.0), W * W / (2.0 - W * W), 1e-13) << W;
  }
}

TEST(EllipsoidStress, OblateSpheroidClosedForm) {
  // a = b, c/a = sqrt(1 - e^2): A_1 = sqrt(1-e^2) asin(e)/e^3 - (1-e^2)/e^2,
  // A_3 = 2/e^2 - 2 sqrt(1-e^2) asin(e)/e^3 (Chandrasekhar 1969 ch. 3).
  for (const double p : {0.95, 0.7, 0.4, 0.1, 0.01}) {
    const double e = std::sqrt(1.0 - p * p), k = std::sqrt(1.0 - e * e) * std::asin(e) / (e * e * e);
    const double A1 = k - (1.0 - e * e) / (e * e), A3 = 2.0 / (e * e) - 2.0 * k;
    const EllipsoidStress s = ellipsoid_stress(0.0, 1.0 - p, 0.0);
    EXPECT_NEAR(s.E_a, 1.5 * A1, kCarlsonTol) << p;
    EXPECT_NEAR(s.E_b, 1.5 * A1, kCarlsonTol) << p;
    EXPECT_NEAR(s.E_c, 1.5 * p * p * A3, kCarlsonTol) << p;
  }
}

TEST(EllipsoidStress, CarlsonFormMatchesQuadratureOnGrid) {
  // c/a from 1 down to 0.01; b/a from 1 down to c/a (the b = c prolate edge included).
  const std::vector<double> ps = {1.0, 0.9, 0.7, 0.5, 0.3, 0.2, 0.1, 0.05, 0.02, 0.01};
  int n_checked = 0;
  for (const double p : ps) {
    for (int k = 0; k <= 6; ++k) {
      const double gamma = 1.0 - p;
      const double beta = gamma * (1.0 - k / 6.0);  // k = 0: b = c; k = 6: b = a
      const EllipsoidStress s = ellipsoid_stress(beta, gamma, 0.0);
      const double qq = 1.0 - beta;
      const Coefficients A = A_all(qq, p);
      // Paper's normalisation: E_i = (3/2) (a_i/a)^2 A_i.
      EXPECT_NEAR(s.E_a, 1.5 * A.A_a, kCarlsonTol) << "q=" << qq << " p=" << p;
      EXPECT_NEAR(s.E_b, 1.5 * qq * qq * A.A_b, kCarlsonTol) << "q=" << qq << " p=" << p;
      EXPECT_NEAR(s.E_c, 1.5 * p * p * A.A_c, kCarlsonTol) << "q=" << qq << " p=" << p;
      // Independent identity A_a + A_b + A_c = 2 (Chandrasekhar 1969 ch. 3), in E form.
      EXPECT_NEAR(s.E_a + s.E_b / (qq * qq) + s.E_c / (p * p), 3.0, 1e-11) << "q=" << qq << " p=" << p;
      // Ordering stated by the paper: E_a >= E_b >= E_c, all <= 1.
      EXPECT_GE(s.E_a + 1e-15, s.E_b);
      EXPECT_GE(s.E_b + 1e-15, s.E_c);
      EXPECT_LE(s.E_a, 1.0 + 1e-15);
      ++n_checked;
    }
  }
  EXPECT_EQ(n_checked, 70);
}

// Maclaurin spheroid (a = b = 1, c = p): Omega^2 = (3/2)(A_a - p^2 A_c) makes all stresses equal.
double maclaurin_omega2(double p) {
  const Coefficients A = A_all(1.0, p);
  return 1.5 * (A.A_a - p * p * A.A_c);
}

TEST(EllipsoidStress, MaclaurinOracleMatchesClosedForm) {
  // Guards the oracle: omega^2/(pi G rho) = 2 sqrt(1-e^2)(3-2e^2) asin(e)/e^3 - 6(1-e^2)/e^2
  // (Chandrasekhar 1969 ch. 5), and Omega^2 = (3/4) omega^2/(pi G rho).
  for (const double p : {0.9, 0.58, 0.3, 0.05}) {
    const double e = std::sqrt(1.0 - p * p);
    const double closed =
        0.75 * (2.0 * std::sqrt(1.0 - e * e) * (3.0 - 2.0 * e * e) * std::asin(e) / (e * e * e) -
                6.0 * (1.0 - e * e) / (e * e));
    EXPECT_NEAR(maclaurin_omega2(p), closed, 1e-12) << "p=" << p;
  }
}

TEST(EllipsoidStress, EveryMaclaurinSpheroidNeedsNoFriction) {
  for (double gamma = 0.01; gamma < 0.995; gamma += 0.02) {
    const double p = 1.0 - gamma;
    const double Omega = std::sqrt(maclaurin_omega2(p));
    const EllipsoidStress s = ellipsoid_stress(0.0, gamma, Omega);
    ASSERT_TRUE(s.phi_min_deg.has_value()) << "gamma=" << gamma;
    EXPECT_LT(*s.phi_min_deg, kFluidPhiTolDeg) << "gamma=" << gamma << " Omega=" << Omega;
    EXPECT_GE(*s.phi_min_deg, 0.0);
  }
}

// Jacobi ellipsoid: a = 1, b = q < 1, c = p from q^2 (A_b - A_a)/(1 - q^2) = p^2 A_c,
// spin from Omega^2 = (3/2)(A_a - q^2 A_b)/(1 - q^2) (Chandrasekhar 1969 ch. 6).
struct Jacobi {
  double q, p, Omega;
};
Jacobi jacobi_for(double q) {
  const auto condition = [q](double p) {
    const Coefficients A = A_all(q, p);
    return q * q * (A.A_b - A.A_a) / (1.0 - q * q) - p * p * A.A_c;
  };
  // The root lies in (0.3 q, q) for b/a >= 0.05: scan for the sign change, then Brent.
  double lo = 0.3 * q, hi = lo;
  const double f_lo = condition(lo);
  for (int i = 1; i <= 200; ++i) {
    hi = lo + (q * (1.0 - 1e-9) - lo) * i / 200.0;
    if ((condition(hi) > 0.0) != (f_lo > 0.0)) break;
  }
  const double step = (q * (1.0 - 1e-9) - lo) / 200.0;
  const double p = brent_root(condition, std::max(lo, hi - step), hi);
  const Coefficients A = A_all(q, p);
  return {q, p, std::sqrt(1.5 * (A.A_a - q * q * A.A_b) / (1.0 - q * q))};
}

TEST(EllipsoidStress, JacobiOracleReproducesTheBifurcation) {
  // Near b = a the Jacobi sequence meets the Maclaurin one at c/a = 0.58272
  // (Chandrasekhar 1969 ch. 6), e = 0.81267.
  const Jacobi j = jacobi_for(0.999);
  EXPECT_NEAR(j.p, 0.5827, 2e-3);
  EXPECT_NEAR(j.Omega * j.Omega, maclaurin_omega2(0.58272), 2e-3);
}

TEST(EllipsoidStress, EveryJacobiEllipsoidNeedsNoFriction) {
  int n = 0;
  for (double q = 0.99; q > 0.08; q -= 0.06) {
    const Jacobi j = jacobi_for(q);
    ASSERT_LT(j.p, j.q);
    const EllipsoidStress s = ellipsoid_stress(1.0 - j.q, 1.0 - j.p, j.Omega);
    ASSERT_TRUE(s.phi_min_deg.has_value()) << "b/a=" << j.q;
    EXPECT_LT(*s.phi_min_deg, kFluidPhiTolDeg) << "b/a=" << j.q << " c/a=" << j.p << " Omega=" << j.Omega;
    ++n;
  }
  EXPECT_GE(n, 15);
}

TEST(EllipsoidStress, PrintedSigmaBWouldFailJacobi) {
  // The paper prints sigma_b with (1 - beta)^-2; that form leaves a Jacobi ellipsoid needing
  // friction, which proves the test above can fail for the wrong formula.
  const Jacobi j = jacobi_for(0.6);
  const EllipsoidStress s = ellipsoid_stress(1.0 - j.q, 1.0 - j.p, j.Omega);
  const double printed_sigma_b = -(s.E_b - j.Omega * j.Omega / (j.q * j.q));
  EXPECT_GT(std::abs(printed_sigma_b - s.sigma_c), 0.05);
  EXPECT_NEAR(s.sigma_b, s.sigma_c, 1e-9);
  EXPECT_NEAR(s.sigma_a, s.sigma_c, 1e-9);
}

TEST(EllipsoidStress, NonRotatingProlateNeedsFriction) {
  for (const double g : {0.1, 0.3, 0.5, 0.8, 0.99}) {
    const EllipsoidStress s = ellipsoid_stress(g, g, 0.0);  // b = c < a
    ASSERT_TRUE(s.phi_min_deg.has_value());
    EXPECT_GT(*s.phi_min_deg, 1.0) << "gamma=" << g;
    // Closed form of the criterion with sigma_1 = sigma_b = sigma_c, sigma_3 = sigma_a.
    const double r = s.sigma_b / s.sigma_a;
    EXPECT_NEAR(std::tan(*s.phi_min_deg * pi / 180.0), (1.0 - r) / (2.0 * std::sqrt(r)), 1e-12);
    EXPECT_NEAR(std::sin(*s.phi_min_deg * pi / 180.0), (1.0 - r) / (1.0 + r), 1e-12);
  }
}

TEST(EllipsoidStress, SpinningTooFastCannotBeSupported) {
  EXPECT_FALSE(ellipsoid_stress(0.0, 0.0, 1.0 + 1e-9).phi_min_deg.has_value());  // sphere: Omega > 1
  for (const double beta : {0.0, 0.2, 0.4}) {
    const double gamma = 0.5;
    const EllipsoidStress s0 = ellipsoid_stress(beta, gamma, 0.0);
    // Tensile once Omega^2 exceeds E_a or E_b (a_i/a)^-2, whichever is smaller.
    const double q = 1.0 - beta;
    const double limit = std::sqrt(std::min(s0.E_a, s0.E_b / (q * q)));
    EXPECT_TRUE(ellipsoid_stress(beta, gamma, limit * (1.0 - 1e-9)).phi_min_deg.has_value());
    const EllipsoidStress fast = ellipsoid_stress(beta, gamma, limit * (1.0 + 1e-9));
    EXPECT_FALSE(fast.phi_min_deg.has_value()) << "beta=" << beta;
    EXPECT_TRUE(std::isfinite(fast.sigma_a) && std::isfinite(fast.sigma_b));
  }
}

TEST(EllipsoidStress, ApproachingTheSpinLimitNeedsNinetyDegrees) {
  const EllipsoidStress s0 = ellipsoid_stress(0.0, 0.0, 0.0);
  ASSERT_TRUE(s0.phi_min_deg.has_value());
  const EllipsoidStress s = ellipsoid_stress(0.0, 0.0, 1.0 - 1e-12);
  ASSERT_TRUE(s.phi_min_deg.has_value());
  EXPECT_NEAR(*s.phi_min_deg, 90.0, 1e-3);
}

TEST(EllipsoidStress, ExtremeShapesGiveFiniteResults) {
  for (const double gamma : {0.9, 0.99, 0.999}) {
    for (const double beta : {0.0, gamma * 0.5, gamma - 1e-12, gamma}) {
      for (const double Omega : {0.0, 0.1, 0.5, 1.0, 3.0}) {
        const EllipsoidStress s = ellipsoid_stress(beta, gamma, Omega);
        EXPECT_TRUE(std::isfinite(s.E_a) && std::isfinite(s.E_b) && std::isfinite(s.E_c));
        EXPECT_TRUE(std::isfinite(s.sigma_a) && std::isfinite(s.sigma_b) && std::isfinite(s.sigma_c));
        if (s.phi_min_deg) {
          EXPECT_TRUE(std::isfinite(*s.phi_min_deg));
          EXPECT_GE(*s.phi_min_deg, 0.0);
          EXPECT_LE(*s.phi_min_deg, 90.0);
        }
      }
    }
  }
}

TEST(EllipsoidStress, RejectsInputsOutsideTheRangeNamingIt) {
  const double nan = std::nan("");
  for (const auto& [b, g, w] : std::vector<std::tuple<double, double, double>>{
           {-0.1, 0.2, 0.0}, {0.3, 0.2, 0.0}, {0.0, 1.0, 0.0}, {0.0, 0.5, -0.1}, {nan, 0.5, 0.0},
           {0.0, nan, 0.0}, {0.0, 0.5, nan}, {0.0, 0.5, INFINITY}}) {
    try {
      ellipsoid_stress(b, g, w);
      ADD_FAILURE() << "accepted beta=" << b << " gamma=" << g << " Omega=" << w;
    } catch (const cairn::Error& e) {
      EXPECT_NE(std::string(e.what()).find("0 <= beta <= gamma < 1 and Omega >= 0"), std::string::npos);
    }
  }
}

TEST(EllipsoidStress, DisruptionSpinIsTheSphereLimit) {
  const double rho = 660.0;
  const double wd = cairn::disruption_spin_rad_s(rho);
  // Surface gravity G M / R^2 of a sphere equals omega_d^2 R for any R.
  const double R = 1234.0, M = 4.0 / 3.0 * pi * R * R * R * rho;
  EXPECT_NEAR(wd * wd * R, cairn::units::G_SI * M / (R * R), 1e-12 * wd * wd * R);
  EXPECT_NEAR(cairn::scaled_spin(0.5 * wd, rho), 0.5, 1e-15);
  EXPECT_THROW(cairn::disruption_spin_rad_s(0.0), cairn::Error);
}

}  // namespace
