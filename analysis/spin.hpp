#pragma once
// Rigid-body state of an aggregate of uniform spheres: centre of mass, inertia
// tensor, spin angular momentum (orbital motion about the COM plus particle spins),
// the rigid-body fit omega = I^-1 L and the rotation mode from I_d = L^2 / (2 E_rb).
// Derivations and conventions: analysis/ANALYSIS.md section S.
#include <cstdint>
#include <span>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "core/particles.hpp"

namespace cairn {

// Fine classification. PA rotation about the short (largest-moment) axis, the two
// tumbling modes, the separatrix between them, PA rotation about the long axis.
enum class SpinState { pa_short, sam, separatrix, lam, pa_long, isotropic, non_rotating };
const char* spin_state_name(SpinState s);    // "PA", "SAM", "separatrix", "LAM", "PA-long", "isotropic", "non-rotating"
// Coarse mode as the paper counts it: SAM (I_d > I2, PA included), LAM (I_d < I2,
// PA-long included), "separatrix", "isotropic", "none" (L = 0).
const char* rotation_mode_name(SpinState s);

struct SpinParams {
  double isotropic_tolerance = 1.0e-3;   // (I3 - I1)/I3 below this: "isotropic"
  double degenerate_tolerance = 1.0e-3;  // (I3 - I2)/I3 or (I2 - I1)/I3 below this: prolate / oblate
  double principal_tolerance = 1.0e-3;   // (I3 - I_d)/I3 or (I_d - I1)/I3 below this: PA
  double separatrix_tolerance = 1.0e-3;  // |I_d - I2|/I3 below this: separatrix
  double zero_spin_tolerance = 1.0e-12;  // |L| / sum_i |L_i| below this: L = 0
};

// Classifies from ascending principal moments, |L| (scaled test done by the caller:
// pass l_is_zero) and I_d. I_d is clamped to [I1, I3] against round-off.
SpinState classify_rotation(const Eigen::Vector3d& principal_moments_kg_m2, bool l_is_zero,
                            double I_d_kg_m2, const SpinParams& params);

struct RigidSpin {
  std::size_t n_particles = 0;
  double mass_kg = 0.0;
  Vec3 com_m = Vec3::Zero();
  Vec3 velocity_m_s = Vec3::Zero();
  double bounding_radius_m = 0.0;                          // max |x_i - com| + r_i
  double solid_volume_m3 = 0.0;                            // sum 4/3 pi r_i^3
  Eigen::Matrix3d inertia_kg_m2 = Eigen::Matrix3d::Zero(); // about the COM, world axes
  Eigen::Vector3d principal_moments_kg_m2 = Eigen::Vector3d::Zero();  // ascending I1 <= I2 <= I3
  Eigen::Matrix3d principal_axes = Eigen::Matrix3d::Identity();       // columns match the moments
  Vec3 orbital_angular_momentum_kg_m2_s = Vec3::Zero();   // sum m_i r_i x (v_i - V)
  Vec3 particle_spin_angular_momentum_kg_m2_s = Vec3::Zero();  // sum 2/5 m_i r_i^2 w_i
  Vec3 angular_momentum_kg_m2_s = Vec3::Zero();            // the sum of both
  Vec3 omega_rad_s = Vec3::Zero();                         // rigid fit I^-1 L
  double kinetic_energy_J = 0.0;       // internal kinetic energy about the COM (translation + particle spin)
  double rigid_energy_J = 0.0;         // 1/2 L . I^-1 L
  double I_d_kg_m2 = 0.0;              // L^2 / (2 E_rb); 0 when L = 0
  double non_rigidity = 0.0;           // E_raw / E_rb - 1 (>= 0; 0 for a rigid body); 0 when L = 0
  double period_s = 0.0;               // 2 pi / |omega|; +inf when L = 0
  SpinState state = SpinState::non_rotating;
};

// Over the particles `members` (indices into p) in the order given.
// Throws cairn::Error on an empty member list.
RigidSpin rigid_spin(const Particles& p, std::span<const std::uint32_t> members,
                     const SpinParams& params = {});

}  // namespace cairn
