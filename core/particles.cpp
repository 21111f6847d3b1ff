#include "core/particles.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <string>

#include "core/error.hpp"

namespace cairn {

void Particles::resize(std::size_t n) {
  id.resize(n, 0);
  mass_kg.resize(n, 0.0);
  radius_m.resize(n, 0.0);
  position_m.resize(n, Vec3::Zero());
  velocity_m_s.resize(n, Vec3::Zero());
  spin_rad_s.resize(n, Vec3::Zero());
}

void Particles::reserve(std::size_t n) {
  id.reserve(n);
  mass_kg.reserve(n);
  radius_m.reserve(n);
  position_m.reserve(n);
  velocity_m_s.reserve(n);
  spin_rad_s.reserve(n);
}

std::size_t Particles::push_back(std::uint64_t id_, double mass, double radius, const Vec3& pos,
                                 const Vec3& vel, const Vec3& spin) {
  id.push_back(id_);
  mass_kg.push_back(mass);
  radius_m.push_back(radius);
  position_m.push_back(pos);
  velocity_m_s.push_back(vel);
  spin_rad_s.push_back(spin);
  return id.size() - 1;
}

double total_mass_kg(const Particles& p) {
  return std::accumulate(p.mass_kg.begin(), p.mass_kg.end(), 0.0);
}

Vec3 centre_of_mass_m(const Particles& p) {
  Vec3 sum = Vec3::Zero();
  for (std::size_t i = 0; i < p.size(); ++i) sum += p.mass_kg[i] * p.position_m[i];
  const double m = total_mass_kg(p);
  return m > 0.0 ? Vec3(sum / m) : Vec3::Zero();
}

Vec3 centre_of_mass_velocity_m_s(const Particles& p) {
  Vec3 sum = Vec3::Zero();
  for (std::size_t i = 0; i < p.size(); ++i) sum += p.mass_kg[i] * p.velocity_m_s[i];
  const double m = total_mass_kg(p);
  return m > 0.0 ? Vec3(sum / m) : Vec3::Zero();
}

double bounding_radius_m(const Particles& p) {
  const Vec3 com = centre_of_mass_m(p);
  double r = 0.0;
  for (std::size_t i = 0; i < p.size(); ++i)
    r = std::max(r, (p.position_m[i] - com).norm() + p.radius_m[i]);
  return r;
}

namespace {

bool finite3(const Vec3& v) { return std::isfinite(v.x()) && std::isfinite(v.y()) && std::isfinite(v.z()); }

[[noreturn]] void bad(const std::string& origin, const std::string& dataset, std::size_t i,
                      const std::string& what) {
  throw FileError(origin, dataset, "particle index " + std::to_string(i) + " " + what);
}

}  // namespace

void check_particles(const Particles& p, const std::string& origin, const ParticleChecks& checks) {
  for (std::size_t i = 0; i < p.size(); ++i) {
    const double m = p.mass_kg[i];
    if (!std::isfinite(m)) bad(origin, "/particles/mass", i, "has a non-finite mass");
    if (!(m > 0.0)) bad(origin, "/particles/mass", i, "has non-positive mass " + std::to_string(m));
  }
  for (std::size_t i = 0; i < p.size(); ++i) {
    const double r = p.radius_m[i];
    if (!std::isfinite(r)) bad(origin, "/particles/radius", i, "has a non-finite radius");
    if (checks.require_positive_radius ? !(r > 0.0) : !(r >= 0.0))
      bad(origin, "/particles/radius", i,
          std::string("has ") + (checks.require_positive_radius ? "non-positive" : "negative") +
              " radius " + std::to_string(r));
  }
  for (std::size_t i = 0; i < p.size(); ++i)
    if (!finite3(p.position_m[i])) bad(origin, "/particles/position", i, "has a non-finite position");
  for (std::size_t i = 0; i < p.size(); ++i)
    if (!finite3(p.velocity_m_s[i])) bad(origin, "/particles/velocity", i, "has a non-finite velocity");
  for (std::size_t i = 0; i < p.size(); ++i)
    if (!finite3(p.spin_rad_s[i])) bad(origin, "/particles/spin", i, "has a non-finite spin");

  // Duplicate ids: sort indices by id, report the later index of the first clash.
  std::vector<std::size_t> order(p.size());
  std::iota(order.begin(), order.end(), std::size_t{0});
  std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
    return p.id[a] != p.id[b] ? p.id[a] < p.id[b] : a < b;
  });
  std::size_t first_bad = p.size();
  for (std::size_t k = 1; k < order.size(); ++k)
    if (p.id[order[k]] == p.id[order[k - 1]]) first_bad = std::min(first_bad, order[k]);
  if (first_bad < p.size())
    bad(origin, "/particles/id", first_bad, "repeats id " + std::to_string(p.id[first_bad]));
}

}  // namespace cairn
