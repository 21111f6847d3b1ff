#include "core/resolution.hpp"

#include <cmath>

#include "core/error.hpp"

namespace cairn {

// core/RESOLUTION.md eq. (1): k_n ~ m / r^2 with m = M/N, r ~ m^(1/3).
double scaled_k_n(double n_particles, double reference_n_particles, double reference_k_n) {
  return reference_k_n * std::cbrt(reference_n_particles / n_particles);
}

// core/RESOLUTION.md eq. (2): tau ~ sqrt(mu / k_n) ~ sqrt(N^-1 / N^-1/3) = N^(-1/3).
double scaled_time_ratio(double n_particles, double reference_n_particles) {
  return std::cbrt(reference_n_particles / n_particles);
}

void apply_resolution_scaling(Scene& scene) {
  if (!scene.cloud || !scene.cloud->scale_contacts_with_n) return;
  const std::string where = scene.origin + ": [cloud] scale_contacts_with_n = true";
  if (!scene.contacts)
    throw SceneError(where + " needs a [contacts] section (it derives the contact stiffness k_n)");
  ContactParams& c = *scene.contacts;
  if (c.k_n)
    throw SceneError(where + " derives [contacts] k_n from n_particles; remove k_n (or set "
                     "reference_k_n in [cloud], the stiffness at reference_n_particles)");
  if (c.max_overlap || c.reference_speed_m_s)
    throw SceneError(where + " derives [contacts] k_n from n_particles; remove max_overlap and "
                     "reference_speed_m_s");
  if (scene.run.dt_s)
    throw SceneError(where + " needs [run] dt_s = \"auto\" (the step then keeps "
                     "[contacts] steps_per_collision at every N)");
  const CloudParams& cloud = *scene.cloud;
  c.k_n = scaled_k_n(static_cast<double>(cloud.n_particles), cloud.reference_n_particles,
                     cloud.reference_k_n);
}

}  // namespace cairn
