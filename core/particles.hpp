#pragma once
// Particle state as a structure of arrays. Every particle is a uniform sphere.
#include <cstddef>
#include <cstdint>
#include <vector>

#include <Eigen/Core>

namespace cairn {

using Vec3 = Eigen::Vector3d;

struct Particles {
  std::vector<std::uint64_t> id;     // persistent identity, unique
  std::vector<double> mass_kg;
  std::vector<double> radius_m;
  std::vector<Vec3> position_m;
  std::vector<Vec3> velocity_m_s;
  std::vector<Vec3> spin_rad_s;      // angular velocity

  std::size_t size() const { return id.size(); }
  bool empty() const { return id.empty(); }
  void resize(std::size_t n);        // new entries are zero
  void reserve(std::size_t n);
  // Appends one particle; returns its index.
  std::size_t push_back(std::uint64_t id_, double mass, double radius, const Vec3& pos,
                        const Vec3& vel, const Vec3& spin = Vec3::Zero());
};

double total_mass_kg(const Particles& p);
Vec3 centre_of_mass_m(const Particles& p);
Vec3 centre_of_mass_velocity_m_s(const Particles& p);
// Largest |x_i - com| + r_i.
double bounding_radius_m(const Particles& p);

// Options for check_particles: other codes' files legitimately hold point masses.
struct ParticleChecks {
  bool require_positive_radius = true;
};

// Throws FileError(origin, dataset, ...) naming the first offending particle
// index for non-finite values, non-positive mass or radius, or duplicate ids.
void check_particles(const Particles& p, const std::string& origin,
                     const ParticleChecks& checks = {});

}  // namespace cairn
