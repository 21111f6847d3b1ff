#include "integrator/initial_conditions.hpp"

#include <Eigen/Geometry>

#include <cmath>
#include <cstdint>
#include <sstream>
#include <unordered_map>
#include <vector>

#include "core/error.hpp"
#include "core/units.hpp"

namespace cairn {

namespace {

// Random sequential addition of equal spheres jams near a volume fraction of 0.38
// (Widom 1966; Torquato, Uche & Stillinger 2006); well below it the rejection loop
// is fast. Beyond this we refuse rather than spin.
constexpr double kMaxExclusionFillingFraction = 0.25;
// Rejection attempts allowed per particle before giving up (the expected number at
// the largest accepted filling fraction is a few).
constexpr std::uint64_t kAttemptsPerParticle = 1000;

// Hashed cell grid of accepted centres; cells of side >= the exclusion distance, so
// a conflict can only lie in the 27 cells around a candidate.
struct CellGrid {
  double cell_m;
  std::unordered_map<std::uint64_t, std::vector<std::uint32_t>> cells;

  static std::uint64_t key(std::int64_t ix, std::int64_t iy, std::int64_t iz) {
    // 21 bits per axis, offset to be non-negative: ample for |i| < 2^20 cells.
    const std::uint64_t off = std::uint64_t{1} << 20;
    return ((static_cast<std::uint64_t>(ix) + off) << 42) |
           ((static_cast<std::uint64_t>(iy) + off) << 21) | (static_cast<std::uint64_t>(iz) + off);
  }
  std::int64_t index(double x) const { return static_cast<std::int64_t>(std::floor(x / cell_m)); }
};

}  // namespace

double uniform_01(std::mt19937_64& rng) {
  // 53 random mantissa bits times 2^-53: exactly representable, in [0, 1).
  return static_cast<double>(rng() >> 11) * 0x1.0p-53;
}

CloudSetup make_cloud(const CloudParams& params, std::uint64_t seed, double G) {
  const std::uint64_t n = params.n_particles;
  if (n == 0) throw SceneError("[cloud] n_particles = 0: need at least one particle");
  const double a_sun_m = params.a_sun_au * units::AU_m;
  const double r_hill_m = hill_radius_m(params.mass_kg, a_sun_m);
  const double r_cloud_m = params.radius_over_rhill * r_hill_m;
  const double m_particle = params.mass_kg / static_cast<double>(n);
  const double r_particle = sphere_radius_m(m_particle, params.particle_density_kg_m3);
  const double exclusion_m = (1.0 + params.spacing_margin) * 2.0 * r_particle;

  // Volume fraction of the exclusion spheres (radius exclusion/2) in the cloud.
  const double ratio = 0.5 * exclusion_m / r_cloud_m;
  const double filling = static_cast<double>(n) * ratio * ratio * ratio;
  if (filling > kMaxExclusionFillingFraction) {
    std::ostringstream msg;
    msg << "[cloud]: cannot place n_particles = " << n << " spheres of radius " << r_particle
        << " m without overlaps inside R_cloud = " << r_cloud_m
        << " m: the filling fraction (with spacing_margin = " << params.spacing_margin << ") is "
        << filling << ", above " << kMaxExclusionFillingFraction
        << " (random packing jams near 0.38); use fewer particles, a larger radius_over_rhill,"
           " a higher particle_density_kg_m3 or a smaller spacing_margin";
    throw SceneError(msg.str());
  }

  std::mt19937_64 rng(seed);
  CellGrid grid{exclusion_m, {}};
  const double exclusion2 = exclusion_m * exclusion_m;
  std::vector<Vec3> accepted;
  accepted.reserve(n);
  const std::uint64_t max_attempts = kAttemptsPerParticle * n;
  std::uint64_t attempts = 0;
  while (accepted.size() < n) {
    if (++attempts > max_attempts) {
      std::ostringstream msg;
      msg << "[cloud]: gave up placing particles without overlaps after " << max_attempts
          << " attempts (" << accepted.size() << " of " << n << " placed, filling fraction "
          << filling << "); use fewer particles or a larger radius_over_rhill";
      throw SceneError(msg.str());
    }
    // Uniform in the cube [-1, 1)^3, kept inside the unit ball: uniform in the ball.
    const Vec3 u(2.0 * uniform_01(rng) - 1.0, 2.0 * uniform_01(rng) - 1.0,
                 2.0 * uniform_01(rng) - 1.0);
    if (u.squaredNorm() >= 1.0) continue;
    const Vec3 x = r_cloud_m * u;
    const std::int64_t ix = grid.index(x.x()), iy = grid.index(x.y()), iz = grid.index(x.z());
    bool free = true;
    for (std::int64_t dx = -1; dx <= 1 && free; ++dx)
      for (std::int64_t dy = -1; dy <= 1 && free; ++dy)
        for (std::int64_t dz = -1; dz <= 1 && free; ++dz) {
          auto it = grid.cells.find(CellGrid::key(ix + dx, iy + dy, iz + dz));
          if (it == grid.cells.end()) continue;
          for (std::uint32_t j : it->second)
            if ((accepted[j] - x).squaredNorm() < exclusion2) {
              free = false;
              break;
            }
        }
    if (!free) continue;
    grid.cells[CellGrid::key(ix, iy, iz)].push_back(static_cast<std::uint32_t>(accepted.size()));
    accepted.push_back(x);
  }

  CloudSetup setup;
  setup.particle_radius_m = r_particle;
  setup.rotation_rad_s = params.f_rotation * circular_frequency_rad_s(G, params.mass_kg, r_cloud_m);
  Particles& p = setup.particles;
  p.reserve(n);
  // Centre of mass to the origin (equal masses: the plain mean).
  Vec3 com = Vec3::Zero();
  for (const Vec3& x : accepted) com += x;
  com /= static_cast<double>(n);
  const Vec3 omega(0.0, 0.0, setup.rotation_rad_s);
  for (std::uint64_t i = 0; i < n; ++i) {
    const Vec3 x = accepted[i] - com;
    p.push_back(i, m_particle, r_particle, x, omega.cross(x));  // solid body: v = Omega x r
  }
  // Remove the (round-off) mean velocity: zero total momentum.
  Vec3 v_mean = Vec3::Zero();
  for (const Vec3& v : p.velocity_m_s) v_mean += v;
  v_mean /= static_cast<double>(n);
  for (Vec3& v : p.velocity_m_s) v -= v_mean;

  setup.info.mass_kg = params.mass_kg;
  setup.info.radius_m = r_cloud_m;
  setup.info.a_sun_m = a_sun_m;
  setup.info.f_rotation = params.f_rotation;
  setup.info.angular_momentum_direction = angular_momentum_direction(p);
  return setup;
}

Vec3 angular_momentum_direction(const Particles& p) {
  const Vec3 com = centre_of_mass_m(p);
  const Vec3 vcom = centre_of_mass_velocity_m_s(p);
  Vec3 l = Vec3::Zero();
  for (std::size_t i = 0; i < p.size(); ++i) {
    const double m = p.mass_kg[i], r = p.radius_m[i];
    l += m * (p.position_m[i] - com).cross(p.velocity_m_s[i] - vcom);
    l += units::sphere_inertia_factor * m * r * r * p.spin_rad_s[i];
  }
  const double norm = l.norm();
  return norm > 0.0 ? Vec3(l / norm) : Vec3(Vec3::UnitZ());
}

}  // namespace cairn
