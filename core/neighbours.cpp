#include "core/neighbours.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace cairn {

namespace {
bool touching(const Vec3& a, const Vec3& b, double ra, double rb, double tolerance) {
  const double reach = (ra + rb) * (1.0 + tolerance);
  return (a - b).squaredNorm() <= reach * reach;
}
}  // namespace

std::vector<IndexPair> find_touching_pairs_brute(std::span<const Vec3> x, std::span<const double> r,
                                                 double tolerance) {
  std::vector<IndexPair> pairs;
  for (std::uint32_t i = 0; i < x.size(); ++i)
    for (std::uint32_t j = i + 1; j < x.size(); ++j)
      if (touching(x[i], x[j], r[i], r[j], tolerance)) pairs.emplace_back(i, j);
  return pairs;
}

std::vector<IndexPair> find_touching_pairs(std::span<const Vec3> x, std::span<const double> r,
                                           double tolerance) {
  const std::size_t n = x.size();
  std::vector<IndexPair> pairs;
  if (n < 2) return pairs;

  // Cell side = the largest possible reach, so partners lie in the 27 neighbouring cells.
  const double r_max = *std::max_element(r.begin(), r.end());
  Vec3 lo = x[0], hi = x[0];
  for (const Vec3& p : x) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  double cell = 2.0 * r_max * (1.0 + tolerance);
  if (!(cell > 0.0)) return find_touching_pairs_brute(x, r, tolerance);  // point masses
  // Keep the grid at most ~8N cells: widen cells for sparse, extended sets.
  const Vec3 extent = hi - lo;
  const double volume = std::max(extent.x(), cell) * std::max(extent.y(), cell) *
                        std::max(extent.z(), cell);
  cell = std::max(cell, std::cbrt(volume / (8.0 * static_cast<double>(n))));

  auto cells_along = [&](double e) {
    return static_cast<std::int64_t>(std::floor(e / cell)) + 1;
  };
  const std::int64_t nx = cells_along(extent.x()), ny = cells_along(extent.y()),
                     nz = cells_along(extent.z());
  auto coord = [&](double v, double origin, std::int64_t n_cells) {
    return std::min<std::int64_t>(static_cast<std::int64_t>(std::floor((v - origin) / cell)),
                                  n_cells - 1);
  };

  // Counting sort of particle indices by cell (stable: ascending index within a cell).
  const std::size_t n_cells = static_cast<std::size_t>(nx * ny * nz);
  std::vector<std::uint32_t> cell_of(n);
  std::vector<std::uint32_t> start(n_cells + 1, 0);
  for (std::size_t i = 0; i < n; ++i) {
    const std::int64_t c = (coord(x[i].z(), lo.z(), nz) * ny + coord(x[i].y(), lo.y(), ny)) * nx +
                           coord(x[i].x(), lo.x(), nx);
    cell_of[i] = static_cast<std::uint32_t>(c);
    ++start[c + 1];
  }
  for (std::size_t c = 0; c < n_cells; ++c) start[c + 1] += start[c];
  std::vector<std::uint32_t> members(n);
  {
    std::vector<std::uint32_t> fill(start.begin(), start.end() - 1);
    for (std::uint32_t i = 0; i < n; ++i) members[fill[cell_of[i]]++] = i;
  }

  for (std::uint32_t i = 0; i < n; ++i) {
    const std::int64_t c = cell_of[i];
    const std::int64_t cx = c % nx, cy = (c / nx) % ny, cz = c / (nx * ny);
    for (std::int64_t dz = -1; dz <= 1; ++dz) {
      const std::int64_t z = cz + dz;
      if (z < 0 || z >= nz) continue;
      for (std::int64_t dy = -1; dy <= 1; ++dy) {
        const std::int64_t y = cy + dy;
        if (y < 0 || y >= ny) continue;
        for (std::int64_t dx = -1; dx <= 1; ++dx) {
          const std::int64_t xx = cx + dx;
          if (xx < 0 || xx >= nx) continue;
          const std::int64_t other = (z * ny + y) * nx + xx;
          for (std::uint32_t k = start[other]; k < start[other + 1]; ++k) {
            const std::uint32_t j = members[k];
            if (j > i && touching(x[i], x[j], r[i], r[j], tolerance)) pairs.emplace_back(i, j);
          }
        }
      }
    }
  }
  std::sort(pairs.begin(), pairs.end());
  return pairs;
}

}  // namespace cairn
