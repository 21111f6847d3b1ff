#include "analysis/orbits.hpp"

#include <cmath>
#include <limits>
#include <string>

#include <Eigen/Geometry>

#include "core/error.hpp"
#include "core/units.hpp"

namespace cairn {

namespace {
constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kTwoPi = 2.0 * units::pi;

// Signed angle from unit vector a to vector b about the normal n, in [0, 2 pi).
double angle_about(const Vec3& a, const Vec3& b, const Vec3& n) {
  return wrap_two_pi(std::atan2(a.cross(b).dot(n), a.dot(b)));
}
}  // namespace

double wrap_two_pi(double x) {
  double y = std::fmod(x, kTwoPi);
  if (y < 0.0) y += kTwoPi;
  if (y >= kTwoPi) y = 0.0;  // -tiny + 2 pi rounds to 2 pi
  return y;
}

double angle_between_rad(const Vec3& a, const Vec3& b) {
  if (a.squaredNorm() == 0.0 || b.squaredNorm() == 0.0) return 0.0;
  return std::atan2(a.cross(b).norm(), a.dot(b));
}

Eigen::Matrix3d reference_frame(const Vec3& axis) {
  if (!(axis.norm() > 0.0) || !axis.allFinite())
    throw Error("reference axis must be a finite nonzero vector");
  const Vec3 z = axis.normalized();
  Vec3 x = Vec3::UnitX() - z.x() * z;
  if (x.norm() < 1e-8) x = Vec3::UnitY() - z.y() * z;
  x.normalize();
  Eigen::Matrix3d frame;
  frame.col(0) = x;
  frame.col(1) = z.cross(x);
  frame.col(2) = z;
  return frame;
}

OrbitalElements orbital_elements(double mu, const Vec3& r_world, const Vec3& v_world,
                                 const Vec3& reference_axis, const OrbitTolerances& tol) {
  OrbitalElements o;
  if (!(mu > 0.0)) {
    o.status = OrbitStatus::massless;
  } else if (r_world.squaredNorm() == 0.0) {
    o.status = OrbitStatus::coincident;
  }
  if (o.status != OrbitStatus::ok) {
    o.a_m = o.e = o.i_rad = o.Omega_rad = o.omega_rad = o.f_rad = kNaN;
    o.periapsis_m = o.apoapsis_m = o.period_s = o.specific_energy_J_kg = kNaN;
    return o;
  }
  // Work in the reference frame: z = reference axis.
  const Eigen::Matrix3d F = reference_frame(reference_axis);
  const Vec3 r = F.transpose() * r_world, v = F.transpose() * v_world;
  const double d = r.norm(), v2 = v.squaredNorm();
  const Vec3 h = r.cross(v);
  o.h_m2_s = r_world.cross(v_world);
  const double hn = h.norm();

  // Vis-viva: energy = v^2/2 - mu/d, a = -mu/(2 energy) (Murray & Dermott eq. 2.42).
  const double energy = 0.5 * v2 - mu / d;
  o.specific_energy_J_kg = energy;
  // Eccentricity vector e = ((v^2 - mu/d) r - (r.v) v)/mu (Murray & Dermott eq. 2.127-ish; Vallado alg. 9).
  const Vec3 ev = ((v2 - mu / d) * r - r.dot(v) * v) / mu;
  o.e = ev.norm();
  o.parabolic = std::abs(energy) * d / mu < tol.parabolic;
  o.hyperbolic = !o.parabolic && energy > 0.0;
  o.radial = hn <= tol.radial * d * std::sqrt(v2);
  // The parabolic flag is informational; a stays finite unless the energy is exactly 0,
  // so that a bound pair (E < 0, however slightly) keeps a finite a.
  o.a_m = energy == 0.0 ? kInf : -mu / (2.0 * energy);
  // q = p/(1+e) with p = h^2/mu: valid for every conic, exact as e -> 1 (q = 0 when radial).
  o.periapsis_m = hn * hn / (mu * (1.0 + o.e));
  const bool bound = energy < 0.0;
  o.apoapsis_m = bound ? o.a_m * (1.0 + o.e) : kInf;
  o.period_s = bound ? kTwoPi * std::sqrt(o.a_m * o.a_m * o.a_m / mu) : kInf;

  if (o.radial) {
    // No orbital plane: i = Omega = 0; periapsis direction along r (e vector), f = 0 outward / pi inward.
    o.i_rad = 0.0;
    o.Omega_rad = 0.0;
    o.omega_rad = o.e > 0.0 ? wrap_two_pi(std::atan2(ev.y(), ev.x())) : 0.0;
    o.f_rad = r.dot(v) >= 0.0 ? 0.0 : units::pi;
    o.equatorial = true;
    return o;
  }
  const Vec3 hhat = h / hn;
  // i from atan2(|h_xy|, h_z): accurate at 0 and pi where acos is not.
  o.i_rad = std::atan2(std::hypot(h.x(), h.y()), h.z());
  o.equatorial = std::hypot(h.x(), h.y()) < tol.equatorial * hn;
  o.circular = o.e < tol.circular;
  // Line of nodes n = z x h; when equatorial the x axis takes its place (Omega = 0).
  Vec3 node = Vec3(-h.y(), h.x(), 0.0);
  if (o.equatorial) {
    o.Omega_rad = 0.0;
    node = Vec3::UnitX();
  } else {
    node.normalize();
    o.Omega_rad = wrap_two_pi(std::atan2(node.y(), node.x()));
  }
  if (o.circular) {
    o.omega_rad = 0.0;
    o.f_rad = angle_about(node, r, hhat);  // argument of latitude (true longitude if equatorial)
  } else {
    o.omega_rad = angle_about(node, ev, hhat);
    o.f_rad = angle_about(ev, r, hhat);
  }
  return o;
}

RelativeState state_from_elements(double mu, double q, double e, double i, double Omega,
                                  double omega, double f, const Vec3& reference_axis) {
  if (!(mu > 0.0)) throw Error("state_from_elements: mu must be > 0");
  if (!(q > 0.0)) throw Error("state_from_elements: periapsis must be > 0");
  if (!(e >= 0.0)) throw Error("state_from_elements: eccentricity must be >= 0");
  const double p = q * (1.0 + e);  // semi-latus rectum
  const double denom = 1.0 + e * std::cos(f);
  if (!(denom > 0.0)) throw Error("state_from_elements: true anomaly beyond the asymptotes");
  const double r = p / denom;
  // Perifocal position and velocity (Murray & Dermott eqs. 2.20, 2.31-2.32 in the conic form).
  const Vec3 r_pf(r * std::cos(f), r * std::sin(f), 0.0);
  const double s = std::sqrt(mu / p);
  const Vec3 v_pf(-s * std::sin(f), s * (e + std::cos(f)), 0.0);
  // R = R_z(Omega) R_x(i) R_z(omega) (Murray & Dermott eq. 2.118).
  const Eigen::Matrix3d R =
      (Eigen::AngleAxisd(Omega, Vec3::UnitZ()) * Eigen::AngleAxisd(i, Vec3::UnitX()) *
       Eigen::AngleAxisd(omega, Vec3::UnitZ()))
          .toRotationMatrix();
  const Eigen::Matrix3d F = reference_frame(reference_axis);
  RelativeState st;
  st.r_m = F * (R * r_pf);
  st.v_m_s = F * (R * v_pf);
  return st;
}

}  // namespace cairn
