#pragma once
// Resolution scaling as a scene rule ([cloud] scale_contacts_with_n = true): the cloud
// (mass, radius, rotation, particle density) is kept and only N changes, so each sphere
// has m = M/N and r = (3m / (4 pi rho))^(1/3). The contact stiffness follows N so that the
// fractional overlap x_max / r at a given impact speed is the one of the reference
// resolution, and dt = "auto" keeps the same steps per collision (tau / dt). Derivation
// and the check against data/suites/demo.toml: core/RESOLUTION.md.
#include "core/scene.hpp"

namespace cairn {

// k_n = k_ref (N_ref / N)^(1/3): x_max = v sqrt(mu / k_n) f(eps_n) (integrator/SSDEM.md
// eq. 2.6) with x_max / r fixed needs k_n ~ m / r^2 ~ r ~ N^(-1/3) at fixed M and rho.
double scaled_k_n(double n_particles, double reference_n_particles, double reference_k_n);

// Collision time of two spheres of one resolution relative to the reference:
// tau ~ sqrt(m / k_n) ~ r, so tau / tau_ref = (N_ref / N)^(1/3) (and so dt with "auto").
double scaled_time_ratio(double n_particles, double reference_n_particles);

// Applies the rule to a parsed scene: sets [contacts] k_n from [cloud] n_particles. Throws
// SceneError naming the file and key when the scene also fixes what the rule derives
// (k_n, max_overlap, a numeric dt_s) or lacks what it needs ([contacts]). No-op when the
// scene has no [cloud] or the key is false.
void apply_resolution_scaling(Scene& scene);

}  // namespace cairn
