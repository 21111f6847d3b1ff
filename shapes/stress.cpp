// Holsapple (2001) stresses in a spinning cohesionless uniform ellipsoid and the
// least Mohr-Coulomb friction angle that holds it. Derivation: shapes/DERIVATION.md.
#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <sstream>
#include <string>

#include <gsl/gsl_errno.h>
#include <gsl/gsl_sf_ellint.h>
#include <nlohmann/json.hpp>

#include "core/error.hpp"
#include "core/units.hpp"
#include "shapes/shapes.hpp"

namespace cairn {

namespace {

// Shortest text that reads back as exactly x (locale-independent).
std::string num(double x) {
  std::array<char, 64> buf{};
  const auto res = std::to_chars(buf.data(), buf.data() + buf.size(), x);
  return std::string(buf.data(), res.ptr);
}

// Carlson's R_D(x, y, z) = 3/2 int_0^inf dt / ((t+z) sqrt((t+x)(t+y)(t+z))), checked.
double carlson_rd(double x, double y, double z) {
  // GSL must return status codes, never abort; set once (thread-safe static init), since
  // analysis may call this from several threads.
  [[maybe_unused]] static const bool handler_off = (gsl_set_error_handler_off(), true);
  gsl_sf_result r;
  const int status = gsl_sf_ellint_RD_e(x, y, z, GSL_PREC_DOUBLE, &r);
  if (status != GSL_SUCCESS || !std::isfinite(r.val)) {
    throw Error("ellipsoid_stress: GSL R_D(" + num(x) + ", " + num(y) + ", " + num(z) +
                ") failed: " + gsl_strerror(status));
  }
  return r.val;
}

}  // namespace

double disruption_spin_rad_s(double bulk_density_kg_m3) {
  if (!(bulk_density_kg_m3 > 0.0) || !std::isfinite(bulk_density_kg_m3)) {
    throw Error("disruption_spin_rad_s: bulk density must be > 0 and finite (got " +
                num(bulk_density_kg_m3) + " kg/m^3)");
  }
  // omega_d^2 = 4 pi G rho / 3: surface gravity equals centrifugal acceleration of a sphere.
  return std::sqrt(4.0 * units::pi * units::G_SI * bulk_density_kg_m3 / 3.0);
}

double scaled_spin(double spin_rad_s, double bulk_density_kg_m3) {
  return spin_rad_s / disruption_spin_rad_s(bulk_density_kg_m3);
}

EllipsoidStress ellipsoid_stress(double beta, double gamma, double Omega) {
  // Written so that NaN fails every comparison and is rejected too.
  const bool ok = std::isfinite(beta) && std::isfinite(gamma) && std::isfinite(Omega) && beta >= 0.0 &&
                  beta <= gamma && gamma < 1.0 && Omega >= 0.0 && Omega <= kMaxScaledSpin;
  if (!ok) {
    throw Error("ellipsoid_stress: need 0 <= beta <= gamma < 1 and Omega >= 0 (finite, Omega at most " +
                num(kMaxScaledSpin) + ": a larger Omega overflows the stresses); got beta=" +
                num(beta) + ", gamma=" + num(gamma) + ", Omega=" + num(Omega));
  }
  const double q = 1.0 - beta;   // b/a
  const double p = 1.0 - gamma;  // c/a
  const double q2 = q * q, p2 = p * p;

  EllipsoidStress s;
  // E_i = (3/2)(a_i/a)^2 A_i, A_i = (abc/a^3) int ds / ((s + a_i^2/a^2) Delta) = (2/3)(qp) R_D(..., a_i^2/a^2)
  // (R_D as defined in DLMF sec. 19.16; DERIVATION.md sec. 2).
  s.E_a = q * p * carlson_rd(q2, p2, 1.0);
  s.E_b = q2 * q * p * carlson_rd(1.0, p2, q2);
  s.E_c = q * p2 * p * carlson_rd(1.0, q2, p2);

  // Equilibrium with zero shear and a traction-free surface (Holsapple 2001, Icarus 154, 432,
  // sec. 4; DERIVATION.md sec. 3): sigma_i / sigma_0 = -(E_i - Omega^2 (a_i/a)^2), no spin term on c.
  const double W2 = Omega * Omega;
  s.sigma_a = -(s.E_a - W2);
  s.sigma_b = -(s.E_b - W2 * q2);
  s.sigma_c = -s.E_c;

  if (s.sigma_a > 0.0 || s.sigma_b > 0.0 || s.sigma_c > 0.0) {
    s.phi_min_deg.reset();  // a tensile principal stress: no cohesionless state holds
    return s;
  }
  // Mohr-Coulomb with Y = 0 (DERIVATION.md sec. 4): sin(phi) = (s3 - s1)/(s3 + s1) with
  // s = -sigma >= 0, s1 the least compressive; written as atan2 so s1 = 0 gives 90 deg exactly.
  const double s_least = -std::max({s.sigma_a, s.sigma_b, s.sigma_c});
  const double s_most = -std::min({s.sigma_a, s.sigma_b, s.sigma_c});
  const double phi_rad = std::atan2(s_most - s_least, 2.0 * std::sqrt(s_least * s_most));
  s.phi_min_deg = phi_rad * 180.0 / units::pi;
  return s;
}

std::string format_ellipsoid_stress_text(double beta, double gamma, double Omega,
                                         const EllipsoidStress& s) {
  std::ostringstream os;
  os.precision(10);
  os << "uniform ellipsoid spinning about its short axis c\n"
     << "  beta  = 1 - b/a       = " << beta << "\n"
     << "  gamma = 1 - c/a       = " << gamma << "\n"
     << "  Omega = omega/omega_d = " << Omega << "\n"
     << "coefficients (sphere: 1)\n"
     << "  E_a = " << s.E_a << "\n"
     << "  E_b = " << s.E_b << "\n"
     << "  E_c = " << s.E_c << "\n"
     << "principal stresses in units of sigma_0 = (2 pi/3) G rho^2 a^2 (1 - x^2/a^2 - y^2/b^2 - z^2/c^2),"
        " compression negative\n"
     << "  sigma_a = " << s.sigma_a << "\n"
     << "  sigma_b = " << s.sigma_b << "\n"
     << "  sigma_c = " << s.sigma_c << "\n";
  if (s.phi_min_deg) {
    os << "minimum Mohr-Coulomb friction angle (zero cohesion)\n"
       << "  phi_min = " << *s.phi_min_deg << " deg\n";
  } else {
    os << "minimum Mohr-Coulomb friction angle (zero cohesion)\n"
       << "  phi_min = none: a principal stress is tensile, so no cohesionless state can hold\n";
  }
  return os.str();
}

std::string format_ellipsoid_stress_json(const EllipsoidStress& s) {
  // JSON has no inf or NaN: ellipsoid_stress keeps every value finite (it refuses an Omega
  // that would overflow), and a non-finite value here is refused rather than written.
  auto finite = [](const char* key, double x) {
    if (!std::isfinite(x)) throw Error(std::string("cairn shape --json: ") + key + " is not finite");
    return nlohmann::ordered_json(x);
  };
  nlohmann::ordered_json j;  // key order as documented
  j["E_a"] = finite("E_a", s.E_a);
  j["E_b"] = finite("E_b", s.E_b);
  j["E_c"] = finite("E_c", s.E_c);
  j["sigma_a"] = finite("sigma_a", s.sigma_a);
  j["sigma_b"] = finite("sigma_b", s.sigma_b);
  j["sigma_c"] = finite("sigma_c", s.sigma_c);
  j["phi_min_deg"] = s.phi_min_deg ? finite("phi_min_deg", *s.phi_min_deg) : nlohmann::ordered_json(nullptr);
  return j.dump() + "\n";
}

}  // namespace cairn
