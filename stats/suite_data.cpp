#include "stats/suite_data.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <functional>
#include <map>
#include <sstream>

#include <toml.hpp>

#include "core/error.hpp"
#include "core/scene.hpp"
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
  for (std::size_t r = 0; r < t.rows.size(); ++r) {
    AggregateRow a;
    a.id = cell_integer(t, r, c_id);
    a.n_particles = cell_integer(t, r, c_n);
    a.mass_kg = cell_double(t, r, c_m);
    a.diameter_km = cell_double(t, r, c_d);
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

std::vector<SystemRow> read_systems(const std::string& path) {
  const CsvTable t = read_csv_file(path);
  const auto c_id = require_column(t, "system_id");
  const auto c_members = require_column(t, "member_ids");
  const auto c_frac = require_column(t, "primary_mass_fraction");
  const auto c_groups = find_column(t, "bouncing_groups");  // ';' between groups, ' ' within
  std::vector<SystemRow> out;
  for (std::size_t r = 0; r < t.rows.size(); ++r) {
    SystemRow s;
    s.id = cell_integer(t, r, c_id);
    s.member_ids = parse_member_ids(t, r, c_members);
    s.primary_mass_fraction = cell_double(t, r, c_frac);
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

std::vector<BinaryRow> read_binaries(const std::string& path) {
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
    b.m1_kg = cell_double(t, r, c_m1);
    b.m2_kg = cell_double(t, r, c_m2);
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
  const auto c_ov = find_column(t, "max_overlap_fraction");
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
  run.systems = read_systems((cat / "systems.csv").string());
  run.binaries = read_binaries((cat / "binaries.csv").string());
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
  if (!fs::is_directory(runs_dir))
    throw FileError(runs_dir.string(), "", "no runs/ folder (is this a suite folder written by cairn suite?)");
  std::vector<std::string> dirs;
  for (const auto& entry : fs::directory_iterator(runs_dir))
    if (entry.is_directory()) dirs.push_back(entry.path().string());
  std::sort(dirs.begin(), dirs.end());
  std::vector<RunData> runs;
  for (const auto& d : dirs) runs.push_back(load_run(d));
  return runs;
}

}  // namespace cairn::stats
