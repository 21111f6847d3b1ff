#pragma once
// Persistence across snapshots: a pair counts as bound when it is bound in each of the
// last K analysed snapshots (this one included), so a flyby that is bound at one
// snapshot is not a binary. Rules and the measured default K: ANALYSIS.md H6.
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <unordered_map>
#include <vector>

#include "analysis/hierarchy.hpp"

namespace cairn {

struct PersistenceParams {
  int required_snapshots = 3;  // K: bound in the last K analysed snapshots (measured: ANALYSIS.md H6)
};
// Throws cairn::Error unless required_snapshots >= 1.
void validate(const PersistenceParams& params);

// What one analysed snapshot tells later ones: which aggregate holds each particle, and
// which single-snapshot bound system (no persistence check) holds each aggregate.
struct BindingRecord {
  double time_s = 0.0;
  std::unordered_map<std::uint64_t, std::uint32_t> aggregate_of_particle;  // particle id -> aggregate id
  std::vector<int> system_of_aggregate;  // by aggregate id; -1 below the planetesimal threshold
};
// Throws cairn::Error for mismatched lengths or an aggregate id beyond system_of_aggregate.
BindingRecord make_binding_record(double time_s, std::span<const std::uint64_t> particle_id,
                                  std::span<const std::uint32_t> particle_aggregate,
                                  std::vector<int> system_of_aggregate);

// The aggregate of `record` that holds most of `particles` (ties: the lower id);
// nullopt when none of them is in the record.
std::optional<std::uint32_t> progenitor(const BindingRecord& record, std::span<const std::uint64_t> particles);

// Two bodies (given by their particle ids) were bound in `record` when their
// progenitors are two aggregates of one system; a bouncing pair also when they were
// one aggregate (touching then). A progenitor below the planetesimal threshold is unbound.
bool bound_in(const BindingRecord& record, std::span<const std::uint64_t> particles_x,
              std::span<const std::uint64_t> particles_y, bool bouncing);

// The veto build_hierarchy calls (HierarchyParams::history_check). `previous` are the
// earlier records, oldest first; only the last K - 1 are used. body_particles[k] are the
// particle ids of input body k. The check names the first snapshot time where the pair
// was not bound. `previous` must outlive the returned function.
PairHistoryCheck make_history_check(std::span<const BindingRecord> previous,
                                    std::vector<std::vector<std::uint64_t>> body_particles,
                                    const PersistenceParams& params);

// How many earlier snapshots a check uses: min(K - 1, n_previous).
std::size_t snapshots_checked(std::size_t n_previous, const PersistenceParams& params);
// One line for summary.csv and the report: "single-snapshot", "3 snapshots" or
// "2 of 3 snapshots" (fewer were analysed).
std::string persistence_basis(std::size_t n_previous, const PersistenceParams& params);

}  // namespace cairn
