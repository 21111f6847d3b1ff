#pragma once
// The paper's collapsing pebble cloud (Barnes, Schwartz & Jacobson, Sec. 2.3): N equal
// spheres at uniform number density inside R_cloud, solid-body rotation about +z.
#include <cstdint>
#include <optional>
#include <random>
#include <string>

#include "core/particles.hpp"
#include "core/astro.hpp"
#include "core/scene.hpp"
#include "core/snapshot.hpp"

namespace cairn {

// Uniform double in [0, 1) from the top 53 bits of one mt19937_64 draw (our own
// conversion: std::uniform_real_distribution is implementation-defined).
double uniform_01(std::mt19937_64& rng);

struct CloudSetup {
  Particles particles;
  CloudInfo info;                 // mass, radius, a_sun, f, angular momentum direction
  double particle_radius_m = 0.0;
  double rotation_rad_s = 0.0;    // Omega = f Omega_circ
};

// Builds the cloud: positions by rejection sampling (uniform in the ball, then no
// centre closer than (1 + spacing_margin)(r_i + r_j) to an accepted one, checked on a
// hashed cell grid), velocities Omega z x r, then the centre of mass moved to the
// origin and the mean velocity removed. Spins are zero. ids are 0..N-1.
// Throws SceneError when the filling fraction makes the packing impossible.
CloudSetup make_cloud(const CloudParams& params, std::uint64_t seed, double G);

// Direction of the total angular momentum (orbital about the centre of mass plus
// spin, I = 2/5 m r^2); +z when it vanishes.
Vec3 angular_momentum_direction(const Particles& p);

}  // namespace cairn
