#pragma once
// Overlap search for the contact solver: a Verlet neighbour list with a skin, reused
// across steps, over core's neighbour search (core/neighbours.hpp). Every call returns
// exactly the pairs (i < j) with |x_i - x_j| < r_i + r_j, sorted by (i, j), each pair
// once, independent of the thread count and of the list's state (the oracle in the tests
// is find_overlapping_pairs_brute). Criterion, derivation and cost: integrator/SEARCH.md.
#include <cstdint>
#include <span>
#include <vector>

#include "core/neighbours.hpp"
#include "core/particles.hpp"

namespace cairn {

// Default skin as a multiple of the largest radius (SEARCH.md sec. 3: s = r_max minimises
// the rebuild cost per step of a dense pack; a sparse cloud gains from any s > 0).
inline constexpr double kDefaultSkinOverRadius = 1.0;

// The list and reusable buffers, so a step allocates nothing once warmed up. A default
// object reuses its list; skin_over_radius = 0 makes every call a fresh search.
struct ContactSearchBuffers {
  double skin_over_radius = kDefaultSkinOverRadius;  // skin s = this * the largest radius
  NeighbourSearchBuffers grid;
  std::vector<IndexPair> candidates;    // pairs with |x0_i - x0_j| < r_i + r_j + s, sorted
  std::vector<Vec3> reference_m;        // positions x0 at the last rebuild
  std::vector<double> reference_radius_m;
  double skin_m = 0.0;                  // s of the current list
  double allowed_m = 0.0;               // rebuild once d_1 + d_2 exceeds this (s less rounding)
  std::uint64_t searches = 0, rebuilds = 0;  // calls, and calls that rebuilt the list
  std::vector<std::vector<IndexPair>> per_thread;
  // Forget the list: the next call rebuilds it.
  void reset() { reference_m.clear(); }
};

// Every pair (i < j) with |x_i - x_j| < r_i + r_j, sorted by (i, j). Rebuilds the list
// when the two largest displacements since the last rebuild add up to more than the skin
// (or the particle count or a radius changed); else filters the list. Replaces pairs_out.
void find_overlapping_pairs(std::span<const Vec3> position_m, std::span<const double> radius_m,
                            ContactSearchBuffers& buffers, std::vector<IndexPair>& pairs_out);

// The list alone: afterwards buffers.candidates holds every pair (i < j) with
// |x_i - x_j| < r_i + r_j, and others, sorted by (i, j). Returns whether it was rebuilt
// (only then can it have changed). For callers that filter with their own test.
bool update_pair_candidates(std::span<const Vec3> position_m, std::span<const double> radius_m,
                            ContactSearchBuffers& buffers);

// O(N^2) oracle with the same contract.
std::vector<IndexPair> find_overlapping_pairs_brute(std::span<const Vec3> position_m,
                                                    std::span<const double> radius_m);

}  // namespace cairn
