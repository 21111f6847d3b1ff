#pragma once
// Test helpers: real sphere aggregates (13-sphere cuboctahedral clumps) placed on
// known two-body orbits. Header-only, for tests/analysis only.
#include <cmath>
#include <initializer_list>
#include <cstdint>

#include <Eigen/Geometry>

#include "core/particles.hpp"
#include "core/units.hpp"

namespace cairn::testing {

inline constexpr double kDensity = 1000.0;  // kg/m^3, the paper's particle density

inline double sphere_mass(double r) { return 4.0 / 3.0 * units::pi * r * r * r * kDensity; }

// Centre sphere plus its 12 touching neighbours (centre distance 2r): cubic symmetry,
// so the COM is the centre and the inertia tensor is isotropic. Moves rigidly with
// velocity v and spin w (v_i = v + w x (x_i - c), particle spins w). Returns its mass.
inline double add_clump(Particles& p, const Vec3& centre, const Vec3& v, double r,
                        std::uint64_t& next_id, const Vec3& w = Vec3::Zero()) {
  const double m = sphere_mass(r);
  const double s = std::sqrt(2.0) * r;  // |(s, s, 0)| = 2r
  p.push_back(next_id++, m, r, centre, v, w);
  const int signs[2] = {1, -1};
  for (int plane = 0; plane < 3; ++plane)
    for (int a : signs)
      for (int b : signs) {
        Vec3 d = Vec3::Zero();
        d[(plane + 0) % 3] = a * s;
        d[(plane + 1) % 3] = b * s;
        p.push_back(next_id++, m, r, centre + d, v + w.cross(d), w);
      }
  return 13.0 * m;
}

// One clump to build: centre, velocity and sphere radius (add_clump's arguments).
struct ClumpSpec {
  Vec3 centre, velocity;
  double r;
};

// The clumps in order, ids from 0.
inline Particles clumps(std::initializer_list<ClumpSpec> specs) {
  Particles p;
  std::uint64_t id = 0;
  for (const ClumpSpec& c : specs) add_clump(p, c.centre, c.velocity, c.r, id);
  return p;
}

inline double clump_mass(double r) { return 13.0 * sphere_mass(r); }
// Bounding radius of a clump about its centre: 2r + r.
inline double clump_radius(double r) { return 3.0 * r; }

}  // namespace cairn::testing
