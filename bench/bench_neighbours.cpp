// Neighbour search on a dense clump with far escapers (late in a collapse): the
// shared search (core/neighbours.hpp), as the analysis calls it (touching) and as the
// contact solver does (strict overlap), against the widened grid the analysis used
// before (baseline, in this file), in the same run.
// Usage: bench_neighbours [n_side=27] [n_escapers=200] [repeats=5]
// Prints seconds per search (best of the repeats), the pair counts, and the ratio.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <random>
#include <vector>

#ifdef _OPENMP
#include <omp.h>
#endif

#include "core/neighbours.hpp"
#include "integrator/contact_search.hpp"

using namespace cairn;

namespace {

bool touching(const Vec3& a, const Vec3& b, double ra, double rb, double tolerance) {
  const double reach = (ra + rb) * (1.0 + tolerance);
  return (a - b).squaredNorm() <= reach * reach;
}

// Baseline: core/neighbours.cpp before the shared search (commit 913d95e), kept here
// only to measure against: one grid, widened to at most ~8N cells for extended sets.
std::vector<IndexPair> widened_grid_pairs(std::span<const Vec3> x, std::span<const double> r,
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
  if (!(cell > 0.0)) return find_touching_pairs_brute(x, r, tolerance);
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


struct Set {
  std::vector<Vec3> x;
  std::vector<double> r;
};

// A jittered simple-cubic clump (spacing slightly below 2r: six touching neighbours
// each) plus escapers spread over a sphere up to 1e4 clump radii away.
Set clump_with_escapers(int n_side, int n_escapers, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const double r = 1.0, spacing = 1.99 * r;
  Set s;
  for (int i = 0; i < n_side; ++i)
    for (int j = 0; j < n_side; ++j)
      for (int k = 0; k < n_side; ++k) {
        s.x.push_back(spacing * Vec3(i, j, k) + 0.004 * r * Vec3(u(rng), u(rng), u(rng)));
        s.r.push_back(r);
      }
  const double clump_radius = spacing * n_side;
  for (int e = 0; e < n_escapers; ++e) {
    Vec3 dir(u(rng), u(rng), u(rng));
    dir.normalize();
    const double distance = clump_radius * std::pow(10.0, 1.0 + 3.0 * (0.5 + 0.5 * u(rng)));
    s.x.push_back(distance * dir);
    s.r.push_back(r);
  }
  return s;
}

template <class F>
double best_of(int repeats, F&& f) {
  double best = std::numeric_limits<double>::infinity();
  for (int k = 0; k < repeats; ++k) {
    const auto t0 = std::chrono::steady_clock::now();
    f();
    best = std::min(best, std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
  }
  return best;
}

}  // namespace

int main(int argc, char** argv) {
  const int n_side = argc > 1 ? std::atoi(argv[1]) : 27;
  const int n_escapers = argc > 2 ? std::atoi(argv[2]) : 200;
  const int repeats = argc > 3 ? std::atoi(argv[3]) : 5;
  const Set s = clump_with_escapers(n_side, n_escapers, 7);
  int threads = 1;
#ifdef _OPENMP
  threads = omp_get_max_threads();
#endif
  std::printf("clump %d^3 = %zu spheres + %d escapers, %d threads, best of %d\n", n_side,
              s.x.size() - static_cast<std::size_t>(n_escapers), n_escapers, threads, repeats);

  std::vector<IndexPair> old_pairs, touch_pairs, overlap_pairs;
  const double t_old = best_of(repeats, [&] { old_pairs = widened_grid_pairs(s.x, s.r, 0.0); });
  const double t_touch = best_of(repeats, [&] { touch_pairs = find_touching_pairs(s.x, s.r, 0.0); });
  ContactSearchBuffers buffers;
  buffers.skin_over_radius = 0.0;  // a fresh search every call (no Verlet list)
  const double t_overlap =
      best_of(repeats, [&] { find_overlapping_pairs(s.x, s.r, buffers, overlap_pairs); });
  // The Verlet list (integrator/SEARCH.md): one rebuild (skin = r_max), then calls that
  // only filter the list (nothing moved). Same pairs.
  ContactSearchBuffers list;
  std::vector<IndexPair> list_pairs;
  const double t_rebuild = best_of(repeats, [&] {
    list.reset();
    find_overlapping_pairs(s.x, s.r, list, list_pairs);
  });
  const double t_reuse = best_of(repeats, [&] { find_overlapping_pairs(s.x, s.r, list, list_pairs); });
  const bool same_list = list_pairs == overlap_pairs;
  const bool same = old_pairs == touch_pairs;
  std::printf("widened grid (baseline)      %.4f s  %zu pairs\n", t_old, old_pairs.size());
  std::printf("find_touching_pairs          %.4f s  %zu pairs  (%s)\n", t_touch, touch_pairs.size(),
              same ? "same pairs" : "PAIRS DIFFER");
  std::printf("find_overlapping_pairs       %.4f s  %zu pairs\n", t_overlap, overlap_pairs.size());
  std::printf("Verlet list: rebuild         %.4f s  %zu candidates\n", t_rebuild, list.candidates.size());
  std::printf("Verlet list: reuse (filter)  %.4f s  %zu pairs  (%s)\n", t_reuse, list_pairs.size(),
              same_list ? "same pairs" : "PAIRS DIFFER");
  std::printf("ratio baseline / touching    %.1fx\n", t_old / t_touch);
  return same && same_list ? 0 : 1;
}
