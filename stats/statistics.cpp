#include "stats/statistics.hpp"

#include <algorithm>
#include <cmath>
#include <functional>
#include <map>

#include "core/error.hpp"

namespace cairn::stats {

MeanWithError mean_and_standard_error(std::span<const double> values, int ddof) {
  if (ddof != 0 && ddof != 1) throw Error("standard error: ddof must be 0 or 1 (got " + std::to_string(ddof) + ")");
  MeanWithError out;
  out.n = values.size();
  if (values.empty()) return out;
  double sum = 0.0;
  for (double v : values) sum += v;
  const double mean = sum / static_cast<double>(values.size());
  out.mean = mean;
  if (values.size() < 2) return out;
  double sum_sq = 0.0;
  for (double v : values) sum_sq += (v - mean) * (v - mean);
  const double variance = sum_sq / static_cast<double>(values.size() - static_cast<std::size_t>(ddof));
  out.standard_error = std::sqrt(variance / static_cast<double>(values.size()));
  return out;
}

std::string ddof_description(int ddof) {
  if (ddof == kPaperTableDdof) return "population standard deviation (ddof = 0, the paper's convention)";
  return "sample standard deviation (ddof = " + std::to_string(ddof) + ")";
}

namespace {
// Members after merging groups: each group is one member with summed count and mass.
std::vector<Member> merge_groups(std::span<const Member> members) {
  std::vector<Member> out;
  std::map<int, std::size_t> slot;
  for (const Member& m : members) {
    if (m.group < 0) {
      out.push_back(m);
      continue;
    }
    auto [it, fresh] = slot.emplace(m.group, out.size());
    if (fresh) {
      out.push_back(m);
    } else {
      out[it->second].n_particles += m.n_particles;
      out[it->second].mass_kg += m.mass_kg;
    }
  }
  return out;
}
}  // namespace

std::vector<bool> multiple_system_members(std::span<const Member> members, long long min_particles) {
  const std::vector<Member> merged = merge_groups(members);
  std::size_t kept = 0;
  for (const Member& m : merged) kept += m.n_particles >= min_particles;
  std::map<int, long long> group_count;
  for (const Member& m : merged)
    if (m.group >= 0) group_count[m.group] = m.n_particles;
  std::vector<bool> out(members.size(), false);
  if (kept < 2) return out;
  for (std::size_t k = 0; k < members.size(); ++k) {
    const long long n = members[k].group >= 0 ? group_count[members[k].group] : members[k].n_particles;
    out[k] = n >= min_particles;
  }
  return out;
}

Interval wilson_interval(std::size_t k, std::size_t n, double z) {
  if (n == 0) throw Error("Wilson interval: n = 0 trials (a fraction of nothing is undefined)");
  if (k > n) throw Error("Wilson interval: k = " + std::to_string(k) + " exceeds n = " + std::to_string(n));
  if (!(z > 0.0)) throw Error("Wilson interval: z must be > 0");
  const double nd = static_cast<double>(n);
  const double p = static_cast<double>(k) / nd;
  const double z2 = z * z;
  // Wilson (1927); Agresti & Coull (1998) eq. 2.
  const double centre = (static_cast<double>(k) + z2 / 2.0) / (nd + z2);
  const double half = z * std::sqrt(nd) / (nd + z2) * std::sqrt(p * (1.0 - p) + z2 / (4.0 * nd));
  Interval out{std::max(0.0, centre - half), std::min(1.0, centre + half)};
  if (k == 0) out.low = 0.0;
  if (k == n) out.high = 1.0;
  return out;
}

std::optional<SystemPoint> prune_system(std::span<const Member> members, long long min_particles,
                                        double cloud_mass_kg) {
  if (!(cloud_mass_kg > 0.0)) throw Error("prune_system: cloud mass must be > 0");
  std::size_t kept = 0;
  double primary_mass = 0.0;
  for (const Member& m : merge_groups(members)) {
    if (m.n_particles < min_particles) continue;
    ++kept;
    primary_mass = std::max(primary_mass, m.mass_kg);
  }
  if (kept == 0) return std::nullopt;
  return SystemPoint{primary_mass / cloud_mass_kg, kept};
}

std::vector<MultiplicityPoint> cumulative_multiplicity(std::span<const SystemPoint> systems,
                                                       std::span<const double> thresholds, double z) {
  std::vector<MultiplicityPoint> out;
  out.reserve(thresholds.size());
  for (double x : thresholds) {
    MultiplicityPoint p;
    p.threshold = x;
    for (const SystemPoint& s : systems) {
      if (s.primary_mass_fraction < x) continue;  // inclusive threshold
      ++p.n_systems;
      if (s.multiplicity >= 2) ++p.n_multiple;
      if (s.multiplicity >= 3) ++p.n_high;
    }
    if (p.n_systems > 0) {
      const double n = static_cast<double>(p.n_systems);
      p.mf = static_cast<double>(p.n_multiple) / n;
      p.hmf = static_cast<double>(p.n_high) / n;
      p.mf_interval = wilson_interval(p.n_multiple, p.n_systems, z);
      p.hmf_interval = wilson_interval(p.n_high, p.n_systems, z);
    }
    out.push_back(p);
  }
  return out;
}

std::vector<double> step_thresholds(std::span<const SystemPoint> systems) {
  std::vector<double> x;
  for (const SystemPoint& s : systems) x.push_back(s.primary_mass_fraction);
  std::sort(x.begin(), x.end(), std::greater<>());
  x.erase(std::unique(x.begin(), x.end()), x.end());
  return x;
}

std::vector<CountAtLeast> cumulative_count_at_least(std::span<const double> values) {
  std::vector<double> sorted(values.begin(), values.end());
  std::sort(sorted.begin(), sorted.end(), std::greater<>());
  std::vector<CountAtLeast> out;
  for (std::size_t i = 0; i < sorted.size(); ++i) {
    if (i + 1 < sorted.size() && sorted[i + 1] == sorted[i]) continue;  // count ties together
    out.push_back({sorted[i], i + 1});
  }
  return out;
}

std::vector<CdfPoint> empirical_cdf(std::span<const double> values) {
  std::vector<double> sorted(values.begin(), values.end());
  std::sort(sorted.begin(), sorted.end());
  std::vector<CdfPoint> out;
  const double n = static_cast<double>(sorted.size());
  for (std::size_t i = 0; i < sorted.size(); ++i) {
    if (i + 1 < sorted.size() && sorted[i + 1] == sorted[i]) continue;
    const double at_most = static_cast<double>(i + 1) / n;
    out.push_back({sorted[i], at_most, static_cast<double>(sorted.size() - i - 1) / n});
  }
  return out;
}

std::vector<WindowMean> moving_average_log_window(std::span<const double> x, std::span<const double> y,
                                                  std::span<const double> centres, double sigma) {
  if (x.size() != y.size()) throw Error("moving average: x and y differ in length");
  if (!(sigma > 0.0 && sigma < 1.0)) throw Error("moving average: sigma must lie in (0, 1)");
  std::vector<WindowMean> out;
  out.reserve(centres.size());
  for (double c : centres) {
    WindowMean w;
    w.centre = c;
    double sum = 0.0;
    for (std::size_t i = 0; i < x.size(); ++i) {
      if (x[i] >= c * sigma && x[i] <= c / sigma) {  // Barnes et al., Fig. 11 caption
        sum += y[i];
        ++w.n_in_window;
      }
    }
    if (w.n_in_window > 0) w.mean = sum / static_cast<double>(w.n_in_window);
    out.push_back(w);
  }
  return out;
}

OrbitClass orbit_class(double a_over_rhill, const OrbitClassBounds& bounds) {
  if (!(a_over_rhill >= 0.0))
    throw Error("orbit class: a/R_Hill = " + std::to_string(a_over_rhill) + " (must be >= 0)");
  if (a_over_rhill < bounds.tight_min) return OrbitClass::ultra_tight;
  if (a_over_rhill < bounds.wide_min) return OrbitClass::tight;
  if (a_over_rhill < bounds.ultra_wide_min) return OrbitClass::wide;
  return OrbitClass::ultra_wide;
}

const char* orbit_class_name(OrbitClass c) {
  switch (c) {
    case OrbitClass::ultra_tight: return "ultra-tight";
    case OrbitClass::tight: return "tight";
    case OrbitClass::wide: return "wide";
    case OrbitClass::ultra_wide: return "ultra-wide";
  }
  return "?";
}

}  // namespace cairn::stats
