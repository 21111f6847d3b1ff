#pragma once
// Two-body orbital elements of a secondary relative to a primary, by the
// eccentricity-vector method, measured in a reference frame whose z axis is a
// given unit vector (the cloud's initial angular momentum). Angles in radians:
// i in [0, pi]; Omega, omega, f in [0, 2 pi). Conventions and guards: ANALYSIS.md O.
#include <Eigen/Geometry>

#include "core/particles.hpp"

namespace cairn {

enum class OrbitStatus { ok, coincident, massless };

struct OrbitalElements {
  OrbitStatus status = OrbitStatus::ok;
  double a_m = 0.0;            // semimajor axis -mu/(2 energy); < 0 hyperbolic, +inf only at energy == 0
  double e = 0.0;              // |eccentricity vector|
  double i_rad = 0.0;          // inclination against the reference axis
  double Omega_rad = 0.0;      // longitude of the ascending node (0 when equatorial)
  double omega_rad = 0.0;      // argument of periapsis (0 when circular)
  double f_rad = 0.0;          // true anomaly (argument of latitude when circular)
  double periapsis_m = 0.0;    // q = h^2 / (mu (1 + e)), every conic
  double apoapsis_m = 0.0;     // a (1 + e) when bound, +inf otherwise
  double period_s = 0.0;       // 2 pi sqrt(a^3/mu) when bound, +inf otherwise
  double specific_energy_J_kg = 0.0;  // v^2/2 - mu/r
  Vec3 h_m2_s = Vec3::Zero();  // specific angular momentum r x v (reference-free)
  bool circular = false;       // e < circular_tolerance
  bool equatorial = false;     // sin i < equatorial_tolerance
  bool radial = false;         // |h| < radial_tolerance r v
  bool parabolic = false;      // |energy| r / mu < parabolic_tolerance (informational)
  bool hyperbolic = false;     // energy > 0 and not parabolic
};

struct OrbitTolerances {
  double circular = 1.0e-10;
  double equatorial = 1.0e-10;
  double radial = 1.0e-13;
  double parabolic = 1.0e-14;
};

// mu = G (m1 + m2). r, v: secondary minus primary. reference_axis: any nonzero vector.
OrbitalElements orbital_elements(double mu_m3_s2, const Vec3& r_m, const Vec3& v_m_s,
                                 const Vec3& reference_axis, const OrbitTolerances& tol = {});

struct RelativeState {
  Vec3 r_m = Vec3::Zero();
  Vec3 v_m_s = Vec3::Zero();
};
// Inverse map from (periapsis q, e, i, Omega, omega, f): uses q, so a parabola is
// allowed. Throws cairn::Error for e < 0, q <= 0, mu <= 0 or f beyond the asymptotes.
RelativeState state_from_elements(double mu_m3_s2, double periapsis_m, double e, double i_rad,
                                  double Omega_rad, double omega_rad, double f_rad,
                                  const Vec3& reference_axis);

// Right-handed reference frame (columns x, y, z) with z along reference_axis and x
// the projection of the world x axis onto the reference plane (world y if the axis is x).
Eigen::Matrix3d reference_frame(const Vec3& reference_axis);

// Angle between two vectors in [0, pi] (atan2 form, accurate near 0 and pi); 0 if either is zero.
double angle_between_rad(const Vec3& a, const Vec3& b);

// Wraps an angle to [0, 2 pi).
double wrap_two_pi(double angle_rad);

}  // namespace cairn
