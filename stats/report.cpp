#include "stats/report.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>
#include <set>
#include <tuple>

#include "core/astro.hpp"
#include "core/atomic_file.hpp"
#include "core/error.hpp"
#include "stats/csv_table.hpp"
#include "stats/statistics.hpp"
#include "stats/suite_data.hpp"

namespace cairn::stats {

namespace fs = std::filesystem;

namespace {

// Rows of tables 2-3: one per suite label and contact/rotation setting.
struct PointKey {
  std::string suite;
  double f, eps_n, eps_t, mu_s, mu_r, mu_t;
  auto tie() const { return std::tie(suite, f, eps_n, eps_t, mu_s, mu_r, mu_t); }
  bool operator<(const PointKey& o) const { return tie() < o.tie(); }
};
PointKey point_key(const RunData& r) {
  const auto& p = r.parameters;
  return {r.suite_label, p.f_rotation, p.eps_n, p.eps_t, p.mu_s, p.mu_r, p.mu_t};
}

using Row = std::vector<std::string>;

std::string num(double v) { return format_number(v); }
std::string num(const std::optional<double>& v) { return format_number(v); }

std::string fixed(double v, int digits) {
  if (std::isnan(v)) return "–";
  char b[64];
  std::snprintf(b, sizeof b, "%.*f", digits, v);
  return b;
}
std::string fixed(const std::optional<double>& v, int digits) { return v ? fixed(*v, digits) : "–"; }
std::string sci(const std::optional<double>& v) {
  if (!v) return "–";
  char b[64];
  std::snprintf(b, sizeof b, "%.2e", *v);
  return b;
}

struct Writer {
  fs::path report_dir;
  std::vector<std::string> files;
  void csv(const std::string& relative, const Row& header, const std::vector<Row>& rows) {
    std::string text = csv_line(header);
    for (const Row& r : rows) text += csv_line(r);
    write_text_file_atomically((report_dir / relative).string(), text);
    files.push_back(relative);
  }
  void text(const std::string& relative, const std::string& content) {
    write_text_file_atomically((report_dir / relative).string(), content);
    files.push_back(relative);
  }
};

std::string md_cell(const std::string& c) {
  std::string out;
  for (char ch : c) {
    if (ch == '|') out += '\\';
    out += ch;
  }
  return out;
}

std::string markdown_table(const Row& header, const std::vector<Row>& rows) {
  std::string out = "|";
  for (const auto& h : header) {
    out += ' ';
    out += md_cell(h);
    out += " |";
  }
  out += "\n|";
  for (std::size_t i = 0; i < header.size(); ++i) out += "---|";
  out += "\n";
  for (const Row& r : rows) {
    out += "|";
    for (const auto& c : r) {
      out += ' ';
      out += c.empty() ? std::string("–") : md_cell(c);
      out += " |";
    }
    out += "\n";
  }
  return out;
}

bool is_planetesimal(const AggregateRow& a, const ReportOptions& o) {
  return a.n_particles >= o.planetesimal_min_particles;
}

// Binaries in the paper's sense: not bouncing, both members planetesimals.
std::vector<const BinaryRow*> true_binaries(const RunData& run, const ReportOptions& o) {
  std::map<long long, long long> n_of;
  for (const auto& a : run.aggregates) n_of[a.id] = a.n_particles;
  std::vector<const BinaryRow*> out;
  for (const auto& b : run.binaries) {
    if (b.bouncing) continue;
    auto big_enough = [&](long long id) { return !n_of.count(id) || n_of[id] >= o.planetesimal_min_particles; };
    if (big_enough(b.primary_id) && big_enough(b.secondary_id)) out.push_back(&b);
  }
  return out;
}

std::size_t count_binary_systems(const std::vector<const BinaryRow*>& binaries) {
  std::set<long long> ids;
  for (const auto* b : binaries) ids.insert(b->system_id);
  return ids.size();
}

const BinaryRow* most_massive(const std::vector<const BinaryRow*>& binaries) {
  const BinaryRow* best = nullptr;
  for (const auto* b : binaries) {
    if (!best || b->m1_kg + b->m2_kg > best->m1_kg + best->m2_kg ||
        (b->m1_kg + b->m2_kg == best->m1_kg + best->m2_kg && b->system_id < best->system_id))
      best = b;
  }
  return best;
}

// Systems after a mass cut; planetesimals at or above the cut that no system lists count as singles.
std::vector<SystemPoint> systems_after_cut(const RunData& run, long long cut) {
  std::map<long long, const AggregateRow*> by_id;
  for (const auto& a : run.aggregates) by_id[a.id] = &a;
  std::set<long long> listed;
  std::vector<SystemPoint> out;
  for (const auto& s : run.systems) {
    std::vector<Member> members;
    for (long long id : s.member_ids) {
      auto it = by_id.find(id);
      if (it == by_id.end())
        throw FileError((fs::path(run.directory) / "catalogue" / "systems.csv").string(),
                        "system_id " + std::to_string(s.id),
                        "member " + std::to_string(id) + " is not in aggregates.csv");
      listed.insert(id);
      members.push_back({it->second->n_particles, it->second->mass_kg});
    }
    if (auto p = prune_system(members, cut, run.cloud_mass_kg)) out.push_back(*p);
  }
  for (const auto& a : run.aggregates)
    if (!listed.count(a.id) && a.n_particles >= cut) out.push_back({a.mass_kg / run.cloud_mass_kg, 1});
  return out;
}

Row multiplicity_cells(const MultiplicityPoint& p) {
  return {num(p.threshold), std::to_string(p.n_systems), std::to_string(p.n_multiple), std::to_string(p.n_high),
          num(p.mf), p.mf_interval ? num(p.mf_interval->low) : "", p.mf_interval ? num(p.mf_interval->high) : "",
          num(p.hmf), p.hmf_interval ? num(p.hmf_interval->low) : "", p.hmf_interval ? num(p.hmf_interval->high) : ""};
}
const Row multiplicity_header = {"primary_mass_fraction_min", "n_systems", "n_multiple", "n_high_multiple",
                                 "MF", "MF_low", "MF_high", "HMF", "HMF_low", "HMF_high"};

Row concat(Row a, const Row& b) {
  a.insert(a.end(), b.begin(), b.end());
  return a;
}

Row key_cells(const PointKey& k) {
  return {k.suite, num(k.f), num(k.eps_n), num(k.eps_t), num(k.mu_s), num(k.mu_r), num(k.mu_t)};
}
const Row key_header = {"suite", "f", "eps_n", "eps_t", "mu_s", "mu_r", "mu_t"};

std::optional<CsvTable> read_paper_table(const ReportOptions& o, const std::string& file) {
  if (o.paper_tables_directory.empty()) return std::nullopt;
  const fs::path p = fs::path(o.paper_tables_directory) / file;
  if (!fs::exists(p)) return std::nullopt;
  return read_csv_file(p.string());
}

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

double particle_radius_m(const RunParameters& p) {
  if (!p.n_particles || !p.cloud_mass_kg || *p.n_particles <= 0) return NAN;
  const double m = *p.cloud_mass_kg / static_cast<double>(*p.n_particles);
  return sphere_radius_m(m, p.particle_density_kg_m3);
}

struct FigureEntry {
  std::string stem;      // PNG name without extension
  std::string title;
  std::vector<std::string> csv_files;
};

}  // namespace

ReportSummary write_report(const std::string& suite_directory, const ReportOptions& o) {
  const std::vector<RunData> all_runs = load_suite_runs(suite_directory);
  std::vector<const RunData*> runs;
  for (const auto& r : all_runs)
    if (r.analysed) runs.push_back(&r);
  if (runs.empty())
    throw Error(suite_directory + ": no analysed run (no runs/*/catalogue/ with aggregates.csv, systems.csv, "
                                  "binaries.csv); run `cairn suite` or `cairn analyze` first");

  Writer w;
  w.report_dir = fs::path(suite_directory) / "report";
  fs::create_directories(w.report_dir / "tables");
  fs::create_directories(w.report_dir / "figures");

  std::map<PointKey, std::vector<const RunData*>> by_point;
  for (const auto* r : runs) by_point[point_key(*r)].push_back(r);

  std::string md;
  md += "# Cairn suite report\n\n";
  md += "Suite folder: `" + fs::absolute(suite_directory).lexically_normal().string() + "`. ";
  md += std::to_string(runs.size()) + " analysed run(s) of " + std::to_string(all_runs.size()) + " run folder(s).\n\n";

  // ---- resolution ----
  {
    std::map<std::tuple<std::string, std::string, std::string, std::string, std::string>, std::size_t> res;
    for (const auto* r : runs) {
      const auto& p = r->parameters;
      const std::string n = p.n_particles ? std::to_string(*p.n_particles) : "from snapshot";
      const std::string rad = std::isnan(particle_radius_m(p)) ? "–" : fixed(particle_radius_m(p) / 1e3, 3);
      std::string dt = p.dt_s ? num(*p.dt_s) : "auto";
      if (!p.dt_s && r->accuracy && r->accuracy->dt_used_s) dt += " (" + fixed(r->accuracy->dt_used_s, 2) + ")";
      const std::string kn = p.k_n ? sci(p.k_n) : (p.max_overlap ? "max_overlap " + num(*p.max_overlap) : "–");
      const std::string t_end = p.t_end_s ? sci(p.t_end_s) : "–";
      ++res[{n, rad, dt, kn, t_end}];
    }
    md += "## Resolution behind every number\n\n";
    std::vector<Row> rows;
    for (const auto& [k, n] : res)
      rows.push_back({std::get<0>(k), std::get<1>(k), std::get<2>(k), std::get<3>(k), std::get<4>(k), std::to_string(n)});
    md += markdown_table({"N particles", "particle radius (km)", "dt (s)", "k_n (kg/s²)", "t_end (s)", "runs"}, rows);
    md += "\nThe paper used N = 100000 particles of radius 2.15 km, dt = 4.7 s, k_n = 1e11 kg/s² (Table 1, 54 runs). "
          "Every table row below says how many runs it averages (`n_runs`).\n\n";
  }

  // ---- table 2 and 3 ----
  const auto paper2 = read_paper_table(o, "table2_planetesimals_per_cloud.csv");
  const auto paper3 = read_paper_table(o, "table3_binaries_per_cloud.csv");
  {
    std::vector<Row> csv2, csv3, md2, md3;
    for (const auto& [key, point_runs] : by_point) {
      std::vector<double> n_p, n_b;
      for (const auto* r : point_runs) {
        n_p.push_back(static_cast<double>(std::count_if(r->aggregates.begin(), r->aggregates.end(),
                                                        [&](const AggregateRow& a) { return is_planetesimal(a, o); })));
        n_b.push_back(static_cast<double>(count_binary_systems(true_binaries(*r, o))));
      }
      const auto s2 = mean_and_standard_error(n_p);
      const auto s3 = mean_and_standard_error(n_b);
      auto times = [&](const std::optional<double>& se) {
        return se ? std::optional<double>(*se * o.standard_error_multiple) : std::nullopt;
      };
      const std::string nr = std::to_string(point_runs.size());
      const Row tail = {nr, num(key.eps_t), num(key.mu_r), num(key.mu_t)};
      csv2.push_back(concat({key.suite, num(key.f), num(key.eps_n), num(key.mu_s), num(s2.mean), num(times(s2.standard_error))}, tail));
      csv3.push_back(concat({key.suite, num(key.f), num(key.eps_n), num(key.mu_s), num(s3.mean), num(times(s3.standard_error))}, tail));
      auto pm = [](const MeanWithError& s, double k, int d) {
        return fixed(s.mean, d) + " ± " + (s.standard_error ? fixed(*s.standard_error * k, d) : std::string("undefined (1 run)"));
      };
      const auto pub2 = published_count(paper2, key, "N_p_mean", "N_p_3sigma_se");
      const auto pub3 = published_count(paper3, key, "N_b_mean", "N_b_3sigma_se");
      const std::string contact = num(key.eps_n) + "/" + num(key.eps_t);
      const std::string friction = num(key.mu_s) + "/" + num(key.mu_r) + "/" + num(key.mu_t);
      md2.push_back({key.suite, num(key.f), contact, friction, pm(s2, o.standard_error_multiple, 1),
                     pub2 ? pub2->first + " ± " + pub2->second : "", nr});
      md3.push_back({key.suite, num(key.f), contact, friction, pm(s3, o.standard_error_multiple, 1),
                     pub3 ? pub3->first + " ± " + pub3->second : "", nr});
    }
    const Row extra = {"n_runs", "eps_t", "mu_r", "mu_t"};
    w.csv("tables/table2_planetesimals_per_cloud.csv",
          concat({"suite", "f", "eps", "mu", "N_p_mean", "N_p_3sigma_se"}, extra), csv2);
    w.csv("tables/table3_binaries_per_cloud.csv",
          concat({"suite", "f", "eps", "mu", "N_b_mean", "N_b_3sigma_se"}, extra), csv3);
    md += "## Table 2: planetesimals per cloud\n\nMean number of aggregates of ≥ " +
          std::to_string(o.planetesimal_min_particles) +
          " particles per cloud ± 3 standard errors (sample sd, ddof = 1; undefined for one run). "
          "`tables/table2_planetesimals_per_cloud.csv`.\n\n";
    md += markdown_table({"suite", "f", "ε_n/ε_t", "μ_s/μ_r/μ_t", "N_p (this suite)", "N_p (paper)", "n_runs"}, md2);
    md += "\n## Table 3: binaries per cloud\n\nMean number of non-bouncing binary systems whose two members both "
          "have ≥ " + std::to_string(o.planetesimal_min_particles) +
          " particles, ± 3 standard errors. `tables/table3_binaries_per_cloud.csv`.\n\n";
    md += markdown_table({"suite", "f", "ε_n/ε_t", "μ_s/μ_r/μ_t", "N_b (this suite)", "N_b (paper)", "n_runs"}, md3);
  }

  // ---- table 4: shapes ----
  {
    std::vector<std::string> order = {"spherical", "oblate", "egg-shaped", "prolate", "top-shaped", "flattened"};
    std::map<std::string, std::size_t> counts;
    std::size_t n_classified = 0;
    for (const auto* r : runs)
      for (const auto& a : r->aggregates) {
        if (a.n_particles < o.shape_min_particles || a.shape_class.empty()) continue;
        ++counts[a.shape_class];
        ++n_classified;
      }
    for (const auto& [name, n] : counts)
      if (std::find(order.begin(), order.end(), name) == order.end()) order.push_back(name);
    const auto paper4 = read_paper_table(o, "table4_shape_frequency.csv");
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
      csv4.push_back({shape, num(pct), num(half), std::to_string(runs.size()), std::to_string(k),
                      std::to_string(n_classified), num(lo), num(hi)});
      std::string published;
      if (paper4) {
        const auto cs = require_column(*paper4, "shape"), cp = require_column(*paper4, "percent"),
                   ce = require_column(*paper4, "percent_1sigma");
        for (const auto& row : paper4->rows)
          if (row[cs] == shape) published = row[cp] + " ± " + row[ce] + " %";
      }
      md4.push_back({shape, pct ? fixed(pct, 1) + " ± " + fixed(half, 1) + " %" : "", published,
                     std::to_string(k) + " / " + std::to_string(n_classified)});
    }
    w.csv("tables/table4_shape_frequency.csv",
          {"shape", "percent", "percent_1sigma", "n_runs", "n_in_class", "n_classified", "percent_low",
           "percent_high"},
          csv4);
    md += "\n## Table 4: shape frequency\n\nShape classes of aggregates of ≥ " + std::to_string(o.shape_min_particles) +
          " particles over all " + std::to_string(runs.size()) +
          " runs; error = half-width of the Wilson score interval at z = " + fixed(o.shape_z, 0) +
          " (the CSV also gives its ends). The paper classified 793 bodies by eye; Cairn's classes are computed. "
          "`tables/table4_shape_frequency.csv`.\n\n";
    md += markdown_table({"shape", "this suite", "paper", "count"}, md4);
  }

  // ---- table 5: orbit classes ----
  std::size_t n_true_binaries = 0, n_le_tight = 0;
  {
    const OrbitClassBounds bounds;
    std::map<OrbitClass, std::size_t> n_mm, n_total;
    std::size_t total = 0, total_mm = 0;
    for (const auto* r : runs) {
      const auto bins = true_binaries(*r, o);
      for (const auto* b : bins) {
        ++n_total[orbit_class(b->a_over_rhill, bounds)];
        ++total;
        if (b->a_over_rhill <= o.tight_inclination_a_over_rhill) ++n_le_tight;
      }
      if (const auto* mm = most_massive(bins)) {
        ++n_mm[orbit_class(mm->a_over_rhill, bounds)];
        ++total_mm;
      }
    }
    n_true_binaries = total;
    const auto paper5 = read_paper_table(o, "table5_orbit_classes.csv");
    std::vector<Row> csv5, md5;
    const double lows[] = {0.0, bounds.tight_min, bounds.wide_min, bounds.ultra_wide_min};
    const double highs[] = {bounds.tight_min, bounds.wide_min, bounds.ultra_wide_min, HUGE_VAL};
    for (int c = 0; c < 4; ++c) {
      const OrbitClass oc = all_orbit_classes[c];
      const std::optional<double> f_mm =
          total_mm ? std::optional<double>(static_cast<double>(n_mm[oc]) / static_cast<double>(total_mm)) : std::nullopt;
      const std::optional<double> f_total =
          total ? std::optional<double>(static_cast<double>(n_total[oc]) / static_cast<double>(total)) : std::nullopt;
      csv5.push_back({orbit_class_name(oc), num(lows[c]), num(highs[c]), num(f_mm), num(f_total),
                      std::to_string(runs.size()), std::to_string(n_mm[oc]), std::to_string(n_total[oc])});
      std::string pub_mm, pub_total;
      if (paper5) {
        const auto cc = require_column(*paper5, "class"), cm = require_column(*paper5, "f_mm"),
                   ct = require_column(*paper5, "f_total");
        for (const auto& row : paper5->rows)
          if (row[cc] == orbit_class_name(oc)) {
            pub_mm = row[cm];
            pub_total = row[ct];
          }
      }
      md5.push_back({orbit_class_name(oc), num(lows[c]) + " ≤ a/R_H < " + num(highs[c]),
                     fixed(f_mm, 2) + " (" + std::to_string(n_mm[oc]) + "/" + std::to_string(total_mm) + ")",
                     pub_mm, fixed(f_total, 2) + " (" + std::to_string(n_total[oc]) + "/" + std::to_string(total) + ")",
                     pub_total});
    }
    w.csv("tables/table5_orbit_classes.csv",
          {"class", "a_over_RHill_min", "a_over_RHill_max", "f_mm", "f_total", "n_runs", "n_mm", "n_total"}, csv5);
    md += "\n## Table 5: binary orbit classes\n\nNon-bouncing binaries by a/R_Hill (each class includes its lower "
          "bound). f_mm: the most massive binary (largest m1 + m2) of each run; f_total: every binary. "
          "`tables/table5_orbit_classes.csv`.\n\n";
    md += markdown_table({"class", "definition", "f_mm (this suite)", "f_mm (paper)", "f_total (this suite)",
                          "f_total (paper)"}, md5);
  }

  // ---- figures ----
  std::vector<FigureEntry> figures;
  auto describe = [](const RunData& r) -> Row {
    return {r.name, r.suite_label, num(r.parameters.f_rotation), num(r.parameters.eps_n), num(r.parameters.eps_t),
            num(r.parameters.mu_s)};
  };
  const Row run_header = {"run", "suite", "f", "eps_n", "eps_t", "mu_s"};

  {  // growth of the largest body
    std::vector<Row> rows;
    for (const auto* r : runs)
      for (const auto& g : r->growth) rows.push_back(concat(describe(*r), {num(g.time_s), num(g.largest_mass_fraction)}));
    w.csv("figures/fig_growth_largest.csv", concat(run_header, {"time_s", "largest_mass_fraction"}), rows);
    figures.push_back({"fig_growth_largest", "Growth of the largest body (fraction of the cloud mass vs time)",
                       {"fig_growth_largest.csv"}});
  }
  {  // cumulative size distributions per point (summed over its runs)
    std::vector<Row> rows;
    for (const auto& [key, point_runs] : by_point) {
      std::vector<double> d;
      for (const auto* r : point_runs)
        for (const auto& a : r->aggregates)
          if (is_planetesimal(a, o)) d.push_back(a.diameter_km);
      for (const auto& c : cumulative_count_at_least(d))
        rows.push_back(concat(key_cells(key), {std::to_string(point_runs.size()), num(c.value), std::to_string(c.n_at_least)}));
    }
    w.csv("figures/fig_size_distribution.csv", concat(key_header, {"n_runs", "diameter_km", "n_at_least"}), rows);
    figures.push_back({"fig_size_distribution", "Cumulative number of planetesimals with diameter ≥ D (sum over runs)",
                       {"fig_size_distribution.csv"}});
  }
  {  // MF / HMF per point at the smallest cut, and per cut pooled
    std::vector<Row> rows;
    const long long cut = o.mass_cuts_particles.empty() ? o.planetesimal_min_particles : o.mass_cuts_particles.front();
    for (const auto& [key, point_runs] : by_point) {
      std::vector<SystemPoint> systems;
      for (const auto* r : point_runs) {
        auto s = systems_after_cut(*r, cut);
        systems.insert(systems.end(), s.begin(), s.end());
      }
      const auto thresholds = step_thresholds(systems);
      for (const auto& p : cumulative_multiplicity(systems, thresholds, o.multiplicity_z))
        rows.push_back(concat(concat(key_cells(key), {std::to_string(point_runs.size()), std::to_string(cut)}),
                              multiplicity_cells(p)));
    }
    w.csv("figures/fig_mf_hmf_per_f.csv", concat(concat(key_header, {"n_runs", "mass_cut_particles"}), multiplicity_header),
          rows);
    figures.push_back({"fig_mf_hmf_per_f", "Cumulative multiplicity (MF) and high-multiplicity (HMF) fractions vs m1/M_cloud",
                       {"fig_mf_hmf_per_f.csv"}});

    // Pool: the paper's Fig. 5 pools f = 0.8 and 1.0; all runs when the suite has neither.
    std::vector<const RunData*> pool;
    for (const auto* r : runs)
      if (std::abs(r->parameters.f_rotation - 0.8) < 1e-9 || std::abs(r->parameters.f_rotation - 1.0) < 1e-9)
        pool.push_back(r);
    const std::string pool_name = pool.empty() ? "all runs" : "f = 0.8 and 1.0";
    if (pool.empty()) pool = runs;
    std::vector<Row> cut_rows;
    for (long long c : o.mass_cuts_particles) {
      std::vector<SystemPoint> systems;
      for (const auto* r : pool) {
        auto s = systems_after_cut(*r, c);
        systems.insert(systems.end(), s.begin(), s.end());
      }
      const auto thresholds = step_thresholds(systems);
      for (const auto& p : cumulative_multiplicity(systems, thresholds, o.multiplicity_z))
        cut_rows.push_back(concat({std::to_string(c), pool_name, std::to_string(pool.size())}, multiplicity_cells(p)));
    }
    w.csv("figures/fig_mf_hmf_per_mass_cut.csv", concat({"mass_cut_particles", "pool", "n_runs"}, multiplicity_header),
          cut_rows);
    figures.push_back({"fig_mf_hmf_per_mass_cut", "MF and HMF for mass cuts of 10, 30, 100, 300 particles (" + pool_name + ")",
                       {"fig_mf_hmf_per_mass_cut.csv"}});
  }
  {  // binaries: accretion efficiency vs mass ratio; e and i vs a/R_Hill; radius-ratio and inclination CDFs
    std::vector<Row> acc_rows, orbit_rows, rr_rows, inc_rows;
    std::map<std::pair<std::string, double>, std::vector<double>> radius_ratios;
    std::vector<double> inc_all, inc_tight;
    for (const auto* r : runs) {
      const auto bins = true_binaries(*r, o);
      const BinaryRow* mm = most_massive(bins);
      for (const auto* b : bins) {
        const std::string is_mm = b == mm ? "1" : "0";
        acc_rows.push_back(concat(describe(*r), {std::to_string(b->system_id), num(b->m2_kg / b->m1_kg),
                                                 num((b->m1_kg + b->m2_kg) / r->cloud_mass_kg), is_mm}));
        orbit_rows.push_back(concat(describe(*r), {std::to_string(b->system_id), num(b->a_over_rhill), num(b->a_km),
                                                   num(b->e), num(b->i_deg), b->category, is_mm}));
        radius_ratios[{r->suite_label, r->parameters.f_rotation}].push_back(std::cbrt(b->m2_kg / b->m1_kg));
        inc_all.push_back(b->i_deg);
        if (b->a_over_rhill <= o.tight_inclination_a_over_rhill) inc_tight.push_back(b->i_deg);
      }
    }
    for (const auto& [k, ratios] : radius_ratios)
      for (const auto& c : empirical_cdf(ratios))
        rr_rows.push_back({k.first, num(k.second), std::to_string(ratios.size()), num(c.value), num(c.fraction_at_most)});
    const std::string tight_name = "a_over_RHill<=" + num(o.tight_inclination_a_over_rhill);
    for (const auto& [name, values] : {std::pair{std::string("all"), inc_all}, std::pair{tight_name, inc_tight}})
      for (const auto& c : empirical_cdf(values))
        inc_rows.push_back({name, std::to_string(values.size()), num(c.value), num(c.fraction_above)});
    w.csv("figures/fig_accretion_vs_mass_ratio.csv",
          concat(run_header, {"system_id", "m2_over_m1", "accretion_efficiency", "most_massive"}), acc_rows);
    w.csv("figures/fig_orbits_vs_a_over_rhill.csv",
          concat(run_header, {"system_id", "a_over_RHill", "a_km", "e", "i_deg", "category", "most_massive"}), orbit_rows);
    w.csv("figures/fig_radius_ratio_cdf.csv", {"suite", "f", "n_binaries", "r2_over_r1", "cdf"}, rr_rows);
    w.csv("figures/fig_inclination_cdf.csv", {"sample", "n_binaries", "i_deg", "fraction_above"}, inc_rows);
    figures.push_back({"fig_accretion_vs_mass_ratio", "Binary accretion efficiency (m1+m2)/M_cloud vs m2/m1",
                       {"fig_accretion_vs_mass_ratio.csv"}});
    figures.push_back({"fig_orbits_vs_a_over_rhill", "Binary eccentricity and inclination vs a/R_Hill",
                       {"fig_orbits_vs_a_over_rhill.csv"}});
    figures.push_back({"fig_radius_ratio_cdf", "CDF of binary radius ratios r2/r1 = (m2/m1)^(1/3)", {"fig_radius_ratio_cdf.csv"}});
    figures.push_back({"fig_inclination_cdf", "Fraction of binaries with inclination above i", {"fig_inclination_cdf.csv"}});
  }
  std::optional<double> mean_period_members, mean_period_singles;
  {  // spins and periods
    std::vector<Row> largest_rows, spin_rows, ma_rows, hist_rows;
    std::vector<double> diameters, spins, periods_members, periods_singles;
    for (const auto* r : runs) {
      const AggregateRow* largest = nullptr;
      for (const auto& a : r->aggregates)
        if (!largest || a.mass_kg > largest->mass_kg) largest = &a;
      if (largest)
        largest_rows.push_back(concat(describe(*r), {std::to_string(largest->id), num(largest->mass_kg / r->cloud_mass_kg),
                                                     num(largest->period_h)}));
      std::set<long long> members;
      for (const auto* b : true_binaries(*r, o)) {
        members.insert(b->primary_id);
        members.insert(b->secondary_id);
      }
      for (const auto& a : r->aggregates) {
        if (!is_planetesimal(a, o) || !a.period_h || !(*a.period_h > 0.0)) continue;
        const double spin = 24.0 / *a.period_h;
        spin_rows.push_back(concat(describe(*r), {std::to_string(a.id), num(a.diameter_km), num(*a.period_h), num(spin),
                                                  members.count(a.id) ? "1" : "0"}));
        diameters.push_back(a.diameter_km);
        spins.push_back(spin);
        (members.count(a.id) ? periods_members : periods_singles).push_back(*a.period_h);
      }
    }
    std::vector<double> centres = diameters;
    std::sort(centres.begin(), centres.end());
    centres.erase(std::unique(centres.begin(), centres.end()), centres.end());
    for (const auto& m : moving_average_log_window(diameters, spins, centres, o.moving_average_sigma))
      ma_rows.push_back({num(m.centre), num(o.moving_average_sigma), std::to_string(m.n_in_window), num(m.mean)});
    for (const auto& [name, values] : {std::pair{std::string("binary_member"), periods_members},
                                       std::pair{std::string("single"), periods_singles}}) {
      std::size_t in_range = 0;
      for (double p : values) in_range += p < o.period_histogram_max_h;
      const int n_bins = static_cast<int>(std::ceil(o.period_histogram_max_h / o.period_histogram_bin_h));
      for (int b = 0; b < n_bins; ++b) {
        const double lo = b * o.period_histogram_bin_h, hi = std::min(o.period_histogram_max_h, lo + o.period_histogram_bin_h);
        std::size_t n = 0;
        for (double p : values) n += (p >= lo && p < hi);
        hist_rows.push_back({name, num(lo), num(hi), std::to_string(n), std::to_string(in_range),
                             in_range ? num(static_cast<double>(n) / static_cast<double>(in_range)) : ""});
      }
    }
    mean_period_members = mean_and_standard_error(periods_members).mean;
    mean_period_singles = mean_and_standard_error(periods_singles).mean;
    w.csv("figures/fig_period_vs_accretion_largest.csv",
          concat(run_header, {"aggregate_id", "m1_over_Mcloud", "period_h"}), largest_rows);
    w.csv("figures/fig_spin_vs_diameter.csv",
          concat(run_header, {"aggregate_id", "diameter_km", "period_h", "spin_rev_per_day", "binary_member"}), spin_rows);
    w.csv("figures/fig_spin_moving_average.csv", {"diameter_km", "sigma", "n_in_window", "mean_spin_rev_per_day"}, ma_rows);
    w.csv("figures/fig_period_distribution.csv", {"population", "period_min_h", "period_max_h", "n", "n_below_max", "fraction"},
          hist_rows);
    figures.push_back({"fig_period_vs_accretion_largest", "Rotation period of each run's largest body vs its accretion efficiency",
                       {"fig_period_vs_accretion_largest.csv"}});
    figures.push_back({"fig_spin_vs_diameter", "Spin rate vs diameter with the moving average",
                       {"fig_spin_vs_diameter.csv", "fig_spin_moving_average.csv"}});
    figures.push_back({"fig_period_distribution", "Period distributions of binary members and singles",
                       {"fig_period_distribution.csv"}});
  }
  {  // shapes
    std::vector<Row> per_f, per_contact, bg_rows, phi_rows;
    auto shape_rows = [&](const std::map<std::vector<std::string>, std::vector<const RunData*>>& groups, std::vector<Row>& out) {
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
    };
    std::map<std::vector<std::string>, std::vector<const RunData*>> by_f, by_contact;
    for (const auto* r : runs) {
      by_f[{r->suite_label, num(r->parameters.f_rotation)}].push_back(r);
      by_contact[key_cells(point_key(*r))].push_back(r);
    }
    shape_rows(by_f, per_f);
    shape_rows(by_contact, per_contact);
    const Row shape_tail = {"n_runs", "shape", "n_in_class", "n_classified", "fraction", "fraction_low", "fraction_high"};
    w.csv("figures/fig_shape_frequency_per_f.csv", concat({"suite", "f"}, shape_tail), per_f);
    w.csv("figures/fig_shape_frequency_per_contact.csv", concat(key_header, shape_tail), per_contact);
    for (const auto* r : runs)
      for (const auto& a : r->aggregates) {
        if (a.n_particles < o.shape_min_particles || !a.beta || !a.gamma) continue;
        bg_rows.push_back(concat(describe(*r), {std::to_string(a.id), std::to_string(a.n_particles), a.shape_class,
                                                num(a.beta), num(a.gamma)}));
        if (a.Omega)
          phi_rows.push_back(concat(describe(*r), {std::to_string(a.id), a.shape_class, num(a.beta), num(a.gamma),
                                                   num(a.Omega), num(a.phi_min_deg)}));
      }
    w.csv("figures/fig_beta_gamma_by_shape.csv",
          concat(run_header, {"aggregate_id", "n_particles", "shape_class", "beta", "gamma"}), bg_rows);
    w.csv("figures/fig_phi_bodies.csv",
          concat(run_header, {"aggregate_id", "shape_class", "beta", "gamma", "Omega", "phi_min_deg"}), phi_rows);
    figures.push_back({"fig_shape_frequency_per_f", "Shape frequency per f (1σ Wilson)", {"fig_shape_frequency_per_f.csv"}});
    figures.push_back({"fig_shape_frequency_per_contact", "Shape frequency per contact setting (1σ Wilson)",
                       {"fig_shape_frequency_per_contact.csv"}});
    figures.push_back({"fig_beta_gamma_by_shape", "Prolateness β and oblateness γ per shape class",
                       {"fig_beta_gamma_by_shape.csv"}});
  }
  std::string phi_note;
  {
    std::vector<std::string> grid_files;
    if (o.write_phi_grids) {
      o.write_phi_grids((w.report_dir / "figures").string());
      for (const auto& e : fs::directory_iterator(w.report_dir / "figures")) {
        const std::string n = e.path().filename().string();
        if (n.rfind("phi_grid_", 0) == 0 && e.path().extension() == ".csv") grid_files.push_back(n);
      }
      std::sort(grid_files.begin(), grid_files.end());
      for (const auto& g : grid_files) w.files.push_back("figures/" + g);
    } else {
      phi_note = "The φ_min contour grids were not written (no grid writer in this build); the bodies are in "
                 "`figures/fig_phi_bodies.csv`.";
    }
    std::vector<std::string> csvs = {"fig_phi_bodies.csv"};
    csvs.insert(csvs.end(), grid_files.begin(), grid_files.end());
    figures.push_back({"fig_phi_contours", "Minimum friction angle φ_min contours with the bodies over them", csvs});
  }

  // ---- per-run accuracy and cost ----
  std::vector<Row> run_rows, md_runs;
  for (const auto& r : all_runs) {
    const auto& p = r.parameters;
    const auto& acc = r.accuracy;
    auto a = [&](auto member) -> std::optional<double> { return acc ? (*acc).*member : std::nullopt; };
    std::size_t n_p = 0;
    for (const auto& ag : r.aggregates) n_p += is_planetesimal(ag, o);
    const std::size_t n_b = r.analysed ? count_binary_systems(true_binaries(r, o)) : 0;
    run_rows.push_back({r.name, r.suite_label, num(p.f_rotation), num(p.eps_n), num(p.eps_t), num(p.mu_s), num(p.mu_r),
                        num(p.mu_t), p.seed ? std::to_string(*p.seed) : "",
                        p.n_particles ? std::to_string(*p.n_particles) : "", num(particle_radius_m(p)),
                        p.dt_s ? num(*p.dt_s) : "auto", num(a(&RunAccuracy::dt_used_s)), num(p.k_n), num(p.t_end_s),
                        num(a(&RunAccuracy::time_reached_s)), num(a(&RunAccuracy::wall_s)),
                        num(a(&RunAccuracy::relative_energy_error)), num(a(&RunAccuracy::relative_angular_momentum_error)),
                        num(a(&RunAccuracy::max_overlap_fraction)), r.analysed ? "1" : "0",
                        r.analysed ? std::to_string(n_p) : "", r.analysed ? std::to_string(n_b) : "", r.problem});
    md_runs.push_back({r.name, p.n_particles ? std::to_string(*p.n_particles) : "–",
                       a(&RunAccuracy::dt_used_s) ? fixed(a(&RunAccuracy::dt_used_s), 2) : (p.dt_s ? num(*p.dt_s) : "auto"),
                       fixed(a(&RunAccuracy::wall_s), 1), sci(a(&RunAccuracy::relative_energy_error)),
                       sci(a(&RunAccuracy::relative_angular_momentum_error)), fixed(a(&RunAccuracy::max_overlap_fraction), 3),
                       r.analysed ? std::to_string(n_p) + " / " + std::to_string(n_b) : r.problem});
  }
  w.csv("tables/runs.csv",
        {"run", "suite", "f", "eps_n", "eps_t", "mu_s", "mu_r", "mu_t", "seed", "n_particles", "particle_radius_m",
         "dt_s", "dt_used_s", "k_n", "t_end_s", "time_reached_s", "wall_s", "relative_energy_error",
         "relative_angular_momentum_error", "max_overlap_fraction", "analysed", "n_planetesimals", "n_binaries",
         "problem"},
        run_rows);

  // ---- pictures ----
  std::string picture_problem;
  for (const auto& f : figures) {  // no stale picture from an earlier report may stand in for a new one
    std::error_code ec;
    fs::remove(w.report_dir / "figures" / (f.stem + ".png"), ec);
  }
  if (o.make_pictures) {
    picture_problem = o.make_pictures((w.report_dir / "figures").string());
  } else {
    picture_problem = "no plotting step in this build";
  }

  md += "\n## Figures\n\nOne CSV per figure in `figures/` (columns named; see stats/REPORT.md); the pictures are drawn "
        "from those CSVs by scripts/plot_figures.py.\n\n";
  if (!picture_problem.empty()) md += "**Pictures not drawn:** " + picture_problem + ". Every CSV is still written.\n\n";
  if (!phi_note.empty()) md += phi_note + "\n\n";
  for (const auto& f : figures) {
    md += "### " + f.title + "\n\nData: ";
    for (std::size_t i = 0; i < f.csv_files.size(); ++i) md += (i ? ", " : "") + std::string("`figures/") + f.csv_files[i] + "`";
    md += "\n\n";
    const fs::path png = w.report_dir / "figures" / (f.stem + ".png");
    if (fs::exists(png)) {
      md += "![" + f.title + "](figures/" + f.stem + ".png)\n\n";
      w.files.push_back("figures/" + f.stem + ".png");
    } else {
      md += "(no picture)\n\n";
    }
  }

  md += "## Headline numbers\n\n";
  {
    std::vector<Row> rows;
    std::map<std::string, std::pair<std::size_t, std::size_t>> per_suite;  // planetesimals, binaries
    std::map<std::string, std::size_t> runs_per_suite;
    for (const auto* r : runs) {
      for (const auto& a : r->aggregates) per_suite[r->suite_label].first += is_planetesimal(a, o);
      per_suite[r->suite_label].second += count_binary_systems(true_binaries(*r, o));
      ++runs_per_suite[r->suite_label];
    }
    for (const auto& [s, c] : per_suite) {
      rows.push_back({"planetesimals, suite " + s, std::to_string(c.first), s == "1" ? "713 (30 runs)" : s == "2" ? "423 (24 runs)" : "",
                      std::to_string(runs_per_suite[s])});
      rows.push_back({"binaries, suite " + s, std::to_string(c.second), s == "1" ? "122 (30 runs)" : s == "2" ? "87 (24 runs)" : "",
                      std::to_string(runs_per_suite[s])});
    }
    rows.push_back({"mean period of binary members (h)", fixed(mean_period_members, 1), "15.8", std::to_string(runs.size())});
    rows.push_back({"mean period of singles (h)", fixed(mean_period_singles, 1), "12.7", std::to_string(runs.size())});
    rows.push_back({"fraction of binaries with a/R_Hill ≤ 0.1",
                    n_true_binaries ? fixed(static_cast<double>(n_le_tight) / static_cast<double>(n_true_binaries), 2) : "–",
                    "0.60", std::to_string(runs.size())});
    md += markdown_table({"quantity", "this suite", "paper", "runs"}, rows);
  }

  md += "\n## Runs: accuracy against cost\n\nFrom each run's diagnostics.csv: the largest relative energy and angular-"
        "momentum errors over the run, the largest overlap (fraction of a radius) and the wall time. "
        "Contacts with ε_n < 1 dissipate energy, so |ΔE/E0| is dissipation plus integration error; "
        "|ΔL|/|L0| is the conservation check. `tables/runs.csv` has every column.\n\n";
  md += markdown_table({"run", "N", "dt (s)", "wall (s)", "max |ΔE/E0|", "max |ΔL|/|L0|", "max overlap", "planetesimals / binaries"},
                       md_runs);

  w.text("report.md", md);
  ReportSummary summary;
  summary.n_runs = all_runs.size();
  summary.n_analysed = runs.size();
  summary.report_path = (w.report_dir / "report.md").string();
  summary.files = w.files;
  return summary;
}

}  // namespace cairn::stats
