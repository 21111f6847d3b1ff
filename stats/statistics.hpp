#pragma once
// The statistics behind the paper's tables and figures (conventions in stats/REPORT.md):
// mean +- standard error of per-cloud counts, Wilson score intervals, cumulative
// multiplicity fractions, cumulative distributions, the spin-diameter moving
// average and binary orbit classes.
#include <cstddef>
#include <optional>
#include <span>
#include <string>
#include <vector>

namespace cairn::stats {

// Mean and standard error of the mean, SE = s / sqrt(n), s^2 = sum (x - mean)^2 / (n - ddof):
// ddof = 1 the sample standard deviation (the default), ddof = 0 the population one.
// n = 0: mean undefined; n = 1: SE undefined (never 0) whatever ddof. Throws
// cairn::Error unless ddof is 0 or 1.
struct MeanWithError {
  std::size_t n = 0;
  std::optional<double> mean;
  std::optional<double> standard_error;
};
MeanWithError mean_and_standard_error(std::span<const double> values, int ddof = 1);

// The paper's Tables 2-3 "3-sigma standard errors" fit ddof = 0 in all 14 rows of
// Table 3 (ten are impossible with ddof = 1, e.g. counts (0, 0, 1) print 0.3 +- 0.8):
// use it when comparing with the paper (stats/REPORT.md).
inline constexpr int kPaperTableDdof = 0;
// One line for report.md: "population standard deviation (ddof = 0, the paper's)" or
// "sample standard deviation (ddof = 1)".
std::string ddof_description(int ddof);

// Wilson (1927) score interval for k successes in n trials at z standard deviations
// (Agresti & Coull 1998): centre (k + z^2/2)/(n + z^2), half-width
// z sqrt(n)/(n + z^2) sqrt(p(1-p) + z^2/(4n)). Clipped to [0, 1]; k = 0 gives low = 0
// and k = n gives high = 1 exactly. Throws cairn::Error for n = 0, k > n or z <= 0.
struct Interval {
  double low = 0.0;
  double high = 0.0;
};
Interval wilson_interval(std::size_t k, std::size_t n, double z);

// One member of a bound system: its particle count and mass. Aggregates with the same
// group >= 0 (a bouncing group, systems.csv `bouncing_groups`) are one member: their
// counts and masses add before any cut.
struct Member {
  long long n_particles = 0;
  double mass_kg = 0.0;
  int group = -1;
};

// A system reduced to what the multiplicity fractions need.
struct SystemPoint {
  double primary_mass_fraction = 0.0;  // m_primary / M_cloud
  std::size_t multiplicity = 0;        // members (1 = single)
};

// Mass cut: members with fewer than min_particles particles are removed from the
// system; the primary is the most massive member left. A system with no member
// left is dropped (nullopt).
std::optional<SystemPoint> prune_system(std::span<const Member> members, long long min_particles,
                                        double cloud_mass_kg);

// The paper's "binary members" of the period distributions (Sec. 3.6): every member at or
// above the cut of a system that keeps >= 2 members after the cut, so the third and later
// members of a triple count as members of a multiple system, not as singles. One flag
// per input entry (entries of one group share the group's flag).
std::vector<bool> multiple_system_members(std::span<const Member> members, long long min_particles);

// Cumulative MF = (B+T+Q+...)/(S+B+T+...) and HMF = (T+Q+...)/(S+B+T+...) over the
// systems with primary_mass_fraction >= threshold (inclusive). An empty tail gives
// undefined fractions (nullopt), never 0. Wilson intervals at `z`.
struct MultiplicityPoint {
  double threshold = 0.0;
  std::size_t n_systems = 0;
  std::size_t n_multiple = 0;   // multiplicity >= 2
  std::size_t n_high = 0;       // multiplicity >= 3
  std::optional<double> mf, hmf;
  std::optional<Interval> mf_interval, hmf_interval;
};
std::vector<MultiplicityPoint> cumulative_multiplicity(std::span<const SystemPoint> systems,
                                                       std::span<const double> thresholds, double z);
// The thresholds at which the cumulative curves step: the distinct primary mass
// fractions, in descending order.
std::vector<double> step_thresholds(std::span<const SystemPoint> systems);

// Cumulative count N(>= x) at each distinct value x, in descending order of x.
struct CountAtLeast {
  double value = 0.0;
  std::size_t n_at_least = 0;
};
std::vector<CountAtLeast> cumulative_count_at_least(std::span<const double> values);

// Empirical distribution at each distinct value x, ascending: fraction_at_most =
// #(v <= x)/n and fraction_above = #(v > x)/n.
struct CdfPoint {
  double value = 0.0;
  double fraction_at_most = 0.0;
  double fraction_above = 0.0;
};
std::vector<CdfPoint> empirical_cdf(std::span<const double> values);

// Moving average of y over the window x_c sigma <= x <= x_c / sigma (0 < sigma < 1),
// evaluated at each centre x_c. An empty window gives nullopt.
struct WindowMean {
  double centre = 0.0;
  std::size_t n_in_window = 0;
  std::optional<double> mean;
};
std::vector<WindowMean> moving_average_log_window(std::span<const double> x, std::span<const double> y,
                                                  std::span<const double> centres, double sigma);

// Binary orbit classes in a / R_Hill. Each class includes its lower bound:
// ultra-tight < tight_min <= tight < wide_min <= wide < ultra_wide_min <= ultra-wide.
enum class OrbitClass { ultra_tight, tight, wide, ultra_wide };
struct OrbitClassBounds {
  double tight_min = 0.03;
  double wide_min = 0.05;
  double ultra_wide_min = 0.07;
};
// Throws cairn::Error for a negative or NaN a/R_Hill.
OrbitClass orbit_class(double a_over_rhill, const OrbitClassBounds& bounds = {});
const char* orbit_class_name(OrbitClass c);  // "ultra-tight", "tight", "wide", "ultra-wide"
inline constexpr OrbitClass all_orbit_classes[] = {OrbitClass::ultra_tight, OrbitClass::tight,
                                                   OrbitClass::wide, OrbitClass::ultra_wide};

}  // namespace cairn::stats
