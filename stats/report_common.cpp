// Shared helpers of the report sections (stats/report_sections.hpp).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <set>

#include "core/astro.hpp"
#include "core/atomic_file.hpp"
#include "core/error.hpp"
#include "stats/report_sections.hpp"

namespace cairn::stats::report_detail {

namespace fs = std::filesystem;

PointKey point_key(const RunData& r, const std::vector<std::string>& varied_keys) {
  const auto& p = r.parameters;
  PointKey k{r.suite_label, p.f_rotation, p.eps_n, p.eps_t, p.mu_s, p.mu_r, p.mu_t, {}};
  for (const auto& key : varied_keys) {
    auto it = p.scene_values.find(key);
    k.extra.push_back(it == p.scene_values.end() ? std::string() : it->second);
  }
  return k;
}

Row key_cells(const PointKey& k) {
  return concat({k.suite, num(k.f), num(k.eps_n), num(k.eps_t), num(k.mu_s), num(k.mu_r), num(k.mu_t)}, k.extra);
}

std::vector<std::string> varied_scene_keys(const std::vector<const RunData*>& runs) {
  static const std::set<std::string> fixed = {"cloud.f_rotation", "contacts.eps_n", "contacts.eps_t", "contacts.mu_s",
                                              "contacts.mu_r",    "contacts.mu_t",  "run.seed"};
  std::set<std::string> keys;
  for (const auto* r : runs)
    for (const auto& [k, v] : r->parameters.scene_values) keys.insert(k);
  std::vector<std::string> out;
  for (const auto& k : keys) {
    if (fixed.count(k)) continue;
    std::set<std::string> values;
    for (const auto* r : runs) {
      auto it = r->parameters.scene_values.find(k);
      values.insert(it == r->parameters.scene_values.end() ? std::string() : it->second);
    }
    if (values.size() > 1) out.push_back(k);
  }
  return out;
}
const Row key_header = {"suite", "f", "eps_n", "eps_t", "mu_s", "mu_r", "mu_t"};

Row run_cells(const RunData& r) {
  return {r.name, r.suite_label, num(r.parameters.f_rotation), num(r.parameters.eps_n), num(r.parameters.eps_t),
          num(r.parameters.mu_s)};
}
const Row run_header = {"run", "suite", "f", "eps_n", "eps_t", "mu_s"};

namespace {

std::optional<CsvTable> read_paper_table(const ReportOptions& o, const std::string& file) {
  if (o.paper_tables_directory.empty()) return std::nullopt;
  const fs::path p = fs::path(o.paper_tables_directory) / file;
  if (!fs::exists(p)) return std::nullopt;
  return read_csv_file(p.string());
}

std::string md_cell(const std::string& c) {
  std::string out;
  for (char ch : c) {
    if (ch == '|') out += '\\';
    out += ch;
  }
  return out;
}

}  // namespace

PaperValues load_paper_values(const ReportOptions& o) {
  PaperValues p;
  std::error_code ec;
  if (!o.paper_tables_directory.empty() && !fs::is_directory(o.paper_tables_directory, ec))
    throw FileError(o.paper_tables_directory, "--paper-tables",
                    "no such folder (it should hold table1_suite_parameters.csv ... headline_numbers.csv)");
  p.suite_parameters = read_paper_table(o, "table1_suite_parameters.csv");
  p.planetesimals = read_paper_table(o, "table2_planetesimals_per_cloud.csv");
  p.binaries = read_paper_table(o, "table3_binaries_per_cloud.csv");
  p.shapes = read_paper_table(o, "table4_shape_frequency.csv");
  p.orbit_classes = read_paper_table(o, "table5_orbit_classes.csv");
  p.headline = read_paper_table(o, "headline_numbers.csv");
  return p;
}

std::optional<std::string> headline_value(const PaperValues& paper, const std::string& quantity) {
  if (!paper.headline) return std::nullopt;
  const auto cq = require_column(*paper.headline, "quantity"), cv = require_column(*paper.headline, "value");
  for (const auto& row : paper.headline->rows)
    if (row[cq] == quantity) return row[cv];
  return std::nullopt;
}

std::optional<long long> paper_run_count(const PaperValues& paper, const std::optional<std::string>& suite) {
  if (!paper.suite_parameters) return std::nullopt;
  const CsvTable& t = *paper.suite_parameters;
  const auto cs = require_column(t, "suite"), cr = require_column(t, "runs");
  long long n = 0;
  for (std::size_t r = 0; r < t.rows.size(); ++r)
    if (!suite || t.rows[r][cs] == *suite) n += cell_integer(t, r, cr);
  return n;
}

ReportContext::ReportContext(const std::string& suite, const ReportOptions& options)
    : o(options),
      suite_directory(suite),
      single_run(is_single_run_folder(suite)),
      all_runs(load_report_runs(suite, single_run)) {
  for (const auto& r : all_runs)
    if (r.analysed) runs.push_back(&r);
  if (runs.empty())
    throw Error(suite + ": no analysed run (no runs/*/catalogue/ with aggregates.csv, systems.csv, "
                        "binaries.csv); run `cairn suite` or `cairn analyze` first");
  varied_keys = varied_scene_keys(runs);
  for (const auto* r : runs) by_point[point_key(*r, varied_keys)].push_back(r);
  paper = load_paper_values(o);  // a bad --paper-tables before anything is written
  report_dir = fs::path(suite) / "report";
  for (const char* sub : {"tables", "figures"}) {
    std::error_code ec;
    fs::create_directories(report_dir / sub, ec);
    if (ec)
      throw FileError((report_dir / sub).string(), "",
                      "cannot create the report folder: " + ec.message() + " (is the suite folder writable?)");
  }
}

void ReportContext::csv(const std::string& relative, const Row& header, const std::vector<Row>& rows) {
  std::string content = csv_line(header);
  for (const Row& r : rows) content += csv_line(r);
  text(relative, content);
}

void ReportContext::text(const std::string& relative, const std::string& content) {
  write_text_file_atomically((report_dir / relative).string(), content);
  files.push_back(relative);
}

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

Row concat(Row a, const Row& b) {
  a.insert(a.end(), b.begin(), b.end());
  return a;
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
    for (const auto& cell : r) {
      out += ' ';
      out += cell.empty() ? std::string("–") : md_cell(cell);
      out += " |";
    }
    out += "\n";
  }
  return out;
}

bool is_planetesimal(const AggregateRow& a, const ReportOptions& o) {
  return a.n_particles >= o.planetesimal_min_particles;
}

std::size_t count_planetesimals(const RunData& run, const ReportOptions& o) {
  return static_cast<std::size_t>(std::count_if(run.aggregates.begin(), run.aggregates.end(),
                                                [&](const AggregateRow& a) { return is_planetesimal(a, o); }));
}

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

std::vector<Member> system_members(const RunData& run, const SystemRow& s) {
  std::map<long long, int> group_of;
  for (std::size_t g = 0; g < s.bouncing_groups.size(); ++g)
    for (long long id : s.bouncing_groups[g]) group_of[id] = static_cast<int>(g);
  std::vector<Member> members;
  for (long long id : s.member_ids) {
    auto it = std::find_if(run.aggregates.begin(), run.aggregates.end(), [&](const AggregateRow& a) { return a.id == id; });
    if (it == run.aggregates.end())
      throw FileError((fs::path(run.directory) / "catalogue" / "systems.csv").string(),
                      "system_id " + std::to_string(s.id), "member " + std::to_string(id) + " is not in aggregates.csv");
    members.push_back({it->n_particles, it->mass_kg, group_of.count(id) ? group_of[id] : -1});
  }
  return members;
}

std::vector<SystemPoint> systems_after_cut(const RunData& run, long long cut) {
  std::set<long long> listed;
  std::vector<SystemPoint> out;
  for (const auto& s : run.systems) {
    for (long long id : s.member_ids) listed.insert(id);
    if (auto p = prune_system(system_members(run, s), cut, run.cloud_mass_kg)) out.push_back(*p);
  }
  for (const auto& a : run.aggregates)
    if (!listed.count(a.id) && a.n_particles >= cut) out.push_back({a.mass_kg / run.cloud_mass_kg, 1});
  return out;
}

double particle_radius_m(const RunParameters& p) {
  if (!p.n_particles || !p.cloud_mass_kg || *p.n_particles <= 0) return NAN;
  const double m = *p.cloud_mass_kg / static_cast<double>(*p.n_particles);
  return sphere_radius_m(m, p.particle_density_kg_m3);
}

std::vector<SpinningBody> spinning_planetesimals(const RunData& run, const ReportOptions& o) {
  std::set<long long> members;  // members of multiple systems (paper Sec. 3.6), triples' third members included
  for (const auto& s : run.systems) {
    const std::vector<bool> in = multiple_system_members(system_members(run, s), o.planetesimal_min_particles);
    for (std::size_t k = 0; k < in.size(); ++k)
      if (in[k]) members.insert(s.member_ids[k]);
  }
  std::vector<SpinningBody> out;
  for (const auto& a : run.aggregates) {
    if (!is_planetesimal(a, o) || !a.period_h || !(*a.period_h > 0.0)) continue;
    out.push_back({&a, 24.0 / *a.period_h, members.count(a.id) > 0});
  }
  return out;
}

}  // namespace cairn::stats::report_detail
