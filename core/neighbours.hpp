#pragma once
// Pairs of spheres within reach of each other, found with a uniform cell grid in
// O(N) for similar radii: the one neighbour search, used by the contact search
// (integrator/contact_search.hpp, strict overlap) and by the aggregate finder
// (touching within a tolerance). Compact sets use a dense grid; extended sets
// (escapers far from an aggregate) hash the same cells, so an aggregate is never
// piled into one widened cell.
#include <cstdint>
#include <span>
#include <utility>
#include <vector>

#include "core/particles.hpp"

namespace cairn {

using IndexPair = std::pair<std::uint32_t, std::uint32_t>;

// Which pairs count: |x_i - x_j| < reach (Overlap) or <= reach (Touching), with
// reach = (r_i + r_j)(1 + tolerance).
enum class PairReach { overlap, touching };

// Reusable buffers so a caller that searches every step allocates nothing once warmed up.
struct NeighbourSearchBuffers {
  std::vector<std::uint32_t> cell_of, cell_start, fill, members;
  std::vector<std::int64_t> coords;  // integer cell coordinates, 3 per particle
  std::vector<Vec3> sorted_x;
  std::vector<double> sorted_r;
  std::vector<std::vector<IndexPair>> per_thread;
};

// Every pair (i < j) within reach, sorted by (i, j), each pair once; threaded over
// particles for large sets, independent of the thread count. Replaces pairs_out.
void find_pairs_within(std::span<const Vec3> position_m, std::span<const double> radius_m,
                       PairReach reach, double tolerance, NeighbourSearchBuffers& buffers,
                       std::vector<IndexPair>& pairs_out);

// O(N^2) oracle with the same contract (tests, --check).
std::vector<IndexPair> find_pairs_within_brute(std::span<const Vec3> position_m,
                                               std::span<const double> radius_m, PairReach reach,
                                               double tolerance);

// Every pair (i < j) with |x_i - x_j| < r_i + r_j + skin_m (skin_m >= 0), sorted by (i, j),
// each pair once, independent of the thread count: the candidates of a Verlet neighbour
// list (integrator/contact_search.hpp). skin_m = 0 gives find_pairs_within's overlaps.
void find_pairs_within_skin(std::span<const Vec3> position_m, std::span<const double> radius_m,
                            double skin_m, NeighbourSearchBuffers& buffers,
                            std::vector<IndexPair>& pairs_out);

// O(N^2) oracle with the same contract.
std::vector<IndexPair> find_pairs_within_skin_brute(std::span<const Vec3> position_m,
                                                    std::span<const double> radius_m, double skin_m);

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
