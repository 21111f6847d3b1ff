// The report's figure data (one CSV per results figure) and the figure list of
// report.md with its pictures (stats/REPORT.md).
#include <algorithm>
#include <cmath>

#include "stats/report_sections.hpp"

namespace cairn::stats::report_detail {

namespace fs = std::filesystem;

namespace {

const Row multiplicity_header = {"primary_mass_fraction_min", "n_systems", "n_multiple", "n_high_multiple",
                                 "MF", "MF_low", "MF_high", "HMF", "HMF_low", "HMF_high"};

Row multiplicity_cells(const MultiplicityPoint& p) {
  return {num(p.threshold), std::to_string(p.n_systems), std::to_string(p.n_multiple), std::to_string(p.n_high),
          num(p.mf), p.mf_interval ? num(p.mf_interval->low) : "", p.mf_interval ? num(p.mf_interval->high) : "",
          num(p.hmf), p.hmf_interval ? num(p.hmf_interval->low) : "", p.hmf_interval ? num(p.hmf_interval->high) : ""};
}

// MF / HMF points of the systems of `runs` after a mass cut.
std::vector<MultiplicityPoint> multiplicity(const std::vector<const RunData*>& runs, long long cut, double z) {
  std::vector<SystemPoint> systems;
  for (const auto* r : runs) {
    auto s = systems_after_cut(*r, cut);
    systems.insert(systems.end(), s.begin(), s.end());
  }
  const auto thresholds = step_thresholds(systems);
  return cumulative_multiplicity(systems, thresholds, z);
}

}  // namespace

void write_fig_growth_largest(ReportContext& c) {
  std::vector<Row> rows;
  for (const auto* r : c.runs)
    for (const auto& g : r->growth) rows.push_back(concat(run_cells(*r), {num(g.time_s), num(g.largest_mass_fraction)}));
  c.csv("figures/fig_growth_largest.csv", concat(run_header, {"time_s", "largest_mass_fraction"}), rows);
  c.figures.push_back({"fig_growth_largest", "Growth of the largest body (fraction of the cloud mass vs time)",
                       {"fig_growth_largest.csv"}});
}

// Cumulative size distributions per point (summed over its runs).
void write_fig_size_distribution(ReportContext& c) {
  std::vector<Row> rows;
  for (const auto& [key, point_runs] : c.by_point) {
    std::vector<double> d;
    for (const auto* r : point_runs)
      for (const auto& a : r->aggregates)
        if (is_planetesimal(a, c.o)) d.push_back(a.diameter_km);
    for (const auto& p : cumulative_count_at_least(d))
      rows.push_back(concat(key_cells(key), {std::to_string(point_runs.size()), num(p.value), std::to_string(p.n_at_least)}));
  }
  c.csv("figures/fig_size_distribution.csv", concat(concat(key_header, c.varied_keys), {"n_runs", "diameter_km", "n_at_least"}), rows);
  c.figures.push_back({"fig_size_distribution", "Cumulative number of planetesimals with diameter ≥ D (sum over runs)",
                       {"fig_size_distribution.csv"}});
}

// MF / HMF per point at the smallest mass cut.
void write_fig_mf_hmf_per_f(ReportContext& c) {
  const ReportOptions& o = c.o;
  std::vector<Row> rows;
  const long long cut = o.mass_cuts_particles.empty() ? o.planetesimal_min_particles : o.mass_cuts_particles.front();
  for (const auto& [key, point_runs] : c.by_point)
    for (const auto& p : multiplicity(point_runs, cut, o.multiplicity_z))
      rows.push_back(concat(concat(key_cells(key), {std::to_string(point_runs.size()), std::to_string(cut)}),
                            multiplicity_cells(p)));
  c.csv("figures/fig_mf_hmf_per_f.csv", concat(concat(concat(key_header, c.varied_keys), {"n_runs", "mass_cut_particles"}), multiplicity_header),
        rows);
  c.figures.push_back({"fig_mf_hmf_per_f", "Cumulative multiplicity (MF) and high-multiplicity (HMF) fractions vs m1/M_cloud",
                       {"fig_mf_hmf_per_f.csv"}});
}

// MF / HMF per mass cut, pooled: the paper's Fig. 5 pools the 10 suite-1 runs at f = 0.8
// and 1.0 (its caption); all runs when the suite has none of them.
void write_fig_mf_hmf_per_mass_cut(ReportContext& c) {
  const ReportOptions& o = c.o;
  std::vector<const RunData*> pool;
  for (const auto* r : c.runs)
    if (r->suite_label == o.fig5_pool_suite &&
        (std::abs(r->parameters.f_rotation - 0.8) < 1e-9 || std::abs(r->parameters.f_rotation - 1.0) < 1e-9))
      pool.push_back(r);
  const std::string pool_name = pool.empty() ? "all runs" : "suite " + o.fig5_pool_suite + " at f = 0.8 and 1.0";
  if (pool.empty()) pool = c.runs;
  std::vector<Row> rows;
  for (long long cut : o.mass_cuts_particles)
    for (const auto& p : multiplicity(pool, cut, o.multiplicity_z))
      rows.push_back(concat({std::to_string(cut), pool_name, std::to_string(pool.size())}, multiplicity_cells(p)));
  c.csv("figures/fig_mf_hmf_per_mass_cut.csv", concat({"mass_cut_particles", "pool", "n_runs"}, multiplicity_header),
        rows);
  c.figures.push_back({"fig_mf_hmf_per_mass_cut", "MF and HMF for mass cuts of 10, 30, 100, 300 particles (" + pool_name + ")",
                       {"fig_mf_hmf_per_mass_cut.csv"}});
}

namespace {

// A figure of every run's true binaries: one row per binary (the run's cells, cells(run,
// binary), then whether it is the run's most massive), its CSV and its entry.
template <class Cells>
void write_binary_figure(ReportContext& c, const std::string& stem, Row columns, const std::string& caption,
                         Cells cells) {
  std::vector<Row> rows;
  for (const auto* r : c.runs) {
    const auto bins = true_binaries(*r, c.o);
    const BinaryRow* mm = most_massive(bins);
    for (const auto* b : bins) {
      Row row = concat(run_cells(*r), cells(*r, *b));
      row.push_back(b == mm ? "1" : "0");
      rows.push_back(std::move(row));
    }
  }
  columns.push_back("most_massive");
  c.csv("figures/" + stem + ".csv", concat(run_header, columns), rows);
  c.figures.push_back({stem, caption, {stem + ".csv"}});
}

}  // namespace

void write_fig_accretion_vs_mass_ratio(ReportContext& c) {
  write_binary_figure(c, "fig_accretion_vs_mass_ratio", {"system_id", "m2_over_m1", "accretion_efficiency"},
                      "Binary accretion efficiency (m1+m2)/M_cloud vs m2/m1",
                      [](const RunData& r, const BinaryRow& b) -> Row {
                        return {std::to_string(b.system_id), num(b.m2_kg / b.m1_kg),
                                num((b.m1_kg + b.m2_kg) / r.cloud_mass_kg)};
                      });
}

void write_fig_orbits_vs_a_over_rhill(ReportContext& c) {
  write_binary_figure(c, "fig_orbits_vs_a_over_rhill", {"system_id", "a_over_RHill", "a_km", "e", "i_deg", "category"},
                      "Binary eccentricity and inclination vs a/R_Hill", [](const RunData&, const BinaryRow& b) -> Row {
                        return {std::to_string(b.system_id), num(b.a_over_rhill), num(b.a_km), num(b.e),
                                num(b.i_deg), b.category};
                      });
}

// CDF of r2/r1 = (m2/m1)^(1/3) (equal densities) per suite and f.
void write_fig_radius_ratio_cdf(ReportContext& c) {
  std::map<std::pair<std::string, double>, std::vector<double>> radius_ratios;
  for (const auto* r : c.runs)
    for (const auto* b : true_binaries(*r, c.o))
      radius_ratios[{r->suite_label, r->parameters.f_rotation}].push_back(std::cbrt(b->m2_kg / b->m1_kg));
  std::vector<Row> rows;
  for (const auto& [k, ratios] : radius_ratios)
    for (const auto& p : empirical_cdf(ratios))
      rows.push_back({k.first, num(k.second), std::to_string(ratios.size()), num(p.value), num(p.fraction_at_most)});
  c.csv("figures/fig_radius_ratio_cdf.csv", {"suite", "f", "n_binaries", "r2_over_r1", "cdf"}, rows);
  c.figures.push_back({"fig_radius_ratio_cdf", "CDF of binary radius ratios r2/r1 = (m2/m1)^(1/3)", {"fig_radius_ratio_cdf.csv"}});
}

void write_fig_inclination_cdf(ReportContext& c) {
  std::vector<double> inc_all, inc_tight;
  for (const auto* r : c.runs)
    for (const auto* b : true_binaries(*r, c.o)) {
      inc_all.push_back(b->i_deg);
      if (b->a_over_rhill <= c.o.tight_inclination_a_over_rhill) inc_tight.push_back(b->i_deg);
    }
  std::vector<Row> rows;
  const std::string tight_name = "a_over_RHill<=" + num(c.o.tight_inclination_a_over_rhill);
  for (const auto& [name, values] : {std::pair{std::string("all"), inc_all}, std::pair{tight_name, inc_tight}})
    for (const auto& p : empirical_cdf(values))
      rows.push_back({name, std::to_string(values.size()), num(p.value), num(p.fraction_above)});
  c.csv("figures/fig_inclination_cdf.csv", {"sample", "n_binaries", "i_deg", "fraction_above"}, rows);
  c.figures.push_back({"fig_inclination_cdf", "Fraction of binaries with inclination above i", {"fig_inclination_cdf.csv"}});
}

void write_fig_period_vs_accretion_largest(ReportContext& c) {
  std::vector<Row> rows;
  for (const auto* r : c.runs) {
    const AggregateRow* largest = nullptr;
    for (const auto& a : r->aggregates)
      if (!largest || a.mass_kg > largest->mass_kg) largest = &a;
    if (largest)
      rows.push_back(concat(run_cells(*r), {std::to_string(largest->id), num(largest->mass_kg / r->cloud_mass_kg),
                                            num(largest->period_h)}));
  }
  c.csv("figures/fig_period_vs_accretion_largest.csv",
        concat(run_header, {"aggregate_id", "m1_over_Mcloud", "period_h"}), rows);
  c.figures.push_back({"fig_period_vs_accretion_largest",
                       "Rotation period of each run's largest body vs its accretion efficiency",
                       {"fig_period_vs_accretion_largest.csv"}});
}

void write_fig_spin_vs_diameter(ReportContext& c) {
  std::vector<Row> spin_rows, ma_rows;
  std::vector<double> diameters, spins;
  for (const auto* r : c.runs)
    for (const auto& s : spinning_planetesimals(*r, c.o)) {
      const AggregateRow& a = *s.aggregate;
      spin_rows.push_back(concat(run_cells(*r), {std::to_string(a.id), num(a.diameter_km), num(*a.period_h),
                                                 num(s.spin_rev_per_day), s.binary_member ? "1" : "0"}));
      diameters.push_back(a.diameter_km);
      spins.push_back(s.spin_rev_per_day);
    }
  std::vector<double> centres = diameters;
  std::sort(centres.begin(), centres.end());
  centres.erase(std::unique(centres.begin(), centres.end()), centres.end());
  for (const auto& m : moving_average_log_window(diameters, spins, centres, c.o.moving_average_sigma))
    ma_rows.push_back({num(m.centre), num(c.o.moving_average_sigma), std::to_string(m.n_in_window), num(m.mean)});
  c.csv("figures/fig_spin_vs_diameter.csv",
        concat(run_header, {"aggregate_id", "diameter_km", "period_h", "spin_rev_per_day", "binary_member"}), spin_rows);
  c.csv("figures/fig_spin_moving_average.csv", {"diameter_km", "sigma", "n_in_window", "mean_spin_rev_per_day"}, ma_rows);
  c.figures.push_back({"fig_spin_vs_diameter", "Spin rate vs diameter with the moving average",
                       {"fig_spin_vs_diameter.csv", "fig_spin_moving_average.csv"}});
}

void write_fig_period_distribution(ReportContext& c) {
  const ReportOptions& o = c.o;
  std::vector<double> periods_members, periods_singles;
  for (const auto* r : c.runs)
    for (const auto& s : spinning_planetesimals(*r, o))
      (s.binary_member ? periods_members : periods_singles).push_back(*s.aggregate->period_h);
  std::vector<Row> rows;
  for (const auto& [name, values] : {std::pair{std::string("binary_member"), periods_members},
                                     std::pair{std::string("single"), periods_singles}}) {
    std::size_t in_range = 0;
    for (double p : values) in_range += p < o.period_histogram_max_h;
    const int n_bins = static_cast<int>(std::ceil(o.period_histogram_max_h / o.period_histogram_bin_h));
    for (int b = 0; b < n_bins; ++b) {
      const double lo = b * o.period_histogram_bin_h, hi = std::min(o.period_histogram_max_h, lo + o.period_histogram_bin_h);
      std::size_t n = 0;
      for (double p : values) n += (p >= lo && p < hi);
      rows.push_back({name, num(lo), num(hi), std::to_string(n), std::to_string(in_range),
                      in_range ? num(static_cast<double>(n) / static_cast<double>(in_range)) : ""});
    }
  }
  c.csv("figures/fig_period_distribution.csv", {"population", "period_min_h", "period_max_h", "n", "n_below_max", "fraction"},
        rows);
  c.figures.push_back({"fig_period_distribution", "Period distributions of binary members and singles",
                       {"fig_period_distribution.csv"}});
}

namespace {

using Groups = std::map<std::vector<std::string>, std::vector<const RunData*>>;
const Row shape_tail = {"n_runs", "shape", "n_in_class", "n_classified", "fraction", "fraction_low", "fraction_high"};

std::vector<Row> shape_frequency_rows(const Groups& groups, const ReportOptions& o) {
  std::vector<Row> out;
  for (const auto& [label, group_runs] : groups) {
    std::map<std::string, std::size_t> counts;
    std::size_t n = 0;
    for (const auto* r : group_runs)
      for (const auto& a : r->aggregates)
        if (a.n_particles >= o.shape_min_particles && !a.shape_class.empty()) {
          ++counts[a.shape_class];
          ++n;
        }
    for (const auto& [shape, k] : counts) {
      const Interval iv = wilson_interval(k, n, o.shape_z);
      out.push_back(concat(label, {std::to_string(group_runs.size()), shape, std::to_string(k), std::to_string(n),
                                   num(static_cast<double>(k) / static_cast<double>(n)), num(iv.low), num(iv.high)}));
    }
  }
  return out;
}

}  // namespace

void write_fig_shape_frequency_per_f(ReportContext& c) {
  Groups by_f;
  for (const auto* r : c.runs) by_f[{r->suite_label, num(r->parameters.f_rotation)}].push_back(r);
  c.csv("figures/fig_shape_frequency_per_f.csv", concat({"suite", "f"}, shape_tail), shape_frequency_rows(by_f, c.o));
  c.figures.push_back({"fig_shape_frequency_per_f", "Shape frequency per f (1σ Wilson)", {"fig_shape_frequency_per_f.csv"}});
}

void write_fig_shape_frequency_per_contact(ReportContext& c) {
  Groups by_contact;
  for (const auto* r : c.runs) by_contact[key_cells(point_key(*r, c.varied_keys))].push_back(r);
  c.csv("figures/fig_shape_frequency_per_contact.csv", concat(concat(key_header, c.varied_keys), shape_tail),
        shape_frequency_rows(by_contact, c.o));
  c.figures.push_back({"fig_shape_frequency_per_contact", "Shape frequency per contact setting (1σ Wilson)",
                       {"fig_shape_frequency_per_contact.csv"}});
}

void write_fig_beta_gamma_by_shape(ReportContext& c) {
  std::vector<Row> rows;
  for (const auto* r : c.runs)
    for (const auto& a : r->aggregates) {
      if (a.n_particles < c.o.shape_min_particles || !a.beta || !a.gamma) continue;
      rows.push_back(concat(run_cells(*r), {std::to_string(a.id), std::to_string(a.n_particles), a.shape_class,
                                            num(a.beta), num(a.gamma)}));
    }
  c.csv("figures/fig_beta_gamma_by_shape.csv",
        concat(run_header, {"aggregate_id", "n_particles", "shape_class", "beta", "gamma"}), rows);
  c.figures.push_back({"fig_beta_gamma_by_shape", "Prolateness β and oblateness γ per shape class",
                       {"fig_beta_gamma_by_shape.csv"}});
}

// The bodies over the phi_min contours, and the contour grids from ReportOptions::write_phi_grids.
void write_fig_phi_contours(ReportContext& c) {
  std::vector<Row> rows;
  for (const auto* r : c.runs)
    for (const auto& a : r->aggregates) {
      if (a.n_particles < c.o.shape_min_particles || !a.beta || !a.gamma || !a.Omega) continue;
      rows.push_back(concat(run_cells(*r), {std::to_string(a.id), a.shape_class, num(a.beta), num(a.gamma),
                                            num(a.Omega), num(a.phi_min_deg)}));
    }
  c.csv("figures/fig_phi_bodies.csv",
        concat(run_header, {"aggregate_id", "shape_class", "beta", "gamma", "Omega", "phi_min_deg"}), rows);
  std::vector<std::string> grid_files;
  if (c.o.write_phi_grids) {
    c.o.write_phi_grids((c.report_dir / "figures").string());
    for (const auto& e : fs::directory_iterator(c.report_dir / "figures")) {
      const std::string n = e.path().filename().string();
      if (n.rfind("phi_grid_", 0) == 0 && e.path().extension() == ".csv") grid_files.push_back(n);
    }
    std::sort(grid_files.begin(), grid_files.end());
    for (const auto& g : grid_files) c.files.push_back("figures/" + g);
  } else {
    c.figure_notes.push_back("The φ_min contour grids were not written (no grid writer in this build); the bodies are in "
                             "`figures/fig_phi_bodies.csv`.");
  }
  std::vector<std::string> csvs = {"fig_phi_bodies.csv"};
  csvs.insert(csvs.end(), grid_files.begin(), grid_files.end());
  c.figures.push_back({"fig_phi_contours", "Minimum friction angle φ_min contours with the bodies over them", csvs});
}

// Draws the pictures (ReportOptions::make_pictures) and lists every figure with its data and picture.
void write_figures_and_pictures(ReportContext& c) {
  const fs::path figures_dir = c.report_dir / "figures";
  for (const auto& f : c.figures) {  // no stale picture from an earlier report may stand in for a new one
    std::error_code ec;
    fs::remove(figures_dir / (f.stem + ".png"), ec);
  }
  const PictureOutcome pictures =
      c.o.make_pictures ? c.o.make_pictures(figures_dir.string()) : PictureOutcome("no plotting step in this build");
  c.md += "\n## Figures\n\nOne CSV per figure in `figures/` (columns named; see stats/REPORT.md); the pictures are drawn "
          "from those CSVs by scripts/plot_figures.py.\n\n";
  if (!pictures.problem.empty())
    c.md += "**Pictures not drawn:** " + pictures.problem + ". Every CSV is still written.\n\n";
  else if (!pictures.drawn_by.empty())
    c.md += "Pictures drawn by " + pictures.drawn_by + ".\n\n";
  for (const auto& note : c.figure_notes) c.md += note + "\n\n";
  for (const auto& f : c.figures) {
    c.md += "### " + f.title + "\n\nData: ";
    for (std::size_t i = 0; i < f.csv_files.size(); ++i)
      c.md += (i ? ", " : "") + std::string("`figures/") + f.csv_files[i] + "`";
    c.md += "\n\n";
    if (fs::exists(figures_dir / (f.stem + ".png"))) {
      c.md += "![" + f.title + "](figures/" + f.stem + ".png)\n\n";
      c.files.push_back("figures/" + f.stem + ".png");
    } else {
      c.md += "(no picture)\n\n";
    }
  }
}

}  // namespace cairn::stats::report_detail
