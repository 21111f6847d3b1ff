#pragma once
// Overlap search for the contact solver: a uniform cell grid, threaded over
// particles, each pair once, output sorted by (i, j) and independent of the
// thread count. Same contract as core's find_touching_pairs_brute with strict
// overlap (|x_i - x_j| < r_i + r_j), which is its oracle in the tests.
#include <cstdint>
#include <span>
#include <vector>

#include "core/neighbours.hpp"
#include "core/particles.hpp"

namespace cairn {

// Reusable buffers so a step allocates nothing once warmed up.
struct ContactSearchBuffers {
  std::vector<std::uint32_t> cell_of, cell_start, fill, members;
  std::vector<std::int64_t> coords;  // integer cell coordinates, 3 per particle
  std::vector<Vec3> sorted_x;
  std::vector<double> sorted_r;
  std::vector<std::vector<IndexPair>> per_thread;
};

// Every pair (i < j) with |x_i - x_j| < r_i + r_j, sorted by (i, j).
void find_overlapping_pairs(std::span<const Vec3> position_m, std::span<const double> radius_m,
                            ContactSearchBuffers& buffers, std::vector<IndexPair>& pairs_out);

// O(N^2) oracle with the same contract.
std::vector<IndexPair> find_overlapping_pairs_brute(std::span<const Vec3> position_m,
                                                    std::span<const double> radius_m);

}  // namespace cairn
