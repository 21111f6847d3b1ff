#pragma once
// Particle clouds and error measures shared by the gravity tests (tree and dual-tree
// against the direct sum): a uniform ball, error quantiles, bitwise comparison and the
// OpenMP thread count.
#include <algorithm>
#include <cstdint>
#include <cstring>
#include <random>
#include <vector>

#ifdef _OPENMP
#include <omp.h>
#endif

#include "core/particles.hpp"

namespace cairn::test {

struct Cloud {
  std::vector<Vec3> position_m;
  std::vector<double> mass_kg, radius_m;
  std::size_t size() const { return position_m.size(); }
};

// Uniform ball of radius 1e6 m, masses and radii spread so that some spheres overlap
// (mean spacing ~7e4 m at N = 1e4, radii up to 3e4 m), which exercises the spline.
inline Cloud uniform_ball(std::size_t n, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0), mass(0.5e12, 2.0e12), rad(0.5e4, 3.0e4);
  Cloud c;
  while (c.size() < n) {
    const Vec3 p(u(rng), u(rng), u(rng));
    if (p.squaredNorm() > 1.0) continue;
    c.position_m.push_back(1.0e6 * p);
    c.mass_kg.push_back(mass(rng));
    c.radius_m.push_back(rad(rng));
  }
  return c;
}

// The q-quantile of `v` (the element at rank q (n - 1), rounded down).
inline double quantile(std::vector<double> v, double q) {
  std::sort(v.begin(), v.end());
  return v[static_cast<std::size_t>(q * static_cast<double>(v.size() - 1))];
}

// |a_i - ref_i| / |ref_i| for each particle.
inline std::vector<double> relative_errors(const std::vector<Vec3>& a, const std::vector<Vec3>& ref) {
  std::vector<double> e(a.size());
  for (std::size_t i = 0; i < a.size(); ++i) e[i] = (a[i] - ref[i]).norm() / ref[i].norm();
  return e;
}

inline bool bitwise_equal(const std::vector<Vec3>& a, const std::vector<Vec3>& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(Vec3)) == 0;
}

inline void set_threads(int n) {
#ifdef _OPENMP
  omp_set_num_threads(n);
#else
  (void)n;
#endif
}

}  // namespace cairn::test
