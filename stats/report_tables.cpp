// The report's tables: resolution, the paper's tables 2-5, the headline numbers and
// the per-run accuracy table (stats/REPORT.md).
#include <algorithm>
#include <cmath>
#include <set>

#include "stats/report_sections.hpp"

namespace cairn::stats::report_detail {

namespace fs = std::filesystem;

void write_title(ReportContext& c) {
  // One run: its folder as load_report_runs resolved it ("runs/x/" and "." name the run itself).
  const std::string folder = c.single_run ? c.all_runs.front().directory
                                          : fs::absolute(c.suite_directory).lexically_normal().string();
  if (c.single_run) {
    c.md += "# Cairn run report\n\n";
    c.md += "Run folder: `" + folder + "`: one run, so every table below has n_runs = 1 and no standard error.\n\n";
  } else {
    c.md += "# Cairn suite report\n\n";
    c.md += "Suite folder: `" + folder + "`. ";
    c.md += std::to_string(c.runs.size()) + " analysed run(s) of " + std::to_string(c.all_runs.size()) +
            " run folder(s).\n\n";
  }
  c.md += provenance_sentence(c.o.command_line);
}

namespace {

// "The paper used ..." from headline_numbers.csv and table 1; "" without them.
std::string paper_resolution_sentence(const PaperValues& paper) {
  const auto n = headline_value(paper, "particles_per_cloud"), radius = headline_value(paper, "particle_radius_km"),
             dt = headline_value(paper, "timestep_s"), k_n = headline_value(paper, "k_n_kg_per_s2");
  const auto runs = paper_run_count(paper, std::nullopt);
  if (!n || !radius || !dt || !k_n || !runs) return "";
  return "The paper used N = " + *n + " particles of radius " + *radius + " km, dt = " + *dt + " s, k_n = " + *k_n +
         " kg/s² (Table 1, " + std::to_string(*runs) + " runs). ";
}

}  // namespace

void write_resolution(ReportContext& c) {
  std::map<std::tuple<std::string, std::string, std::string, std::string, std::string>, std::size_t> res;
  for (const auto* r : c.runs) {
    const auto& p = r->parameters;
    const std::string n = p.n_particles ? std::to_string(*p.n_particles) : "from snapshot";
    const std::string rad = std::isnan(particle_radius_m(p)) ? "–" : fixed(particle_radius_m(p) / 1e3, 3);
    std::string dt = p.dt_s ? num(*p.dt_s) : "auto";
    if (!p.dt_s && r->accuracy && r->accuracy->dt_used_s) dt += " (" + fixed(r->accuracy->dt_used_s, 2) + ")";
    // Multi-rate gravity ([gravity] every_steps > 1, integrator/GRAVITY.md sec. 8) beside the step it multiplies.
    if (const auto k = p.scene_values.find("gravity.every_steps"); k != p.scene_values.end() && k->second != "1") {
      const auto scheme = p.scene_values.find("gravity.multirate");
      dt += ", gravity every " + k->second + " steps (multirate " +
            (scheme != p.scene_values.end() ? scheme->second : std::string("\"spread\"")) + ")";
    }
    const std::string kn = (p.k_n ? sci(p.k_n) : (p.max_overlap ? "max_overlap " + num(*p.max_overlap) : "–")) + (p.scene_values.count("contacts.scheme") ? ", scheme " + p.scene_values.at("contacts.scheme") : (p.k_n || p.max_overlap ? ", scheme \"trapezoid\"" : ""));  // the contact scheme ([contacts] scheme) beside k_n
    const std::string t_end = p.t_end_s ? sci(p.t_end_s) : "–";
    ++res[{n, rad, dt, kn, t_end}];
  }
  c.md += "## Resolution behind every number\n\n";
  std::vector<Row> rows;
  for (const auto& [k, n] : res)
    rows.push_back({std::get<0>(k), std::get<1>(k), std::get<2>(k), std::get<3>(k), std::get<4>(k), std::to_string(n)});
  c.md += markdown_table({"N particles", "particle radius (km)", "dt (s)", "k_n (kg/s²), contact scheme", "t_end (s)", "runs"}, rows);
  c.md += "\n" + paper_resolution_sentence(c.paper) + "Every table row below says how many runs it averages (`n_runs`).\n\n";
  // The planetesimal threshold in mass against the paper's (10 particles of its mass).
  const auto paper_m = headline_value(c.paper, "particle_mass_kg");
  std::set<double> masses;
  for (const auto* r : c.runs)
    if (r->parameters.n_particles && r->parameters.cloud_mass_kg && *r->parameters.n_particles > 0)
      masses.insert(*r->parameters.cloud_mass_kg / static_cast<double>(*r->parameters.n_particles));
  for (double m : masses) {
    const double threshold = static_cast<double>(c.o.planetesimal_min_particles) * m;
    c.md += "Planetesimal threshold used: ≥ " + std::to_string(c.o.planetesimal_min_particles) + " particles = " +
            sci(threshold) + " kg at a particle mass of " + sci(m) + " kg";
    if (paper_m) {
      const double ratio = threshold / (static_cast<double>(c.o.planetesimal_min_particles) * std::stod(*paper_m));
      c.md += " (" + fixed(ratio, ratio < 10 ? 2 : 0) + "× the paper's " + std::to_string(c.o.planetesimal_min_particles) +
              "-particle mass)";
      if (ratio > 2.0 || ratio < 0.5)
        c.md += ". **The counts of planetesimals and binaries (tables 2-3, MF/HMF, the size distribution) are not "
                "comparable with the paper's at this resolution**: a planetesimal here is a body of a different mass "
                "(analyse with `planetesimal_criterion = mass` to compare at equal mass, where the resolution allows)";
    }
    c.md += ".\n\n";
  }
}

namespace {

// Published mean and 3-sigma SE for a table 2/3 row; the paper leaves eps and mu empty
// for suite 1, where they match any value.
std::optional<std::pair<std::string, std::string>> published_count(const std::optional<CsvTable>& t,
                                                                    const PointKey& k, const std::string& mean_col,
                                                                    const std::string& se_col) {
  if (!t) return std::nullopt;
  const auto cs = require_column(*t, "suite"), cf = require_column(*t, "f"), ce = require_column(*t, "eps"),
             cm = require_column(*t, "mu"), cmean = require_column(*t, mean_col), cse = require_column(*t, se_col);
  for (std::size_t r = 0; r < t->rows.size(); ++r) {
    if (t->rows[r][cs] != k.suite) continue;
    if (std::abs(cell_double(*t, r, cf) - k.f) > 1e-9) continue;
    const auto e = cell_optional_double(*t, r, ce);
    const auto m = cell_optional_double(*t, r, cm);
    if (e && std::abs(*e - k.eps_n) > 1e-9) continue;
    if (m && std::abs(*m - k.mu_s) > 1e-9) continue;
    return std::make_pair(t->rows[r][cmean], t->rows[r][cse]);
  }
  return std::nullopt;
}

// Tables 2 and 3: a per-cloud count, mean +- 3 SE per point, beside the published one.
struct CountTable {
  std::string file;                          // tables/<file>
  std::string symbol;                        // N_p, N_b
  const std::optional<CsvTable>* published;  // the paper's table
  std::size_t (*count)(const RunData&, const ReportOptions&);
};

void write_count_table(ReportContext& c, const CountTable& t, std::vector<Row>& md_rows) {
  const ReportOptions& o = c.o;
  std::vector<Row> csv_rows;
  for (const auto& [key, point_runs] : c.by_point) {
    std::vector<double> counts;
    for (const auto* r : point_runs) counts.push_back(static_cast<double>(t.count(*r, o)));
    const auto s = mean_and_standard_error(counts, o.standard_error_ddof);
    const std::optional<double> se =
        s.standard_error ? std::optional<double>(*s.standard_error * o.standard_error_multiple) : std::nullopt;
    const std::string nr = std::to_string(point_runs.size());
    csv_rows.push_back(concat(concat({key.suite, num(key.f), num(key.eps_n), num(key.mu_s), num(s.mean), num(se)},
                                     {nr, num(key.eps_t), num(key.mu_r), num(key.mu_t)}),
                              key.extra));
    const std::string pm = fixed(s.mean, 1) + " ± " +
                           (s.standard_error ? fixed(*s.standard_error * o.standard_error_multiple, 1)
                                             : std::string("undefined (1 run)"));
    const auto pub = published_count(*t.published, key, t.symbol + "_mean", t.symbol + "_3sigma_se");
    const std::string contact = num(key.eps_n) + "/" + num(key.eps_t);
    const std::string friction = num(key.mu_s) + "/" + num(key.mu_r) + "/" + num(key.mu_t);
    md_rows.push_back(concat({key.suite, num(key.f), contact, friction, pm, pub ? pub->first + " ± " + pub->second : "", nr},
                             key.extra));
  }
  c.csv("tables/" + t.file,
        concat({"suite", "f", "eps", "mu", t.symbol + "_mean", t.symbol + "_3sigma_se", "n_runs", "eps_t", "mu_r", "mu_t"},
               c.varied_keys),
        csv_rows);
}

std::size_t count_binaries(const RunData& r, const ReportOptions& o) {
  return count_binary_systems(true_binaries(r, o));
}

}  // namespace

void write_table2_planetesimals(ReportContext& c) {
  std::vector<Row> md;
  write_count_table(c, {"table2_planetesimals_per_cloud.csv", "N_p", &c.paper.planetesimals, count_planetesimals}, md);
  c.md += "## Table 2: planetesimals per cloud\n\nMean number of aggregates of ≥ " +
          std::to_string(c.o.planetesimal_min_particles) +
          " particles per cloud ± 3 standard errors, SE = sd/√n with the " + ddof_description(c.o.standard_error_ddof) +
          " (undefined for one run). "
          "`tables/table2_planetesimals_per_cloud.csv`.\n\n";
  c.md += markdown_table(concat({"suite", "f", "ε_n/ε_t", "μ_s/μ_r/μ_t", "N_p (this suite)", "N_p (paper)", "n_runs"},
                                c.varied_keys), md);
}

void write_table3_binaries(ReportContext& c) {
  std::vector<Row> md;
  write_count_table(c, {"table3_binaries_per_cloud.csv", "N_b", &c.paper.binaries, count_binaries}, md);
  c.md += "\n## Table 3: binaries per cloud\n\nMean number of non-bouncing binary systems whose two members both "
          "have ≥ " + std::to_string(c.o.planetesimal_min_particles) +
          " particles, ± 3 standard errors (" + ddof_description(c.o.standard_error_ddof) +
          "). `tables/table3_binaries_per_cloud.csv`.\n\n";
  c.md += markdown_table(concat({"suite", "f", "ε_n/ε_t", "μ_s/μ_r/μ_t", "N_b (this suite)", "N_b (paper)", "n_runs"},
                                c.varied_keys), md);
}

namespace {

std::string published_shape(const PaperValues& paper, const std::string& shape) {
  std::string published;
  if (!paper.shapes) return published;
  const auto cs = require_column(*paper.shapes, "shape"), cp = require_column(*paper.shapes, "percent"),
             ce = require_column(*paper.shapes, "percent_1sigma");
  for (const auto& row : paper.shapes->rows)
    if (row[cs] == shape) published = row[cp] + " ± " + row[ce] + " %";
  return published;
}

std::string paper_shape_sample_sentence(const PaperValues& paper) {
  const auto n = headline_value(paper, "shape_sample_size_ge50");
  return n ? "The paper classified " + *n + " bodies by eye; " : "";
}

}  // namespace

void write_table4_shapes(ReportContext& c) {
  const ReportOptions& o = c.o;
  std::vector<std::string> order = {"spherical", "oblate", "egg-shaped", "prolate", "top-shaped", "flattened"};
  std::map<std::string, std::size_t> counts;
  std::size_t n_classified = 0;
  for (const auto* r : c.runs)
    for (const auto& a : r->aggregates) {
      if (a.n_particles < o.shape_min_particles || a.shape_class.empty()) continue;
      ++counts[a.shape_class];
      ++n_classified;
    }
  for (const auto& [name, n] : counts)
    if (std::find(order.begin(), order.end(), name) == order.end()) order.push_back(name);
  std::vector<Row> csv4, md4;
  for (const auto& shape : order) {
    const std::size_t k = counts.count(shape) ? counts[shape] : 0;
    std::optional<double> pct, half, lo, hi;
    if (n_classified > 0) {
      const Interval iv = wilson_interval(k, n_classified, o.shape_z);
      pct = 100.0 * static_cast<double>(k) / static_cast<double>(n_classified);
      half = 100.0 * (iv.high - iv.low) / 2.0;
      lo = 100.0 * iv.low;
      hi = 100.0 * iv.high;
    }
    csv4.push_back({shape, num(pct), num(half), std::to_string(c.runs.size()), std::to_string(k),
                    std::to_string(n_classified), num(lo), num(hi)});
    md4.push_back({shape, pct ? fixed(pct, 1) + " ± " + fixed(half, 1) + " %" : "", published_shape(c.paper, shape),
                   std::to_string(k) + " / " + std::to_string(n_classified)});
  }
  c.csv("tables/table4_shape_frequency.csv",
        {"shape", "percent", "percent_1sigma", "n_runs", "n_in_class", "n_classified", "percent_low", "percent_high"},
        csv4);
  c.md += "\n## Table 4: shape frequency\n\nShape classes of aggregates of ≥ " + std::to_string(o.shape_min_particles) +
          " particles over all " + std::to_string(c.runs.size()) +
          " runs; error = half-width of the Wilson score interval at z = " + fixed(o.shape_z, 0) +
          " (the CSV also gives its ends). " + paper_shape_sample_sentence(c.paper) +
          "Cairn's classes are computed. `tables/table4_shape_frequency.csv`.\n\n";
  c.md += markdown_table({"shape", "this suite", "paper", "count"}, md4);
  if (c.paper.shapes) {  // errata on the published values (data/paper/ `note` column)
    const auto cn = find_column(*c.paper.shapes, "note");
    if (cn)
      for (const auto& row : c.paper.shapes->rows)
        if (!row[*cn].empty()) c.md += "\nNote on the published values: " + row[*cn] + ".\n";
  }
  c.md += "\nShape classes are assigned in the paper's order (shapes/DERIVATION.md sec. 6): spherical, the "
          "prolate box (β ≥ 0.4 and γ ≥ 0.5), egg-shaped, prolate, flattened, top-shaped, oblate.\n";
}

namespace {

std::pair<std::string, std::string> published_orbit_class(const PaperValues& paper, const std::string& name) {
  std::pair<std::string, std::string> out;
  if (!paper.orbit_classes) return out;
  const CsvTable& t = *paper.orbit_classes;
  const auto cc = require_column(t, "class"), cm = require_column(t, "f_mm"), ct = require_column(t, "f_total");
  for (const auto& row : t.rows)
    if (row[cc] == name) out = {row[cm], row[ct]};
  return out;
}

std::optional<double> fraction(std::size_t k, std::size_t n) {
  return n ? std::optional<double>(static_cast<double>(k) / static_cast<double>(n)) : std::nullopt;
}

}  // namespace

void write_table5_orbit_classes(ReportContext& c) {
  const OrbitClassBounds bounds;
  std::map<OrbitClass, std::size_t> n_mm, n_total;
  std::size_t total = 0, total_mm = 0;
  for (const auto* r : c.runs) {
    const auto bins = true_binaries(*r, c.o);
    for (const auto* b : bins) {
      ++n_total[orbit_class(b->a_over_rhill, bounds)];
      ++total;
    }
    if (const auto* mm = most_massive(bins)) {
      ++n_mm[orbit_class(mm->a_over_rhill, bounds)];
      ++total_mm;
    }
  }
  std::vector<Row> csv5, md5;
  const ResolvableOrbits resolvable = resolvable_orbits(c.runs, c.o.planetesimal_min_particles);
  const double lows[] = {0.0, bounds.tight_min, bounds.wide_min, bounds.ultra_wide_min};
  const double highs[] = {bounds.tight_min, bounds.wide_min, bounds.ultra_wide_min, HUGE_VAL};
  for (int k = 0; k < 4; ++k) {
    const OrbitClass oc = all_orbit_classes[k];
    const std::optional<double> f_mm = fraction(n_mm[oc], total_mm), f_total = fraction(n_total[oc], total);
    csv5.push_back({orbit_class_name(oc), num(lows[k]), num(highs[k]), num(f_mm), num(f_total),
                    std::to_string(c.runs.size()), std::to_string(n_mm[oc]), std::to_string(n_total[oc])});
    const auto [pub_mm, pub_total] = published_orbit_class(c.paper, orbit_class_name(oc));
    md5.push_back({orbit_class_name(oc), num(lows[k]) + " ≤ a/R_H < " + num(highs[k]),
                   fixed(f_mm, 2) + " (" + std::to_string(n_mm[oc]) + "/" + std::to_string(total_mm) + ")", pub_mm,
                   fixed(f_total, 2) + " (" + std::to_string(n_total[oc]) + "/" + std::to_string(total) + ")",
                   pub_total, orbit_class_comparability(resolvable, lows[k], highs[k])});
  }
  c.csv("tables/table5_orbit_classes.csv",
        {"class", "a_over_RHill_min", "a_over_RHill_max", "f_mm", "f_total", "n_runs", "n_mm", "n_total"}, csv5);
  c.md += "\n## Table 5: binary orbit classes\n\nNon-bouncing binaries by a/R_Hill (each class includes its lower "
          "bound). f_mm: the most massive binary (largest m1 + m2) of each run; f_total: every binary. "
          "`tables/table5_orbit_classes.csv`.\n\n";
  c.md += markdown_table({"class", "definition", "f_mm (this suite)", "f_mm (paper)", "f_total (this suite)",
                          "f_total (paper)", "comparable with the paper?"}, md5);
  c.md += orbit_floor_note(resolvable);
}

namespace {

// One run's row of tables/runs.csv and of the report's run table.
struct RunRows {
  Row csv, md;
};

RunRows run_rows(const RunData& r, const ReportOptions& o) {
  const auto& p = r.parameters;
  const auto& acc = r.accuracy;
  auto a = [&](auto member) -> std::optional<double> { return acc ? (*acc).*member : std::nullopt; };
  const std::size_t n_p = count_planetesimals(r, o);
  const std::size_t n_b = r.analysed ? count_binary_systems(true_binaries(r, o)) : 0;
  RunRows out;
  out.csv = {r.name, r.suite_label, num(p.f_rotation), num(p.eps_n), num(p.eps_t), num(p.mu_s), num(p.mu_r),
             num(p.mu_t), p.seed ? std::to_string(*p.seed) : "",
             p.n_particles ? std::to_string(*p.n_particles) : "", num(particle_radius_m(p)),
             p.dt_s ? num(*p.dt_s) : "auto", num(a(&RunAccuracy::dt_used_s)), num(p.k_n), num(p.t_end_s),
             num(a(&RunAccuracy::time_reached_s)), num(a(&RunAccuracy::wall_s)),
             num(a(&RunAccuracy::relative_energy_error)), num(a(&RunAccuracy::relative_angular_momentum_error)),
             num(a(&RunAccuracy::max_overlap_fraction)), r.analysed ? "1" : "0",
             r.analysed ? std::to_string(n_p) : "", r.analysed ? std::to_string(n_b) : "", r.problem};
  out.md = {r.name, p.n_particles ? std::to_string(*p.n_particles) : "–",
            a(&RunAccuracy::dt_used_s) ? fixed(a(&RunAccuracy::dt_used_s), 2) : (p.dt_s ? num(*p.dt_s) : "auto"),
            fixed(a(&RunAccuracy::wall_s), 1), sci(a(&RunAccuracy::relative_energy_error)),
            sci(a(&RunAccuracy::relative_angular_momentum_error)), fixed(a(&RunAccuracy::max_overlap_fraction), 3),
            r.analysed ? std::to_string(n_p) + " / " + std::to_string(n_b) : r.problem};
  return out;
}

}  // namespace

void write_runs_csv(ReportContext& c) {
  std::vector<Row> rows;
  for (const auto& r : c.all_runs) {
    Row row = run_rows(r, c.o).csv;
    for (const auto& key : c.varied_keys) {  // every other scene key that differs between runs
      auto it = r.parameters.scene_values.find(key);
      row.push_back(it == r.parameters.scene_values.end() ? std::string() : it->second);
    }
    rows.push_back(std::move(row));
  }
  c.csv("tables/runs.csv",
        concat({"run", "suite", "f", "eps_n", "eps_t", "mu_s", "mu_r", "mu_t", "seed", "n_particles", "particle_radius_m",
                "dt_s", "dt_used_s", "k_n", "t_end_s", "time_reached_s", "wall_s", "relative_energy_error",
                "relative_angular_momentum_error", "max_overlap_fraction", "analysed", "n_planetesimals", "n_binaries",
                "problem"},
               c.varied_keys),
        rows);
}

void write_runs_markdown(ReportContext& c) {
  std::vector<Row> rows;
  for (const auto& r : c.all_runs) rows.push_back(run_rows(r, c.o).md);
  c.md += "\n## Runs: accuracy against cost\n\nFrom each run's diagnostics.csv: the largest relative energy and angular-"
          "momentum errors over the run, the largest overlap (fraction of a radius) and the wall time. "
          "Contacts with ε_n < 1 dissipate energy, so |ΔE/E0| is dissipation plus integration error; "
          "|ΔL|/|L0| is the conservation check. `tables/runs.csv` has every column.\n\n";
  c.md += markdown_table({"run", "N", "dt (s)", "wall (s)", "max |ΔE/E0|", "max |ΔL|/|L0|", "max overlap",
                          "planetesimals / binaries"}, rows);
}

namespace {

// A published total with table 1's run count, "713 (30 runs)"; "" when not published.
std::string published_total(const PaperValues& paper, const std::string& quantity, const std::string& suite) {
  const auto v = headline_value(paper, quantity);
  if (!v) return "";
  const auto runs = paper_run_count(paper, suite);
  return runs ? *v + " (" + std::to_string(*runs) + " runs)" : *v;
}

}  // namespace

namespace {

// The `note` cell of a published quantity (errata: where the paper is inconsistent); "".
std::string headline_note(const PaperValues& paper, const std::string& quantity) {
  if (!paper.headline) return "";
  const auto cq = require_column(*paper.headline, "quantity");
  const auto cn = find_column(*paper.headline, "note");
  if (!cn) return "";
  for (const auto& row : paper.headline->rows)
    if (row[cq] == quantity) return row[*cn];
  return "";
}

// Population standard deviation (ddof = 0) of values; undefined below two values.
std::optional<double> population_sd(const std::vector<double>& v) {
  const auto s = mean_and_standard_error(v, 0);
  if (!s.standard_error) return std::nullopt;
  return *s.standard_error * std::sqrt(static_cast<double>(v.size()));
}

}  // namespace

void write_headline_numbers(ReportContext& c) {
  const ReportOptions& o = c.o;
  c.md += "## Headline numbers\n\n";
  std::vector<Row> rows;
  std::map<std::string, std::pair<std::size_t, std::size_t>> per_suite;  // planetesimals, binaries
  std::map<std::string, std::size_t> runs_per_suite;
  std::map<std::string, std::vector<double>> periods_per_suite;
  std::vector<double> periods_members, periods_singles;
  std::size_t n_true_binaries = 0, n_le_tight = 0;
  std::map<std::string, std::pair<std::size_t, std::size_t>> prograde;  // category -> (prograde, all)
  std::map<std::string, std::size_t> modes;                             // rotation_mode -> planetesimals
  for (const auto* r : c.runs) {
    const auto bins = true_binaries(*r, o);
    per_suite[r->suite_label].first += count_planetesimals(*r, o);
    per_suite[r->suite_label].second += count_binary_systems(bins);
    ++runs_per_suite[r->suite_label];
    for (const auto* b : bins) {
      n_le_tight += b->a_over_rhill <= o.tight_inclination_a_over_rhill;
      auto& p = prograde[b->category];
      p.first += b->i_deg < 90.0;  // prograde: i < 90 deg against the cloud's spin axis
      ++p.second;
    }
    n_true_binaries += bins.size();
    for (const auto& s : spinning_planetesimals(*r, o)) {
      (s.binary_member ? periods_members : periods_singles).push_back(*s.aggregate->period_h);
      periods_per_suite[r->suite_label].push_back(*s.aggregate->period_h);
    }
    for (const auto& a : r->aggregates)
      if (is_planetesimal(a, o) && !a.rotation_mode.empty()) ++modes[a.rotation_mode];
  }
  auto paper = [&](const std::string& q) { return headline_value(c.paper, q).value_or(""); };
  auto note = [&](const std::string& q) { return headline_note(c.paper, q); };
  for (const auto& [s, n] : per_suite) {
    const std::string runs = std::to_string(runs_per_suite[s]);
    rows.push_back({"planetesimals, suite " + s, std::to_string(n.first),
                    published_total(c.paper, "planetesimals_total_suite" + s, s), runs,
                    note("planetesimals_total_suite" + s)});
    rows.push_back({"binaries, suite " + s, std::to_string(n.second),
                    published_total(c.paper, "binaries_total_suite" + s, s), runs, note("binaries_total_suite" + s)});
    rows.push_back({"binaries per cloud, suite " + s,
                    fixed(static_cast<double>(n.second) / static_cast<double>(runs_per_suite[s]), 2), "", runs, ""});
    const auto& periods = periods_per_suite[s];
    const auto mean = mean_and_standard_error(periods).mean;
    const std::string pub_mean = paper("mean_period_h_suite" + s), pub_sd = paper("sigma_period_h_suite" + s);
    rows.push_back({"mean rotation period (σ), suite " + s + " (h)", fixed(mean, 1) + " (σ " + fixed(population_sd(periods), 1) + ")",
                    pub_mean.empty() ? "" : pub_mean + (pub_sd.empty() ? "" : " (σ " + pub_sd + ")"), runs,
                    note("mean_period_h_suite" + s)});
  }
  const std::string n_runs = std::to_string(c.runs.size());
  rows.push_back({"mean period of multiple-system members (h)", fixed(mean_and_standard_error(periods_members).mean, 1),
                  paper("mean_period_h_binary_members"), n_runs, note("mean_period_h_binary_members")});
  rows.push_back({"mean period of singles (h)", fixed(mean_and_standard_error(periods_singles).mean, 1),
                  paper("mean_period_h_singles"), n_runs, note("mean_period_h_singles")});
  const std::string tight = "fraction_binaries_a_over_RHill_le_" + num(o.tight_inclination_a_over_rhill);
  rows.push_back({"fraction of binaries with a/R_Hill ≤ " + num(o.tight_inclination_a_over_rhill),
                  n_true_binaries ? fixed(static_cast<double>(n_le_tight) / static_cast<double>(n_true_binaries), 2) : "–",
                  paper(tight), n_runs, note(tight)});
  for (const std::string cat : {"observable", "satellite", "atomistic"}) {
    const auto it = prograde.find(cat);
    const std::string value = it == prograde.end() || it->second.second == 0
                                  ? "–"
                                  : fixed(static_cast<double>(it->second.first) / static_cast<double>(it->second.second), 2) +
                                        " (" + std::to_string(it->second.first) + " of " + std::to_string(it->second.second) + ")";
    rows.push_back({"prograde fraction, " + cat + " binaries", value, paper("prograde_fraction_" + cat), n_runs,
                    note("prograde_fraction_" + cat)});
  }
  std::string census;
  for (const auto& [mode, n] : modes) census += (census.empty() ? "" : ", ") + mode + " " + std::to_string(n);
  rows.push_back({"rotation modes of planetesimals", census.empty() ? "–" : census,
                  "most SAM, few LAM (no count)", n_runs, ""});
  c.md += markdown_table({"quantity", "this suite", "paper", "runs", "note on the published value"}, rows);
  c.md += "\nσ is the population standard deviation of the planetesimals' periods. Prograde: i < 90° against the "
          "cloud's initial spin axis; categories as in analysis/ANALYSIS.md H5. Multiple-system members: every "
          "planetesimal of a system with ≥ 2 planetesimal members (a triple's third member included; a bouncing "
          "group is one member).\n";

  // phi_min per shape class (paper Sec. 3.7: typically <~ 10 deg, rare ~20 deg).
  std::map<std::string, std::vector<double>> phi;
  std::map<std::string, std::size_t> n_class;
  for (const auto* r : c.runs)
    for (const auto& a : r->aggregates) {
      if (a.n_particles < o.shape_min_particles || a.shape_class.empty()) continue;
      ++n_class[a.shape_class];
      if (a.phi_min_deg) phi[a.shape_class].push_back(*a.phi_min_deg);
    }
  std::vector<Row> phi_rows, phi_csv;
  for (const auto& [cls, n] : n_class) {
    std::vector<double> v = phi[cls];
    std::sort(v.begin(), v.end());
    const std::optional<double> median =
        v.empty() ? std::nullopt
                  : std::optional<double>(v.size() % 2 ? v[v.size() / 2] : 0.5 * (v[v.size() / 2 - 1] + v[v.size() / 2]));
    const std::optional<double> max = v.empty() ? std::nullopt : std::optional<double>(v.back());
    const std::size_t le10 = static_cast<std::size_t>(std::count_if(v.begin(), v.end(), [](double x) { return x <= 10.0; }));
    const auto mean = mean_and_standard_error(v).mean;
    phi_rows.push_back({cls, std::to_string(n), std::to_string(v.size()), fixed(mean, 1), fixed(median, 1), fixed(max, 1),
                        v.empty() ? "–" : fixed(static_cast<double>(le10) / static_cast<double>(v.size()), 2)});
    phi_csv.push_back({cls, std::to_string(n), std::to_string(v.size()), num(mean), num(median), num(max),
                       std::to_string(le10)});
  }
  c.csv("tables/phi_min_by_shape.csv",
        {"shape", "n_bodies", "n_with_phi", "phi_min_mean_deg", "phi_min_median_deg", "phi_min_max_deg", "n_le_10_deg"},
        phi_csv);
  c.md += "\n### Minimum friction angle per shape class\n\nφ_min of the bodies of ≥ " +
          std::to_string(o.shape_min_particles) +
          " particles (empty where no cohesionless state holds). The paper: typically φ ≲ 10°, many ≈ 0°, the largest "
          "≈ 20° rare. `tables/phi_min_by_shape.csv`.\n\n";
  c.md += markdown_table({"shape", "bodies", "with φ_min", "mean (°)", "median (°)", "max (°)", "fraction ≤ 10°"}, phi_rows);
}

}  // namespace cairn::stats::report_detail
