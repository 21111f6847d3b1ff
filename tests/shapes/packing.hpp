#pragma once
// Test helpers: bodies built from spheres on a simple cubic lattice, and uniform
// random points in an ellipsoid. Deterministic (fixed seeds, fixed loop order).
#include <cmath>
#include <cstdint>
#include <functional>
#include <random>
#include <vector>

#include <Eigen/Core>

#include "core/particles.hpp"

namespace cairn::test {

struct Aggregate {
  std::vector<Vec3> position_m;
  std::vector<double> mass_kg;
  std::vector<double> radius_m;
  void add(const Vec3& x, double m, double r) {
    position_m.push_back(x);
    mass_kg.push_back(m);
    radius_m.push_back(r);
  }
};

// Spheres of radius r at the nodes of a cubic lattice of spacing 2r (touching
// neighbours) centred on the origin, kept where inside(centre) holds, within |x| <= extent.
inline Aggregate cubic_packing(const std::function<bool(const Vec3&)>& inside, double r, double extent,
                               double density_kg_m3 = 1000.0) {
  Aggregate g;
  const double d = 2.0 * r;
  const int n = static_cast<int>(std::ceil(extent / d)) + 1;
  const double m = density_kg_m3 * 4.0 / 3.0 * 3.14159265358979323846 * r * r * r;
  for (int i = -n; i <= n; ++i)
    for (int j = -n; j <= n; ++j)
      for (int k = -n; k <= n; ++k) {
        const Vec3 x(i * d, j * d, k * d);
        if (inside(x)) g.add(x, m, r);
      }
  return g;
}

inline std::function<bool(const Vec3&)> inside_ellipsoid(double a, double b, double c) {
  return [=](const Vec3& x) {
    return (x.x() / a) * (x.x() / a) + (x.y() / b) * (x.y() / b) + (x.z() / c) * (x.z() / c) <= 1.0;
  };
}

// n points uniform in the ellipsoid (a, b, c) by rejection from the bounding box.
inline std::vector<Vec3> uniform_in_ellipsoid(double a, double b, double c, std::size_t n, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  const auto u = [&rng] { return 2.0 * (static_cast<double>(rng() >> 11) * 0x1.0p-53) - 1.0; };
  std::vector<Vec3> pts;
  pts.reserve(n);
  while (pts.size() < n) {
    const Vec3 s(u(), u(), u());
    if (s.squaredNorm() <= 1.0) pts.emplace_back(a * s.x(), b * s.y(), c * s.z());
  }
  return pts;
}

}  // namespace cairn::test
