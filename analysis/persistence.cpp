#include "analysis/persistence.hpp"

#include <cstdio>
#include <map>

#include "core/error.hpp"

namespace cairn {

void validate(const PersistenceParams& p) {
  if (p.required_snapshots < 1)
    throw Error("persistence required_snapshots must be >= 1 (got " + std::to_string(p.required_snapshots) + ")");
}

BindingRecord make_binding_record(double time_s, std::span<const std::uint64_t> particle_id,
                                  std::span<const std::uint32_t> particle_aggregate,
                                  std::vector<int> system_of_aggregate) {
  if (particle_id.size() != particle_aggregate.size())
    throw Error("binding record: particle ids and aggregate ids differ in length");
  BindingRecord r;
  r.time_s = time_s;
  r.aggregate_of_particle.reserve(particle_id.size());
  for (std::size_t i = 0; i < particle_id.size(); ++i) {
    if (particle_aggregate[i] >= system_of_aggregate.size())
      throw Error("binding record: particle " + std::to_string(particle_id[i]) + " has aggregate " +
                  std::to_string(particle_aggregate[i]) + " beyond the " +
                  std::to_string(system_of_aggregate.size()) + " aggregates");
    r.aggregate_of_particle.emplace(particle_id[i], particle_aggregate[i]);
  }
  r.system_of_aggregate = std::move(system_of_aggregate);
  return r;
}

std::optional<std::uint32_t> progenitor(const BindingRecord& record, std::span<const std::uint64_t> particles) {
  std::map<std::uint32_t, std::size_t> count;  // ordered: ties go to the lower aggregate id
  for (std::uint64_t id : particles) {
    auto it = record.aggregate_of_particle.find(id);
    if (it != record.aggregate_of_particle.end()) ++count[it->second];
  }
  std::optional<std::uint32_t> best;
  std::size_t most = 0;
  for (const auto& [agg, n] : count)
    if (n > most) {
      most = n;
      best = agg;
    }
  return best;
}

bool bound_in(const BindingRecord& record, std::span<const std::uint64_t> x, std::span<const std::uint64_t> y,
              bool bouncing) {
  const auto px = progenitor(record, x), py = progenitor(record, y);
  if (!px || !py) return false;
  if (*px == *py) return bouncing;  // one aggregate then: touching, which a bouncing pair may be
  const int sx = record.system_of_aggregate[*px], sy = record.system_of_aggregate[*py];
  return sx >= 0 && sx == sy;
}

std::size_t snapshots_checked(std::size_t n_previous, const PersistenceParams& params) {
  validate(params);
  return std::min<std::size_t>(n_previous, static_cast<std::size_t>(params.required_snapshots - 1));
}

PairHistoryCheck make_history_check(std::span<const BindingRecord> previous,
                                    std::vector<std::vector<std::uint64_t>> body_particles,
                                    const PersistenceParams& params) {
  const std::size_t n = snapshots_checked(previous.size(), params);
  const std::span<const BindingRecord> used = previous.subspan(previous.size() - n);
  return [used, particles = std::move(body_particles)](std::uint32_t a, std::uint32_t b,
                                                       bool bouncing) -> std::optional<std::string> {
    if (a >= particles.size() || b >= particles.size())
      throw Error("history check: body index beyond the body list");
    for (std::size_t k = used.size(); k-- > 0;) {  // newest first: the usual break is recent
      if (!bound_in(used[k], particles[a], particles[b], bouncing)) {
        char buf[96];
        std::snprintf(buf, sizeof buf, "not bound at t = %.6g s (%zu of %zu earlier snapshots checked)",
                      used[k].time_s, used.size() - k, used.size());
        return std::string(buf);
      }
    }
    return std::nullopt;
  };
}

std::string persistence_basis(std::size_t n_previous, const PersistenceParams& params) {
  const std::size_t used = snapshots_checked(n_previous, params);
  if (used == 0) return "single-snapshot";
  const std::string have = std::to_string(used + 1);
  if (used + 1 == static_cast<std::size_t>(params.required_snapshots)) return have + " snapshots";
  return have + " of " + std::to_string(params.required_snapshots) + " snapshots";
}

}  // namespace cairn
