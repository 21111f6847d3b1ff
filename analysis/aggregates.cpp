#include "analysis/aggregates.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <string>

#include <boost/pending/disjoint_sets.hpp>

#include "core/error.hpp"

namespace cairn {

void validate(const AggregateParams& params) {
  if (!std::isfinite(params.contact_tolerance) || params.contact_tolerance < 0.0)
    throw Error("contact_tolerance must be finite and >= 0 (got " +
                std::to_string(params.contact_tolerance) + ")");
  if (params.min_particles < 1) throw Error("min_particles must be >= 1 (got 0)");
}

std::vector<IndexPair> contact_pairs(const Particles& particles, double contact_tolerance) {
  return find_touching_pairs(particles.position_m, particles.radius_m, contact_tolerance);
}

Aggregates group_aggregates(const Particles& particles, std::span<const IndexPair> pairs) {
  const std::size_t n = particles.size();
  Aggregates out;
  out.aggregate_of.assign(n, 0);
  if (n == 0) return out;

  std::vector<std::size_t> rank(n, 0), parent(n, 0);
  boost::disjoint_sets<std::size_t*, std::size_t*> sets(rank.data(), parent.data());
  for (std::size_t i = 0; i < n; ++i) sets.make_set(i);
  for (const IndexPair& e : pairs) {
    if (e.first >= n || e.second >= n)
      throw Error("contact pair (" + std::to_string(e.first) + ", " + std::to_string(e.second) +
                  ") names a particle outside [0, " + std::to_string(n) + ")");
    sets.union_set(e.first, e.second);
  }

  // Particles in increasing id order, so each component's member list and mass sum
  // come out in id order whatever the input order.
  std::vector<std::uint32_t> by_id(n);
  std::iota(by_id.begin(), by_id.end(), 0u);
  std::sort(by_id.begin(), by_id.end(), [&](std::uint32_t a, std::uint32_t b) {
    return particles.id[a] < particles.id[b];
  });
  std::vector<std::int64_t> slot_of_root(n, -1);
  std::vector<std::vector<std::uint32_t>> groups;
  for (std::uint32_t i : by_id) {
    const std::size_t root = sets.find_set(i);
    if (slot_of_root[root] < 0) {
      slot_of_root[root] = static_cast<std::int64_t>(groups.size());
      groups.emplace_back();
    }
    groups[static_cast<std::size_t>(slot_of_root[root])].push_back(i);
  }
  std::vector<double> mass(groups.size(), 0.0);
  for (std::size_t g = 0; g < groups.size(); ++g)
    for (std::uint32_t i : groups[g]) mass[g] += particles.mass_kg[i];

  // groups are already ordered by smallest particle id (first member); rank them.
  std::vector<std::size_t> order(groups.size());
  std::iota(order.begin(), order.end(), std::size_t{0});
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
    if (mass[a] != mass[b]) return mass[a] > mass[b];
    return groups[a].size() > groups[b].size();
  });
  out.members.resize(groups.size());
  out.mass_kg.resize(groups.size());
  for (std::size_t k = 0; k < order.size(); ++k) {
    out.members[k] = std::move(groups[order[k]]);
    out.mass_kg[k] = mass[order[k]];
    for (std::uint32_t i : out.members[k]) out.aggregate_of[i] = static_cast<std::uint32_t>(k);
  }
  return out;
}

Aggregates find_aggregates(const Particles& particles, const AggregateParams& params) {
  validate(params);
  const std::vector<IndexPair> pairs = contact_pairs(particles, params.contact_tolerance);
  return group_aggregates(particles, pairs);
}

std::size_t count_planetesimals(const Aggregates& aggregates, std::size_t min_particles) {
  return static_cast<std::size_t>(std::count_if(
      aggregates.members.begin(), aggregates.members.end(),
      [&](const std::vector<std::uint32_t>& m) { return m.size() >= min_particles; }));
}

}  // namespace cairn
