#include "stats/suite_data.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <set>
#include <sstream>

#include <toml.hpp>

#include "core/error.hpp"
#include "core/scene.hpp"
#include "core/text.hpp"
#include "stats/csv_table.hpp"
#include "stats/suite.hpp"

namespace cairn::stats {

namespace fs = std::filesystem;

namespace {

std::vector<long long> parse_member_ids(const CsvTable& t, std::size_t row, std::size_t column) {
  std::vector<long long> ids;
  std::string cell = t.rows[row][column];
  std::stringstream in(cell);
  std::string item;
  while (std::getline(in, item, ';')) {
    const auto first = item.find_first_not_of(" \t");
    if (first == std::string::npos) continue;
    item = item.substr(first, item.find_last_not_of(" \t") - first + 1);
    try {
      std::size_t used = 0;
      const long long id = std::stoll(item, &used);
      if (used != item.size()) throw std::invalid_argument(item);
      ids.push_back(id);
    } catch (const std::exception&) {
      throw FileError(t.path, "row " + std::to_string(row + 2) + ", column '" + t.header[column] + "'",
                      "'" + item + "' is not an aggregate id (expected ';'-separated integers)");
    }
  }
  if (ids.empty())
    throw FileError(t.path, "row " + std::to_string(row + 2) + ", column '" + t.header[column] + "'",
                    "no member ids");
  return ids;
}

std::string row_column(const CsvTable& t, std::size_t row, std::size_t column) {
  return "row " + std::to_string(row + 2) + ", column '" + t.header[column] + "'";
}

// A mass or size cell: a finite number > 0 (>= 0 when zero_ok).
double positive_cell(const CsvTable& t, std::size_t row, std::size_t column, bool zero_ok = false) {
  const double v = cell_double(t, row, column);
  if (!std::isfinite(v) || v < 0.0 || (!zero_ok && v == 0.0))
    throw FileError(t.path, row_column(t, row, column),
                    "'" + t.rows[row][column] + "' must be a finite number " + (zero_ok ? ">= 0" : "> 0"));
  return v;
}

// An id that must not repeat within its column (a duplicated row would count twice).
void check_unique(std::map<long long, std::size_t>& seen, long long id, const CsvTable& t, std::size_t row,
                  std::size_t column) {
  const auto [it, fresh] = seen.emplace(id, row);
  if (!fresh)
    throw FileError(t.path, row_column(t, row, column),
                    std::to_string(id) + " repeats row " + std::to_string(it->second + 2) + " (duplicated row?)");
}

// The lines of a text file (a trailing CR dropped); FileError when it cannot be read.
std::vector<std::string> read_lines(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw FileError(path, "", "cannot open for reading");
  std::vector<std::string> lines;
  for (std::string line; std::getline(in, line);) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    lines.push_back(line);
  }
  return lines;
}

std::optional<double> optional_column_value(const CsvTable& t, std::size_t row, const std::optional<std::size_t>& c) {
  if (!c) return std::nullopt;
  return cell_optional_double(t, row, *c);
}

std::vector<AggregateRow> read_aggregates(const std::string& path) {
  const CsvTable t = read_csv_file(path);
  const auto c_id = require_column(t, "aggregate_id");
  const auto c_n = require_column(t, "n_particles");
  const auto c_m = require_column(t, "mass_kg");
  const auto c_d = require_column(t, "diameter_km");
  const auto c_p = find_column(t, "period_h");
  const auto c_beta = find_column(t, "beta");
  const auto c_gamma = find_column(t, "gamma");
  const auto c_omega = find_column(t, "Omega");
  const auto c_phi = find_column(t, "phi_min_deg");
  const auto c_shape = find_column(t, "shape_class");
  const auto c_mode = find_column(t, "rotation_mode");
  std::vector<AggregateRow> out;
  std::map<long long, std::size_t> seen;
  for (std::size_t r = 0; r < t.rows.size(); ++r) {
    AggregateRow a;
    a.id = cell_integer(t, r, c_id);
    if (a.id < 0) throw FileError(path, row_column(t, r, c_id), "an aggregate id is >= 0");
    check_unique(seen, a.id, t, r, c_id);
    a.n_particles = cell_integer(t, r, c_n);
    if (a.n_particles < 1) throw FileError(path, row_column(t, r, c_n), "an aggregate has at least one particle");
    a.mass_kg = positive_cell(t, r, c_m);
    a.diameter_km = positive_cell(t, r, c_d, true);
    a.period_h = optional_column_value(t, r, c_p);
    a.beta = optional_column_value(t, r, c_beta);
    a.gamma = optional_column_value(t, r, c_gamma);
    a.Omega = optional_column_value(t, r, c_omega);
    a.phi_min_deg = optional_column_value(t, r, c_phi);
    if (c_shape) a.shape_class = t.rows[r][*c_shape];
    if (c_mode) a.rotation_mode = t.rows[r][*c_mode];
    out.push_back(a);
  }
  return out;
}

// `aggregates`: the ids of aggregates.csv; every member and primary must be one of them.
std::vector<SystemRow> read_systems(const std::string& path, const std::map<long long, std::size_t>& aggregates) {
  const CsvTable t = read_csv_file(path);
  const auto c_id = require_column(t, "system_id");
  const auto c_members = require_column(t, "member_ids");
  const auto c_frac = require_column(t, "primary_mass_fraction");
  const auto c_primary = find_column(t, "primary_id");
  const auto c_groups = find_column(t, "bouncing_groups");  // ';' between groups, ' ' within
  std::vector<SystemRow> out;
  std::map<long long, std::size_t> seen;
  for (std::size_t r = 0; r < t.rows.size(); ++r) {
    SystemRow s;
    s.id = cell_integer(t, r, c_id);
    check_unique(seen, s.id, t, r, c_id);
    s.member_ids = parse_member_ids(t, r, c_members);
    for (long long id : s.member_ids)
      if (!aggregates.count(id))
        throw FileError(path, row_column(t, r, c_members),
                        "member " + std::to_string(id) + " is not an aggregate_id of aggregates.csv");
    if (c_primary) {
      const long long primary = cell_integer(t, r, *c_primary);
      if (std::find(s.member_ids.begin(), s.member_ids.end(), primary) == s.member_ids.end())
        throw FileError(path, row_column(t, r, *c_primary),
                        "primary " + std::to_string(primary) + " is not one of the system's member_ids");
    }
    s.primary_mass_fraction = positive_cell(t, r, c_frac);
    if (c_groups && !t.rows[r][*c_groups].empty()) {
      std::stringstream groups(t.rows[r][*c_groups]);
      std::string group;
      while (std::getline(groups, group, ';')) {
        std::stringstream in(group);
        std::vector<long long> ids;
        long long id = 0;
        while (in >> id) ids.push_back(id);
        if (!in.eof() || ids.empty())
          throw FileError(t.path, "row " + std::to_string(r + 2) + ", column 'bouncing_groups'",
                          "'" + group + "' is not a space-separated list of aggregate ids");
        s.bouncing_groups.push_back(std::move(ids));
      }
    }
    out.push_back(s);
  }
  return out;
}

// Primaries and secondaries must be aggregates of aggregates.csv.
std::vector<BinaryRow> read_binaries(const std::string& path, const std::map<long long, std::size_t>& aggregates) {
  const CsvTable t = read_csv_file(path);
  const auto c_sys = require_column(t, "system_id");
  const auto c_p = require_column(t, "primary_id");
  const auto c_s = require_column(t, "secondary_id");
  const auto c_m1 = require_column(t, "m1_kg");
  const auto c_m2 = require_column(t, "m2_kg");
  const auto c_a = require_column(t, "a_km");
  const auto c_e = require_column(t, "e");
  const auto c_i = require_column(t, "i_deg");
  const auto c_ar = require_column(t, "a_over_RHill");
  const auto c_b = require_column(t, "bouncing");
  const auto c_cat = find_column(t, "category");
  std::vector<BinaryRow> out;
  for (std::size_t r = 0; r < t.rows.size(); ++r) {
    BinaryRow b;
    b.system_id = cell_integer(t, r, c_sys);
    b.primary_id = cell_integer(t, r, c_p);
    b.secondary_id = cell_integer(t, r, c_s);
    for (const auto& [id, c] : {std::pair{b.primary_id, c_p}, std::pair{b.secondary_id, c_s}})
      if (!aggregates.count(id))
        throw FileError(path, row_column(t, r, c),
                        std::to_string(id) + " is not an aggregate_id of aggregates.csv");
    if (b.primary_id == b.secondary_id)
      throw FileError(path, row_column(t, r, c_s), "the secondary is the primary");
    b.m1_kg = positive_cell(t, r, c_m1);
    b.m2_kg = positive_cell(t, r, c_m2);
    b.a_km = cell_double(t, r, c_a);
    b.e = cell_double(t, r, c_e);
    b.i_deg = cell_double(t, r, c_i);
    b.a_over_rhill = cell_double(t, r, c_ar);
    const long long bouncing = cell_integer(t, r, c_b);
    if (bouncing != 0 && bouncing != 1)
      throw FileError(path, "row " + std::to_string(r + 2) + ", column 'bouncing'", "must be 0 or 1");
    b.bouncing = bouncing == 1;
    if (c_cat) b.category = t.rows[r][*c_cat];
    out.push_back(b);
  }
  return out;
}

std::vector<GrowthPoint> read_growth(const std::string& path) {
  const CsvTable t = read_csv_file(path);
  const auto c_t = require_column(t, "time_s");
  const auto c_f = require_column(t, "largest_mass_fraction");
  std::vector<GrowthPoint> out;
  for (std::size_t r = 0; r < t.rows.size(); ++r) out.push_back({cell_double(t, r, c_t), cell_double(t, r, c_f)});
  std::sort(out.begin(), out.end(), [](const GrowthPoint& a, const GrowthPoint& b) { return a.time_s < b.time_s; });
  return out;
}

}  // namespace

RunParameters read_run_parameters(const std::string& scene_path) {
  // The scene parser's own defaults and checks (core/scene.hpp): a run folder's scene
  // is read exactly as `cairn run` read it.
  const Scene scene = parse_scene_file(scene_path);
  const CloudParams cloud = scene.cloud.value_or(CloudParams{});
  const ContactParams contacts = scene.contacts.value_or(ContactParams{});
  RunParameters p;
  // Every leaf value of the scene text, for grouping runs by the keys that differ.
  std::function<void(const toml::value&, const std::string&)> flatten = [&](const toml::value& v,
                                                                          const std::string& prefix) {
    if (v.is_table()) {
      for (const auto& [k, x] : v.as_table()) flatten(x, prefix.empty() ? k : prefix + "." + k);
    } else {
      std::ostringstream text;
      text << v;
      std::string t = text.str();
      while (!t.empty() && (t.back() == '\n' || t.back() == ' ')) t.pop_back();
      p.scene_values[prefix] = t;
    }
  };
  {
    require_utf8(scene.source_text, scene_path);
    std::istringstream in(scene.source_text);
    flatten(toml::parse(in, scene_path), "");
  }
  p.f_rotation = cloud.f_rotation;
  p.particle_density_kg_m3 = cloud.particle_density_kg_m3;
  if (scene.cloud) {  // no [cloud]: the particles come from a snapshot (initial = ...)
    p.n_particles = static_cast<long long>(cloud.n_particles);
    p.cloud_mass_kg = cloud.mass_kg;
  }
  p.eps_n = contacts.eps_n;
  p.eps_t = contacts.eps_t;
  p.mu_s = contacts.mu_s;
  p.mu_r = contacts.mu_r;
  p.mu_t = contacts.mu_t;
  p.k_n = contacts.k_n;
  p.max_overlap = contacts.max_overlap;
  p.dt_s = scene.run.dt_s;
  p.t_end_s = scene.run.t_end_s;
  p.seed = static_cast<long long>(scene.run.seed);
  return p;
}

RunAccuracy read_run_accuracy(const std::string& diagnostics_path) {
  const CsvTable t = read_csv_file(diagnostics_path);
  RunAccuracy acc;
  acc.n_rows = t.rows.size();
  if (t.rows.empty()) return acc;
  const auto c_time = find_column(t, "time_s");
  const auto c_wall = find_column(t, "wall_s");
  const auto c_e = find_column(t, "total_J");
  const auto c_lx = find_column(t, "angular_momentum_x_kg_m2_s");
  const auto c_ly = find_column(t, "angular_momentum_y_kg_m2_s");
  const auto c_lz = find_column(t, "angular_momentum_z_kg_m2_s");
  // The peak overlap: the running maximum over every step (issue 11) where the run wrote it,
  // else the largest sampled row (runs written before that column existed).
  auto c_ov = find_column(t, "running_max_overlap_fraction");
  if (!c_ov) c_ov = find_column(t, "max_overlap_fraction");
  auto max_of = [&](std::size_t c) {
    std::optional<double> m;
    for (std::size_t r = 0; r < t.rows.size(); ++r)
      if (auto v = cell_optional_double(t, r, c)) m = m ? std::max(*m, *v) : *v;
    return m;
  };
  if (c_wall) acc.wall_s = max_of(*c_wall);
  const auto c_step = find_column(t, "step");
  if (c_time && c_step) {
    for (std::size_t r = t.rows.size(); r-- > 0;) {
      const auto step = cell_optional_double(t, r, *c_step);
      const auto time = cell_optional_double(t, r, *c_time);
      if (step && time && *step > 0.0) {
        acc.dt_used_s = *time / *step;
        break;
      }
    }
  }
  if (c_time) acc.time_reached_s = max_of(*c_time);
  if (c_ov) acc.max_overlap_fraction = max_of(*c_ov);
  if (c_e) {
    const double e0 = cell_double(t, 0, *c_e);
    if (e0 != 0.0) {
      double worst = 0.0;
      for (std::size_t r = 0; r < t.rows.size(); ++r)
        worst = std::max(worst, std::abs(cell_double(t, r, *c_e) - e0) / std::abs(e0));
      acc.relative_energy_error = worst;
    }
  }
  if (c_lx && c_ly && c_lz) {
    const double l0[3] = {cell_double(t, 0, *c_lx), cell_double(t, 0, *c_ly), cell_double(t, 0, *c_lz)};
    const double n0 = std::sqrt(l0[0] * l0[0] + l0[1] * l0[1] + l0[2] * l0[2]);
    if (n0 > 0.0) {
      double worst = 0.0;
      for (std::size_t r = 0; r < t.rows.size(); ++r) {
        const double d[3] = {cell_double(t, r, *c_lx) - l0[0], cell_double(t, r, *c_ly) - l0[1],
                             cell_double(t, r, *c_lz) - l0[2]};
        worst = std::max(worst, std::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]) / n0);
      }
      acc.relative_angular_momentum_error = worst;
    }
  }
  return acc;
}

RunData load_run(const std::string& run_directory) {
  RunData run;
  const fs::path dir(run_directory);
  run.directory = run_directory;
  run.name = dir.filename().string();
  run.suite_label = suite_label_from_run_name(run.name);
  const fs::path scene = dir / "scene.toml";
  if (!fs::exists(scene)) {
    run.problem = "no scene.toml";
    return run;
  }
  run.parameters = read_run_parameters(scene.string());
  if (fs::exists(dir / "diagnostics.csv")) run.accuracy = read_run_accuracy((dir / "diagnostics.csv").string());
  const fs::path cat = dir / "catalogue";
  for (const char* needed : {"aggregates.csv", "systems.csv", "binaries.csv"}) {
    if (!fs::exists(cat / needed)) {
      run.problem = std::string("not analysed (no catalogue/") + needed + ")";
      return run;
    }
  }
  run.aggregates = read_aggregates((cat / "aggregates.csv").string());
  std::map<long long, std::size_t> aggregate_ids;
  for (std::size_t k = 0; k < run.aggregates.size(); ++k) aggregate_ids[run.aggregates[k].id] = k;
  run.systems = read_systems((cat / "systems.csv").string(), aggregate_ids);
  run.binaries = read_binaries((cat / "binaries.csv").string(), aggregate_ids);
  if (fs::exists(cat / "growth.csv")) run.growth = read_growth((cat / "growth.csv").string());
  run.analysed = true;

  // M_cloud: the scene's [cloud] mass; otherwise implied by a system's m1 / (m1 / M_cloud);
  // otherwise the total aggregate mass.
  if (run.parameters.cloud_mass_kg) {
    run.cloud_mass_kg = *run.parameters.cloud_mass_kg;
  } else {
    std::map<long long, double> mass;
    for (const auto& a : run.aggregates) mass[a.id] = a.mass_kg;
    for (const auto& s : run.systems) {
      double m1 = 0.0;
      for (long long id : s.member_ids)
        if (mass.count(id)) m1 = std::max(m1, mass[id]);
      if (m1 > 0.0 && s.primary_mass_fraction > 0.0) {
        run.cloud_mass_kg = m1 / s.primary_mass_fraction;
        break;
      }
    }
    if (run.cloud_mass_kg <= 0.0)
      for (const auto& a : run.aggregates) run.cloud_mass_kg += a.mass_kg;
  }
  if (!(run.cloud_mass_kg > 0.0)) throw FileError(scene.string(), "[cloud] mass_kg", "cloud mass must be > 0");
  return run;
}

std::vector<RunData> load_suite_runs(const std::string& suite_directory) {
  const fs::path runs_dir = fs::path(suite_directory) / "runs";
  std::error_code ec;
  if (!fs::is_directory(runs_dir, ec))
    throw FileError(runs_dir.string(), "", "no runs/ folder (is this a suite folder written by cairn suite?)");
  std::set<std::string> names;
  for (const auto& entry : fs::directory_iterator(runs_dir))
    if (entry.is_directory()) names.insert(entry.path().filename().string());
  // SUITE/runs.txt (written by cairn suite) lists every run of the suite: a listed run
  // whose folder is gone is reported as missing, not left out of the count.
  std::set<std::string> missing;
  const fs::path list = fs::path(suite_directory) / "runs.txt";
  if (fs::exists(list, ec)) {
    for (const auto& line : read_lines(list.string())) {
      if (line.empty()) continue;
      if (!names.count(line)) missing.insert(line);
    }
  }
  std::vector<RunData> runs;
  std::set<std::string> all = names;
  all.insert(missing.begin(), missing.end());
  for (const auto& name : all) {
    if (missing.count(name)) {
      RunData run;
      run.name = name;
      run.directory = (runs_dir / name).string();
      run.suite_label = suite_label_from_run_name(name);
      run.problem = "run folder missing (listed in runs.txt, no runs/" + name + "/)";
      runs.push_back(std::move(run));
      continue;
    }
    runs.push_back(load_run((runs_dir / name).string()));
  }
  return runs;
}

}  // namespace cairn::stats
