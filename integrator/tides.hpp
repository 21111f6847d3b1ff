#pragma once
// Solar tide in Hill's approximation, in the frame co-rotating with the cloud's
// heliocentric orbit at Omega (x radial outward, y along the orbit, z normal):
//   x'' - 2 Omega y' - 3 Omega^2 x = f_x,  y'' + 2 Omega x' = f_y,  z'' + Omega^2 z = f_z
// (Hill 1878; e.g. Murray & Dermott 1999 Sec. 3.13, ssdem.md B4).
//
// Split used by the stepper: the position terms (3 Omega^2 x, -Omega^2 z) are forces
// evaluated with the others at r_{n+1}; the Coriolis term -2 Omega z x v is taken
// implicitly (trapezoidal) in the closing kick, so that over a step the half-step
// velocities obey v_{n+1/2} - v_{n-1/2} = h (F_n + C (v_{n-1/2} + v_{n+1/2}) / 2), the
// Boris-type leapfrog whose Cayley rotation keeps |v| for pure Coriolis motion. It is
// time-symmetric and second order, and leaves the stored a_n = F_n + C v_n exact for
// the next opening kick.
#include <span>

#include "core/particles.hpp"

namespace cairn {

// Adds the tidal (position) part 3 Omega^2 x e_x - Omega^2 z e_z to acc.
void add_hill_tidal_acceleration(double omega_rad_s, std::span<const Vec3> position_m,
                                 std::span<Vec3> acc_m_s2);

// Coriolis acceleration -2 Omega e_z x v = (2 Omega v_y, -2 Omega v_x, 0).
Vec3 hill_coriolis_acceleration(double omega_rad_s, const Vec3& velocity_m_s);

// Solves v = b + (h/2) C v for v (C v the Coriolis acceleration): the implicit
// half of the closing kick, exact 2x2 solve.
Vec3 solve_coriolis_half_kick(double omega_rad_s, double dt_s, const Vec3& b);

// Specific tidal potential, -3/2 Omega^2 x^2 + 1/2 Omega^2 z^2 (J/kg): with the
// kinetic energy in the rotating frame it makes the conserved Jacobi integral.
double hill_tidal_potential_J_kg(double omega_rad_s, const Vec3& position_m);

}  // namespace cairn
