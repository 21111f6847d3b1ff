#pragma once
// Pairs of spheres in contact, found with a uniform cell grid in O(N) for
// similar radii: used by the contact search and by the aggregate finder.
#include <cstdint>
#include <span>
#include <utility>
#include <vector>

#include "core/particles.hpp"

namespace cairn {

using IndexPair = std::pair<std::uint32_t, std::uint32_t>;

// Every pair (i < j) with |x_i - x_j| <= (r_i + r_j)(1 + tolerance), sorted by
// (i, j). Each pair once; deterministic; independent of the thread count.
std::vector<IndexPair> find_touching_pairs(std::span<const Vec3> position_m,
                                           std::span<const double> radius_m,
                                           double tolerance = 0.0);

// O(N^2) oracle with the same contract (tests, --check).
std::vector<IndexPair> find_touching_pairs_brute(std::span<const Vec3> position_m,
                                                 std::span<const double> radius_m,
                                                 double tolerance = 0.0);

}  // namespace cairn
