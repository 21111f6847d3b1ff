#include "integrator/tides.hpp"

namespace cairn {

namespace {
// Below this many particles the element-wise loops run serially (thread start-up
// costs more than the work); either way every element gets the same operations.
constexpr std::ptrdiff_t kMinParallelParticles = 4096;
}  // namespace

void add_hill_tidal_acceleration(double omega_rad_s, std::span<const Vec3> position_m,
                                 std::span<Vec3> acc_m_s2) {
  const double w2 = omega_rad_s * omega_rad_s;
  const std::ptrdiff_t n = static_cast<std::ptrdiff_t>(position_m.size());
#pragma omp parallel for schedule(static) if (n > kMinParallelParticles)
  for (std::ptrdiff_t i = 0; i < n; ++i) {
    // Hill's equations (tides.hpp): tidal stretching along x, compression along z.
    acc_m_s2[i].x() += 3.0 * w2 * position_m[i].x();
    acc_m_s2[i].z() -= w2 * position_m[i].z();
  }
}

Vec3 hill_coriolis_acceleration(double omega_rad_s, const Vec3& velocity_m_s) {
  // -2 Omega e_z x v (Hill's equations, tides.hpp).
  return Vec3(2.0 * omega_rad_s * velocity_m_s.y(), -2.0 * omega_rad_s * velocity_m_s.x(), 0.0);
}

Vec3 solve_coriolis_half_kick(double omega_rad_s, double dt_s, const Vec3& b) {
  // v_x - k v_y = b_x, v_y + k v_x = b_y with k = Omega h (from v = b + h/2 C v).
  const double k = omega_rad_s * dt_s;
  const double inv = 1.0 / (1.0 + k * k);
  return Vec3((b.x() + k * b.y()) * inv, (b.y() - k * b.x()) * inv, b.z());
}

double hill_tidal_potential_J_kg(double omega_rad_s, const Vec3& position_m) {
  // Potential of the tidal force 3 Omega^2 x e_x - Omega^2 z e_z.
  const double w2 = omega_rad_s * omega_rad_s;
  return -1.5 * w2 * position_m.x() * position_m.x() + 0.5 * w2 * position_m.z() * position_m.z();
}

}  // namespace cairn
