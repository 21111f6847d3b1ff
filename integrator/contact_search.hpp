#pragma once
// Overlap search for the contact solver: core's neighbour search (core/neighbours.hpp)
// with strict overlap (|x_i - x_j| < r_i + r_j), threaded over particles, each pair
// once, output sorted by (i, j) and independent of the thread count. Its oracle in the
// tests is find_overlapping_pairs_brute.
#include <span>
#include <vector>

#include "core/neighbours.hpp"
#include "core/particles.hpp"

namespace cairn {

// Reusable buffers so a step allocates nothing once warmed up.
using ContactSearchBuffers = NeighbourSearchBuffers;

// Every pair (i < j) with |x_i - x_j| < r_i + r_j, sorted by (i, j).
void find_overlapping_pairs(std::span<const Vec3> position_m, std::span<const double> radius_m,
                            ContactSearchBuffers& buffers, std::vector<IndexPair>& pairs_out);

// O(N^2) oracle with the same contract.
std::vector<IndexPair> find_overlapping_pairs_brute(std::span<const Vec3> position_m,
                                                    std::span<const double> radius_m);

}  // namespace cairn
