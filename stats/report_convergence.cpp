// Report section "Convergence" (stats/REPORT.md "Convergence"): for each ladder axis that
// varies within a suite label (N, steps per collision, theta), the headline outcomes per
// point with their seed scatter and the wall time each point cost, and for the N ladder a
// weighted least-squares extrapolation in 1/N to the reference N (1e5, the paper's) where
// the points justify one.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <set>
#include <tuple>

#include <Eigen/Dense>
#include <gsl/gsl_cdf.h>

#include "core/scene.hpp"
#include "stats/report_sections.hpp"

namespace cairn::stats::report_detail {

namespace {

namespace fs = std::filesystem;

// Markdown cells: 3 significant digits; whole numbers (N, counts of points) in full.
std::string short_num(double v) {
  char b[64];
  if (v == std::floor(v) && std::abs(v) < 1e9)
    std::snprintf(b, sizeof b, "%.0f", v);
  else
    std::snprintf(b, sizeof b, "%.3g", v);
  return b;
}

constexpr double kAbsent = -1.0;
std::string coordinate(double v) { return v == kAbsent ? std::string() : num(v); }

// The ladder coordinates of one run, from its scene.toml through the scene parser.
struct LadderPoint {
  std::string suite;
  // kAbsent when the scene has no such section (not NaN: the map key needs an ordering).
  double n_particles = kAbsent;
  double steps_per_collision = kAbsent;
  double theta = kAbsent;
  auto tie() const { return std::tie(suite, n_particles, steps_per_collision, theta); }
  bool operator<(const LadderPoint& o) const { return tie() < o.tie(); }
};

struct Axis {
  const char* name;                // the `axis` column
  double LadderPoint::*member;
};
constexpr Axis kAxes[] = {{"n_particles", &LadderPoint::n_particles},
                          {"steps_per_collision", &LadderPoint::steps_per_collision},
                          {"theta", &LadderPoint::theta}};

LadderPoint ladder_point(const RunData& r) {
  const Scene s = parse_scene_file((fs::path(r.directory) / "scene.toml").string());
  LadderPoint p;
  p.suite = r.suite_label;
  if (s.cloud) p.n_particles = static_cast<double>(s.cloud->n_particles);
  if (s.contacts) p.steps_per_collision = s.contacts->steps_per_collision;
  if (s.gravity) p.theta = s.gravity->theta;
  return p;
}

// Fixed masses in units of the reference resolution's particle (M_cloud / N_ref): the
// paper's 10- and 100-particle bodies at every N.
constexpr double kSmallBodyReferenceParticles = 10.0, kLargeBodyReferenceParticles = 100.0;
// Resolved at every N of data/suites/ladder.toml (5 particles at N = 500, 10 at N = 1000).
constexpr double kResolvedBodyReferenceParticles = 1000.0;
double reference_particle_mass_kg(const RunData& r) { return r.cloud_mass_kg / CloudParams{}.reference_n_particles; }

const AggregateRow* largest_aggregate(const RunData& r) {
  const AggregateRow* best = nullptr;
  for (const auto& a : r.aggregates)
    if (!best || a.mass_kg > best->mass_kg) best = &a;
  return best;
}

double count_above(const RunData& r, double mass_kg) {
  return static_cast<double>(std::count_if(r.aggregates.begin(), r.aggregates.end(),
                                           [&](const AggregateRow& a) { return a.mass_kg >= mass_kg; }));
}

// Distinct systems holding a non-bouncing binary whose lighter member is >= mass_kg.
double binaries_above(const RunData& r, double mass_kg) {
  std::set<long long> systems;
  for (const auto& b : r.binaries)
    if (!b.bouncing && std::min(b.m1_kg, b.m2_kg) >= mass_kg) systems.insert(b.system_id);
  return static_cast<double>(systems.size());
}

// Bodies, and systems with a binary, of at least `reference_particles` reference particles.
template <double reference_particles>
std::optional<double> bodies_above(const RunData& r) {
  return count_above(r, reference_particles * reference_particle_mass_kg(r));
}
template <double reference_particles>
std::optional<double> binaries_above(const RunData& r) {
  return binaries_above(r, reference_particles * reference_particle_mass_kg(r));
}

struct Outcome {
  const char* name;     // the `outcome` column
  const char* label;    // report.md column
  std::optional<double> (*of)(const RunData&);
};

const Outcome kOutcomes[] = {
    {"largest_mass_fraction", "M_largest / M_cloud",
     [](const RunData& r) -> std::optional<double> {
       const AggregateRow* a = largest_aggregate(r);
       return a ? a->mass_kg / r.cloud_mass_kg : 0.0;
     }},
    {"n_above_10_reference_particles", "bodies ≥ 10 m_ref", bodies_above<kSmallBodyReferenceParticles>},
    {"n_above_100_reference_particles", "bodies ≥ 100 m_ref", bodies_above<kLargeBodyReferenceParticles>},
    {"n_above_1000_reference_particles", "bodies ≥ 1000 m_ref", bodies_above<kResolvedBodyReferenceParticles>},
    {"binaries_above_10_reference_particles", "binaries, m2 ≥ 10 m_ref", binaries_above<kSmallBodyReferenceParticles>},
    {"largest_period_h", "period of the largest (h)",
     [](const RunData& r) -> std::optional<double> {
       const AggregateRow* a = largest_aggregate(r);
       if (!a || !a->period_h || !(*a->period_h > 0.0)) return std::nullopt;
       return *a->period_h;
     }},
    {"peak_overlap_fraction", "peak overlap / r",
     [](const RunData& r) -> std::optional<double> {
       return r.accuracy ? r.accuracy->max_overlap_fraction : std::nullopt;
     }},
};

// Mean, sample standard deviation (ddof = 1) and SE of the values a point's runs give.
struct PointStat {
  std::size_t n = 0;
  std::optional<double> mean, sd, se;
};
PointStat point_stat(const std::vector<double>& v) {
  PointStat s;
  const MeanWithError m = mean_and_standard_error(v);
  s.n = m.n;
  s.mean = m.mean;
  s.se = m.standard_error;
  if (m.standard_error) s.sd = *m.standard_error * std::sqrt(static_cast<double>(m.n));
  return s;
}

struct Extrapolation {
  bool justified = false;
  std::string reason;                     // why not, or how
  std::optional<double> value, uncertainty, slope, chi2_per_dof;
};

// Below this chi^2 probability the 1/N line is rejected as a model of the ladder.
constexpr double kMinFitProbability = 0.01;

// Weighted least squares y = a + b / N on the point means (weights 1 / SE^2; a zero SE
// takes the smallest positive one, all zero: equal weights), evaluated at N_ref with the
// standard error from the parameter covariance (X^T W X)^-1 (e.g. Press et al., Numerical
// Recipes sec. 15.2). Not justified with fewer than 3 points, an undefined scatter, a
// non-monotone sequence, a seed scatter larger than the change over the ladder, or a fit
// whose chi^2 probability is below kMinFitProbability (ibid. sec. 15.1).
Extrapolation extrapolate(const std::vector<std::pair<double, PointStat>>& by_n, double n_ref) {
  Extrapolation e;
  if (by_n.size() < 3) {
    e.reason = "not justified: fewer than 3 resolutions";
    return e;
  }
  double sign = 0.0, largest_sd = 0.0;
  for (std::size_t i = 0; i < by_n.size(); ++i) {
    const PointStat& s = by_n[i].second;
    if (!s.mean || !s.sd) {
      e.reason = "not justified: a point has no seed scatter (fewer than 2 runs with a value)";
      return e;
    }
    largest_sd = std::max(largest_sd, *s.sd);
    if (i == 0) continue;
    const double d = *s.mean - *by_n[i - 1].second.mean;
    const double step_sign = d > 0.0 ? 1.0 : (d < 0.0 ? -1.0 : 0.0);
    if (step_sign == 0.0 || (sign != 0.0 && step_sign != sign)) {
      e.reason = "not justified: not monotone in 1/N";
      return e;
    }
    sign = step_sign;
  }
  const double trend = std::abs(*by_n.back().second.mean - *by_n.front().second.mean);
  if (largest_sd > trend) {
    e.reason = "not justified: the seed scatter (sd " + short_num(largest_sd) +
               ") exceeds the change over the ladder (" + short_num(trend) + ")";
    return e;
  }
  double smallest_se = 0.0;
  for (const auto& [n, s] : by_n)
    if (*s.se > 0.0 && (smallest_se == 0.0 || *s.se < smallest_se)) smallest_se = *s.se;
  const Eigen::Index m = static_cast<Eigen::Index>(by_n.size());
  Eigen::MatrixXd x(m, 2);
  Eigen::VectorXd y(m), w(m);
  for (Eigen::Index i = 0; i < m; ++i) {
    const auto& [n, s] = by_n[static_cast<std::size_t>(i)];
    x(i, 0) = 1.0;
    x(i, 1) = 1.0 / n;
    y(i) = *s.mean;
    const double sigma = *s.se > 0.0 ? *s.se : (smallest_se > 0.0 ? smallest_se : 1.0);
    w(i) = 1.0 / (sigma * sigma);
  }
  const Eigen::Matrix2d normal = x.transpose() * w.asDiagonal() * x;
  const Eigen::Matrix2d cov = normal.inverse();
  const Eigen::Vector2d coef = cov * (x.transpose() * w.asDiagonal() * y);
  const Eigen::Vector2d at(1.0, 1.0 / n_ref);
  const Eigen::VectorXd resid = y - x * coef;
  const double chi2 = resid.dot(w.asDiagonal() * resid), dof = static_cast<double>(m - 2);
  e.chi2_per_dof = chi2 / dof;
  // Goodness of fit: the probability of a chi^2 this large were the points scattered about
  // a line in 1/N by their SEs alone (chi^2 distribution with m - 2 degrees of freedom).
  const double p_fit = gsl_cdf_chisq_Q(chi2, dof);
  const std::string fit_text = "chi²/dof = " + short_num(chi2 / dof) + ", p = " + short_num(p_fit);
  if (p_fit < kMinFitProbability) {
    e.reason = "not justified: the points are not on a line in 1/N within their seed errors (" + fit_text + ")";
    return e;
  }
  e.justified = true;
  e.value = at.dot(coef);
  e.uncertainty = std::sqrt(at.dot(cov * at));
  e.slope = coef(1);
  e.reason = "weighted least squares in 1/N over " + std::to_string(m) + " resolutions (" + fit_text + ")";
  return e;
}

std::string mean_sd(const PointStat& s) {
  if (!s.mean) return "–";
  std::string out = short_num(*s.mean);
  if (s.sd) out += " ± " + short_num(*s.sd);
  return out;
}

using RunsByPoint = std::map<LadderPoint, std::vector<const RunData*>>;

struct ConvergenceRows {
  std::vector<Row> table, figure, extrapolation;
};

// Per point of a ladder: each outcome's statistics over the point's runs, and the wall time
// per run and in all (where the runs' diagnostics have it).
struct PointOutcomes {
  std::map<LadderPoint, std::vector<PointStat>> stats;
  std::map<LadderPoint, std::optional<double>> wall_mean, wall_total;
};

PointOutcomes point_outcomes(const std::vector<LadderPoint>& pts, const RunsByPoint& points) {
  PointOutcomes out;
  for (const auto& p : pts) {
    const auto& runs = points.at(p);
    for (const Outcome& o : kOutcomes) {
      std::vector<double> v;
      for (const auto* r : runs)
        if (const auto x = o.of(*r)) v.push_back(*x);
      out.stats[p].push_back(point_stat(v));
    }
    std::vector<double> walls;
    for (const auto* r : runs)
      if (r->accuracy && r->accuracy->wall_s) walls.push_back(*r->accuracy->wall_s);
    if (!walls.empty()) {
      double total = 0.0;
      for (double x : walls) total += x;
      out.wall_total[p] = total;
      out.wall_mean[p] = total / static_cast<double>(walls.size());
    }
  }
  return out;
}

// The extrapolation of every outcome along an N ladder, with its rows appended.
std::vector<Extrapolation> extrapolations(const std::string& suite, const std::vector<LadderPoint>& pts,
                                          PointOutcomes& o, double n_ref, ConvergenceRows& rows) {
  std::vector<Extrapolation> out(std::size(kOutcomes));
  for (std::size_t k = 0; k < std::size(kOutcomes); ++k) {
    std::vector<std::pair<double, PointStat>> by_n;
    for (const auto& p : pts)
      if (p.n_particles != kAbsent) by_n.push_back({p.n_particles, o.stats[p][k]});
    std::sort(by_n.begin(), by_n.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
    out[k] = extrapolate(by_n, n_ref);
    const Extrapolation& e = out[k];
    rows.extrapolation.push_back({suite, kOutcomes[k].name, std::to_string(by_n.size()), e.justified ? "1" : "0",
                                  num(n_ref), num(e.value), num(e.uncertainty), num(e.slope), num(e.chi2_per_dof),
                                  e.reason});
  }
  return out;
}

// One suite's ladder along the `varying` axes: its rows appended, its report.md text returned.
std::string ladder_section(const std::string& suite, const std::vector<LadderPoint>& pts,
                           const std::vector<const Axis*>& varying, const RunsByPoint& points, double n_ref,
                           ConvergenceRows& rows) {
  std::string axis_name;
  for (const auto* a : varying) axis_name += (axis_name.empty() ? "" : "+") + std::string(a->name);
  const bool n_ladder = varying.size() == 1 && varying.front()->member == &LadderPoint::n_particles;
  PointOutcomes o = point_outcomes(pts, points);
  // Extrapolations (the N ladder only).
  const std::vector<Extrapolation> extrapolated =
      n_ladder ? extrapolations(suite, pts, o, n_ref, rows) : std::vector<Extrapolation>(std::size(kOutcomes));

  std::set<std::size_t> seeds;
  std::set<double> resolutions;
  Row md_header = {std::string(axis_name), "runs"};
  for (const Outcome& out : kOutcomes) md_header.push_back(out.label);
  md_header.push_back("wall time per run (s)");
  std::vector<Row> md_rows;
  for (const auto& p : pts) {
    const auto& runs = points.at(p);
    seeds.insert(runs.size());
    if (p.n_particles != kAbsent) resolutions.insert(p.n_particles);
    std::string x_label;
    for (const auto* a : varying) x_label += (x_label.empty() ? "" : ", ") + short_num(p.*a->member);
    Row md_row = {x_label, std::to_string(runs.size())};
    for (std::size_t k = 0; k < std::size(kOutcomes); ++k) {
      const PointStat& s = o.stats[p][k];
      std::optional<double> distance;
      if (n_ladder && extrapolated[k].value && s.mean) distance = *s.mean - *extrapolated[k].value;
      rows.table.push_back({suite, axis_name, coordinate(p.n_particles), coordinate(p.steps_per_collision),
                            coordinate(p.theta), std::to_string(runs.size()), kOutcomes[k].name,
                            std::to_string(s.n), num(s.mean), num(s.sd), num(s.se), num(o.wall_mean[p]),
                            num(o.wall_total[p]), num(distance)});
      rows.figure.push_back({suite, axis_name, num(p.*varying.front()->member), coordinate(p.n_particles),
                             coordinate(p.steps_per_collision), coordinate(p.theta), std::to_string(runs.size()),
                             kOutcomes[k].name, num(s.mean), num(s.sd), num(o.wall_mean[p])});
      md_row.push_back(mean_sd(s));
    }
    md_row.push_back(o.wall_mean[p] ? fixed(o.wall_mean[p], 1) : "–");
    md_rows.push_back(md_row);
  }
  std::string seed_text, res_text;
  for (std::size_t n : seeds) seed_text += (seed_text.empty() ? "" : "/") + std::to_string(n);
  for (double n : resolutions) res_text += (res_text.empty() ? "" : ", ") + short_num(n);
  if (res_text.empty()) res_text = "from snapshots (no [cloud])";
  std::string md = "### Suite " + suite + ": " + axis_name + " ladder\n\n";
  md += "Resolution N = " + res_text + "; " + seed_text + " runs (seeds) per point.\n\n";
  md += markdown_table(md_header, md_rows) + "\n";
  if (n_ladder) {
    std::vector<Row> ext_md;
    for (std::size_t k = 0; k < std::size(kOutcomes); ++k) {
      const Extrapolation& e = extrapolated[k];
      ext_md.push_back({kOutcomes[k].label,
                        e.justified ? short_num(*e.value) + " ± " + short_num(*e.uncertainty) : "–", e.reason});
    }
    md += "Extrapolation to N = " + short_num(n_ref) + " (from " + std::to_string(pts.size()) + " resolutions, " +
          seed_text + " seeds each):\n\n";
    md += markdown_table({"outcome", "at N = " + short_num(n_ref), "basis"}, ext_md) + "\n";
  }
  return md;
}

}  // namespace

void write_convergence(ReportContext& c) {
  const double n_ref = CloudParams{}.reference_n_particles;
  RunsByPoint points;
  for (const auto* r : c.runs) points[ladder_point(*r)].push_back(r);
  std::map<std::string, std::vector<LadderPoint>> by_suite;
  for (const auto& [p, _] : points) by_suite[p.suite].push_back(p);

  const Row table_header = {"suite", "axis", "n_particles", "steps_per_collision", "theta", "n_runs", "outcome",
                            "n_values", "mean", "sd", "se", "wall_s_mean", "wall_s_total", "minus_extrapolated"};
  const Row figure_header = {"suite", "axis", "x", "n_particles", "steps_per_collision", "theta", "n_runs",
                             "outcome", "mean", "sd", "wall_s_mean"};
  const Row extrapolation_header = {"suite", "outcome", "n_points", "justified", "reference_n_particles",
                                    "value", "uncertainty", "slope_per_inverse_n", "chi2_per_dof", "reason"};
  ConvergenceRows rows;
  std::string md = "## Convergence\n\n";
  md += "Each ladder (a suite label whose runs differ in N, steps per collision or θ) with the headline outcomes "
        "per point: mean ± seed standard deviation (ddof = 1) over the point's runs, and the mean wall time per "
        "run (`diagnostics.csv` wall_s). Fixed masses are in units of the reference particle m_ref = M_cloud / " +
        short_num(n_ref) +
        " (the paper's), the same bodies at every N. Where the N ladder is monotone in 1/N, a weighted least-squares "
        "line in 1/N (weights 1/SE²) gives the value at N = " +
        short_num(n_ref) +
        " with its standard error; otherwise the table says why none is justified. Tables 2–5 above come from the "
        "resolutions listed under \"Resolution behind every number\"; this section says how far such numbers move "
        "with N. Data: `tables/convergence.csv`, `tables/convergence_extrapolation.csv`, "
        "`figures/fig_convergence.csv`.\n\n";
  bool any = false;
  for (const auto& [suite, pts] : by_suite) {
    std::vector<const Axis*> varying;
    for (const Axis& a : kAxes) {
      std::set<double> values;
      for (const auto& p : pts)
        if (p.*a.member != kAbsent) values.insert(p.*a.member);
      if (values.size() > 1) varying.push_back(&a);
    }
    if (varying.empty()) continue;
    any = true;
    md += ladder_section(suite, pts, varying, points, n_ref, rows);
  }
  if (!any)
    md += "No ladder in this suite: no suite label has runs that differ in N, steps per collision or θ, so "
          "nothing here says how far the numbers are from converged (data/suites/ladder.toml is one).\n\n";
  c.csv("tables/convergence.csv", table_header, rows.table);
  c.csv("tables/convergence_extrapolation.csv", extrapolation_header, rows.extrapolation);
  c.csv("figures/fig_convergence.csv", figure_header, rows.figure);
  c.figures.push_back({"fig_convergence", "Headline outcomes along each ladder (mean ± seed sd) and the wall time per point",
                       {"fig_convergence.csv"}});
  c.md += md;
}

}  // namespace cairn::stats::report_detail
