#pragma once
// The softened pair kernel of sphere gravity, unit-free (G and the source mass
// are applied by the caller). Exactly Newtonian for r >= h = r_i + r_j; inside,
// the cubic-spline (Monaghan & Lattanzio 1985 W2) kernel of support h, in the
// form of Hernquist & Katz (1989, ApJS 70, 419) with eps = h/2, as PKDGRAV.
// Derivation, continuity at r = h/2 and r = h, and -dphi/dr = g r: integrator/GRAVITY.md.
#include <cmath>

namespace cairn::gravity_kernel {

struct PairTerms {
  double g_per_m3 = 0.0;  // acceleration = G m_j g (x_j - x_i)   [1/m^3]
  double phi_per_m = 0.0; // potential     = -G m_j phi          [1/m]
};

// Softened terms for separation r_m >= 0 and support h_m = r_i + r_j > 0, r_m < h_m.
// HK89 spline softening, u = r/eps, eps = h/2; re-derived in GRAVITY.md section 1.
inline PairTerms spline_terms(double r_m, double h_m) {
  const double eps = 0.5 * h_m;
  const double inv_eps = 1.0 / eps;
  const double u = r_m * inv_eps;
  const double u2 = u * u;
  const double u3 = u2 * u;
  PairTerms t;
  if (u < 1.0) {
    // force, 0 <= u < 1: g = (4/3 - 6/5 u^2 + 1/2 u^3) / eps^3
    t.g_per_m3 = inv_eps * inv_eps * inv_eps * (4.0 / 3.0 - 1.2 * u2 + 0.5 * u3);
    // potential, 0 <= u < 1: phi = (7/5 - 2/3 u^2 + 3/10 u^4 - 1/10 u^5) / eps
    t.phi_per_m = inv_eps * (1.4 - (2.0 / 3.0) * u2 + 0.3 * u2 * u2 - 0.1 * u2 * u3);
  } else {
    // force, 1 <= u < 2: g = (-1/15 + 8/3 u^3 - 3 u^4 + 6/5 u^5 - 1/6 u^6) / r^3
    const double inv_r = 1.0 / r_m;
    const double u4 = u2 * u2;
    t.g_per_m3 = inv_r * inv_r * inv_r *
                 (-1.0 / 15.0 + (8.0 / 3.0) * u3 - 3.0 * u4 + 1.2 * u4 * u - (1.0 / 6.0) * u3 * u3);
    // potential, 1 <= u < 2: phi = -1/(15 r) + (8/5 - 4/3 u^2 + u^3 - 3/10 u^4 + 1/30 u^5)/eps
    t.phi_per_m = -inv_r / 15.0 +
                  inv_eps * (1.6 - (4.0 / 3.0) * u2 + u3 - 0.3 * u4 + (1.0 / 30.0) * u4 * u);
  }
  return t;
}

// Full pair kernel: Newtonian (g = 1/r^3, phi = 1/r) for r >= h, spline inside.
// r = 0 with h = 0 (coincident point masses) is singular and returns zeros.
inline PairTerms pair_terms(double r2_m2, double h_m) {
  if (r2_m2 >= h_m * h_m) {
    if (r2_m2 == 0.0) return {};
    const double inv_r = 1.0 / std::sqrt(r2_m2);
    return {inv_r * inv_r * inv_r, inv_r};
  }
  return spline_terms(std::sqrt(r2_m2), h_m);
}

}  // namespace cairn::gravity_kernel
