#include "analysis/spin.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include <Eigen/Eigenvalues>

#include "core/error.hpp"
#include "core/text.hpp"
#include "core/units.hpp"

namespace cairn {

namespace {

// Each state's name and its rotation mode (the paper's SAM / LAM / ... column).
struct SpinStateNames {
  SpinState value;
  const char* name;
  const char* mode;
};
constexpr SpinStateNames kSpinStateNames[] = {
    {SpinState::pa_short, "PA", "SAM"},
    {SpinState::sam, "SAM", "SAM"},
    {SpinState::separatrix, "separatrix", "separatrix"},
    {SpinState::lam, "LAM", "LAM"},
    {SpinState::pa_long, "PA-long", "LAM"},
    {SpinState::isotropic, "isotropic", "isotropic"},
    {SpinState::non_rotating, "non-rotating", "none"},
};

}  // namespace

const char* spin_state_name(SpinState s) { return enum_name(s, kSpinStateNames, &SpinStateNames::name); }

const char* rotation_mode_name(SpinState s) { return enum_name(s, kSpinStateNames, &SpinStateNames::mode); }

SpinState classify_rotation(const Eigen::Vector3d& I, bool l_is_zero, double I_d,
                            const SpinParams& params) {
  const double I1 = I[0], I2 = I[1], I3 = I[2];
  if (!(I3 > 0.0)) return SpinState::non_rotating;  // point mass: no rotational state
  // Table in ANALYSIS.md S2 (torque-free rigid body: I1 <= I_d <= I3).
  if (I3 - I1 <= params.isotropic_tolerance * I3) return SpinState::isotropic;
  if (l_is_zero) return SpinState::non_rotating;
  const double x = std::clamp(I_d, I1, I3);
  if (I3 - x <= params.principal_tolerance * I3) return SpinState::pa_short;
  if (x - I1 <= params.principal_tolerance * I3) return SpinState::pa_long;
  if (I3 - I2 <= params.degenerate_tolerance * I3) return SpinState::lam;  // prolate: no SAM range
  if (I2 - I1 <= params.degenerate_tolerance * I3) return SpinState::sam;  // oblate: no LAM range
  if (std::abs(x - I2) <= params.separatrix_tolerance * I3) return SpinState::separatrix;
  return x > I2 ? SpinState::sam : SpinState::lam;
}

RigidSpin rigid_spin(const Particles& p, std::span<const std::uint32_t> members,
                     const SpinParams& params) {
  if (members.empty()) throw Error("rigid_spin: aggregate with no particles");
  RigidSpin s;
  s.n_particles = members.size();
  constexpr double k_sphere = units::sphere_inertia_factor;  // uniform sphere I = 2/5 m r^2

  // Moments about the first member's position (keeps precision far from the origin).
  const Vec3 ref = p.position_m[members[0]];
  const Vec3 vref = p.velocity_m_s[members[0]];
  Vec3 first = Vec3::Zero(), vfirst = Vec3::Zero();
  for (std::uint32_t i : members) {
    const double m = p.mass_kg[i];
    s.mass_kg += m;
    first += m * (p.position_m[i] - ref);
    vfirst += m * (p.velocity_m_s[i] - vref);
    s.solid_volume_m3 += 4.0 / 3.0 * units::pi * std::pow(p.radius_m[i], 3);
  }
  if (!(s.mass_kg > 0.0)) throw Error("rigid_spin: aggregate mass is not positive");
  const Vec3 dcom = first / s.mass_kg, dvel = vfirst / s.mass_kg;
  s.com_m = ref + dcom;
  s.velocity_m_s = vref + dvel;

  double l_scale = 0.0;  // sum of |individual contributions|: the scale for "L = 0"
  for (std::uint32_t i : members) {
    const double m = p.mass_kg[i], r = p.radius_m[i];
    const Vec3 x = (p.position_m[i] - ref) - dcom;
    const Vec3 u = (p.velocity_m_s[i] - vref) - dvel;
    const double I_sphere = k_sphere * m * r * r;
    // I = sum m (|x|^2 1 - x x^T) + 2/5 m r^2 1 (parallel-axis theorem for each sphere).
    s.inertia_kg_m2 += m * (x.squaredNorm() * Eigen::Matrix3d::Identity() - x * x.transpose()) +
                       I_sphere * Eigen::Matrix3d::Identity();
    const Vec3 l_orb = m * x.cross(u);
    const Vec3 l_spin = I_sphere * p.spin_rad_s[i];
    s.orbital_angular_momentum_kg_m2_s += l_orb;
    s.particle_spin_angular_momentum_kg_m2_s += l_spin;
    l_scale += l_orb.norm() + l_spin.norm();
    s.kinetic_energy_J += 0.5 * m * u.squaredNorm() + 0.5 * I_sphere * p.spin_rad_s[i].squaredNorm();
    s.bounding_radius_m = std::max(s.bounding_radius_m, x.norm() + r);
  }
  s.angular_momentum_kg_m2_s =
      s.orbital_angular_momentum_kg_m2_s + s.particle_spin_angular_momentum_kg_m2_s;

  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> solver(s.inertia_kg_m2);
  if (solver.info() != Eigen::Success) throw Error("rigid_spin: eigen-solve of the inertia tensor failed");
  s.principal_moments_kg_m2 = solver.eigenvalues();  // ascending
  s.principal_axes = solver.eigenvectors();

  const Vec3& L = s.angular_momentum_kg_m2_s;
  const bool l_zero = !(L.norm() > params.zero_spin_tolerance * l_scale);
  if (!l_zero) {
    // omega = I^-1 L in the principal frame; a zero moment (point masses on a line)
    // contributes no rotation about its axis.
    const double I3 = s.principal_moments_kg_m2[2];
    Vec3 w = Vec3::Zero();
    for (int k = 0; k < 3; ++k) {
      const double Ik = s.principal_moments_kg_m2[k];
      if (Ik > 1e-14 * I3) w += (s.principal_axes.col(k).dot(L) / Ik) * s.principal_axes.col(k);
    }
    s.omega_rad_s = w;
    s.rigid_energy_J = 0.5 * L.dot(w);  // E_rb = 1/2 L . I^-1 L: least energy for this L
    if (s.rigid_energy_J > 0.0) {
      s.I_d_kg_m2 = L.squaredNorm() / (2.0 * s.rigid_energy_J);  // effective moment I_d = L^2/(2E)
      s.non_rigidity = s.kinetic_energy_J / s.rigid_energy_J - 1.0;
    }
    const double wn = w.norm();
    s.period_s = wn > 0.0 ? 2.0 * units::pi / wn : std::numeric_limits<double>::infinity();
  } else {
    s.period_s = std::numeric_limits<double>::infinity();
  }
  s.state = classify_rotation(s.principal_moments_kg_m2, l_zero || !(s.rigid_energy_J > 0.0),
                              s.I_d_kg_m2, params);
  return s;
}

}  // namespace cairn
