#include "integrator/gravity_cell.hpp"

#include <algorithm>
#include <cmath>
#include <string>

#ifdef _OPENMP
#include <omp.h>
#endif

#include "core/error.hpp"

namespace cairn::gravity_cell {

namespace {

// Below this many particles the keys and sort run on one thread.
constexpr std::size_t kMinParticlesForThreadedSort = 20000;

// Spreads the low 21 bits of v so that bit k moves to bit 3k.
std::uint64_t spread_bits(std::uint64_t v) {
  v &= 0x1fffffULL;
  v = (v | (v << 32)) & 0x1f00000000ffffULL;
  v = (v | (v << 16)) & 0x1f0000ff0000ffULL;
  v = (v | (v << 8)) & 0x100f00f00f00f00fULL;
  v = (v | (v << 4)) & 0x10c30c30c30c30c3ULL;
  v = (v | (v << 2)) & 0x1249249249249249ULL;
  return v;
}

}  // namespace

Vec3 sort_keys_morton(std::span<const Vec3> position_m,
                      std::vector<std::pair<std::uint64_t, std::uint32_t>>& keyed) {
  const std::size_t n = position_m.size();
  if (n == 0) {
    keyed.clear();
    return Vec3::Zero();
  }
  // Root cube: centre of the bounding box, half-width slightly above the largest half-extent.
  Vec3 lo = position_m[0], hi = position_m[0];
  for (std::size_t i = 0; i < n; ++i) {
    if (!position_m[i].allFinite())
      throw Error("gravity: particle " + std::to_string(i) + " has a non-finite position");
    lo = lo.cwiseMin(position_m[i]);
    hi = hi.cwiseMax(position_m[i]);
  }
  const Vec3 centre = 0.5 * (lo + hi);
  double half = 0.5 * (hi - lo).maxCoeff();
  half = half > 0.0 ? half * (1.0 + 1e-9) : 1.0;
  const double scale = static_cast<double>(1u << kMortonBits) / (2.0 * half);
  const double top = static_cast<double>((1u << kMortonBits) - 1u);

  keyed.resize(n);
  auto key_of = [&](std::size_t i) {
    std::uint64_t key = 0;
    for (int a = 0; a < 3; ++a) {
      const double cell = std::clamp(std::floor((position_m[i][a] - centre[a] + half) * scale), 0.0, top);
      key |= spread_bits(static_cast<std::uint64_t>(cell)) << (2 - a);
    }
    return key;
  };
  // Keys and sort of each half on its own thread, then one merge. (key, index) pairs
  // are unique, so the sorted order is unique and independent of the thread count.
  const std::size_t half_n = n / 2;
  [[maybe_unused]] int threads = 1;  // read by the OpenMP pragma only
#ifdef _OPENMP
  if (n >= kMinParticlesForThreadedSort) threads = std::min(2, omp_get_max_threads());
#endif
#pragma omp parallel for num_threads(threads) schedule(static, 1)
  for (int part = 0; part < 2; ++part) {
    const std::size_t b = part == 0 ? 0 : half_n, e = part == 0 ? half_n : n;
    for (std::size_t i = b; i < e; ++i) keyed[i] = {key_of(i), static_cast<std::uint32_t>(i)};
    std::sort(keyed.begin() + static_cast<std::ptrdiff_t>(b), keyed.begin() + static_cast<std::ptrdiff_t>(e));
  }
  std::inplace_merge(keyed.begin(), keyed.begin() + static_cast<std::ptrdiff_t>(half_n), keyed.end());
  return centre;
}

void sort_morton(std::span<const Vec3> position_m, std::span<const double> mass_kg,
                 std::span<const double> radius_m, const MortonBuffers& out) {
  const std::size_t n = position_m.size();
  const Vec3 centre = sort_keys_morton(position_m, out.keyed);
  const auto& keyed = out.keyed;
  for (std::vector<double>* v : {&out.x, &out.y, &out.z, &out.m, &out.r}) v->resize(n);
  out.original.resize(n);
  for (std::size_t k = 0; k < n; ++k) {
    const std::uint32_t i = keyed[k].second;
    out.original[k] = i;
    out.x[k] = position_m[i].x() - centre.x();
    out.y[k] = position_m[i].y() - centre.y();
    out.z[k] = position_m[i].z() - centre.z();
    out.m[k] = mass_kg[i];
    out.r[k] = radius_m[i];
  }
}

}  // namespace cairn::gravity_cell
