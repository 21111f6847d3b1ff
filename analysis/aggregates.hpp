#pragma once
// Contacts -> aggregates: particles whose spheres touch (within a tolerance) are
// linked, and the connected components of that contact graph are the aggregates.
// A planetesimal is an aggregate with at least min_particles particles.
#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "core/neighbours.hpp"
#include "core/particles.hpp"

namespace cairn {

struct AggregateParams {
  // Linked when |x_i - x_j| <= (r_i + r_j)(1 + contact_tolerance). Resting DEM contacts
  // overlap (gap < 0); the tolerance only catches hard-sphere files and round-off.
  double contact_tolerance = 1.0e-2;   // dimensionless, default 1e-2 (ANALYSIS.md A1)
  std::size_t min_particles = 10;      // planetesimal threshold (paper Sec. 3.2), default 10
};
// Throws cairn::Error naming the field for a negative or non-finite tolerance or min_particles = 0.
void validate(const AggregateParams& params);

// Aggregates numbered 0, 1, ... by decreasing mass, then decreasing particle count,
// then increasing smallest particle id: a pure function of the particle set, so the
// numbering does not depend on the order of the input arrays.
struct Aggregates {
  std::vector<std::uint32_t> aggregate_of;            // per particle (input index) -> aggregate id
  std::vector<std::vector<std::uint32_t>> members;    // per aggregate: input indices, by increasing particle id
  std::vector<double> mass_kg;                        // per aggregate, summed in particle-id order
  std::size_t size() const { return members.size(); }
};

// Contact pairs by the neighbour grid (core/neighbours.hpp), never O(N^2).
std::vector<IndexPair> contact_pairs(const Particles& particles, double contact_tolerance);

// Connected components of the graph with the given edges (Boost disjoint_sets).
// Throws cairn::Error for an edge index outside [0, N).
Aggregates group_aggregates(const Particles& particles, std::span<const IndexPair> pairs);

// contact_pairs + group_aggregates.
Aggregates find_aggregates(const Particles& particles, const AggregateParams& params);

// Number of aggregates with at least min_particles members (they are not contiguous
// in the numbering when particle masses differ).
std::size_t count_planetesimals(const Aggregates& aggregates, std::size_t min_particles);

}  // namespace cairn
