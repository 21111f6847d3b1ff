#pragma once
// Loading an analysed suite folder (docs/suite.md): each run's scene
// parameters, its catalogue tables, growth curve and diagnostics summary.
// Columns are found by header name; a missing required column is an error that
// names the file and the column.
#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "core/scene.hpp"

namespace cairn::stats {

struct RunParameters {                 // RUN/scene.toml through the scene parser (core/scene.hpp)
  double f_rotation = CloudParams{}.f_rotation;  // [cloud]; defaults: the parser's
  double eps_n = ContactParams{}.eps_n, eps_t = ContactParams{}.eps_t;  // [contacts]
  double mu_s = ContactParams{}.mu_s, mu_r = ContactParams{}.mu_r, mu_t = ContactParams{}.mu_t;
  std::optional<long long> n_particles;      // [cloud] n_particles; empty without [cloud]
  std::optional<double> cloud_mass_kg;       // [cloud] mass_kg; empty without [cloud]
  double particle_density_kg_m3 = CloudParams{}.particle_density_kg_m3;  // [cloud]
  std::optional<double> dt_s;                // empty: "auto"
  std::optional<double> k_n;                 // [contacts] k_n
  std::optional<double> max_overlap;         // [contacts] max_overlap
  std::optional<double> t_end_s;
  std::optional<long long> seed;             // [run] seed (the parser's default when absent)
  // Every leaf key of the scene as "section.key" -> its TOML text (nested tables joined by
  // '.'), so the report can group runs by every key that differs between them.
  std::map<std::string, std::string> scene_values;
};
// Throws SceneError naming the file and key when the scene is not a valid Cairn scene.
RunParameters read_run_parameters(const std::string& scene_path);

struct AggregateRow {
  long long id = 0;
  long long n_particles = 0;
  double mass_kg = 0.0;
  double diameter_km = 0.0;
  std::optional<double> period_h;
  std::optional<double> beta, gamma, Omega, phi_min_deg;
  std::string shape_class;
  std::string rotation_mode;           // SAM / LAM / ...; empty when the column is absent
};

struct SystemRow {
  long long id = 0;
  std::vector<long long> member_ids;
  double primary_mass_fraction = 0.0;
  std::vector<std::vector<long long>> bouncing_groups;  // aggregates that count as one member (optional column)
};

struct BinaryRow {
  long long system_id = 0, primary_id = 0, secondary_id = 0;
  double m1_kg = 0.0, m2_kg = 0.0;
  double a_km = 0.0, e = 0.0, i_deg = 0.0, a_over_rhill = 0.0;
  bool bouncing = false;
  std::string category;
};

struct GrowthPoint {
  double time_s = 0.0;
  double largest_mass_fraction = 0.0;
};

struct RunAccuracy {                   // from RUN/diagnostics.csv
  std::optional<double> wall_s;                     // largest wall_s
  std::optional<double> relative_energy_error;      // max |E - E0| / |E0|
  std::optional<double> relative_angular_momentum_error;  // max |L - L0| / |L0|
  std::optional<double> max_overlap_fraction;
  std::optional<double> time_reached_s;
  std::optional<double> dt_used_s;                  // time_s / step of the last row with step > 0
  std::size_t n_rows = 0;
};
RunAccuracy read_run_accuracy(const std::string& diagnostics_path);

struct RunData {
  std::string name;
  std::string suite_label;
  std::string directory;
  RunParameters parameters;
  bool analysed = false;               // catalogue/ holds the three tables
  std::string problem;                 // why not analysed (empty when analysed)
  double cloud_mass_kg = 0.0;          // M_cloud used for fractions
  std::vector<AggregateRow> aggregates;
  std::vector<SystemRow> systems;
  std::vector<BinaryRow> binaries;     // every row, bouncing included
  std::vector<GrowthPoint> growth;     // empty when catalogue/growth.csv is absent
  std::optional<RunAccuracy> accuracy; // empty when diagnostics.csv is absent
};

// Reads one run folder; a folder without catalogue/ gives analysed = false.
RunData load_run(const std::string& run_directory);
// Every folder in SUITE/runs/, and every run SUITE/runs.txt lists whose folder is gone
// (analysed = false, problem "run folder missing ..."), sorted by name. Checks each
// catalogue as it reads it: a repeated aggregate or system id, a mass that is not > 0,
// a member, primary or secondary that is not an aggregate of aggregates.csv, or a row
// with a cell missing is a FileError naming the file,
// row and column. Throws FileError when runs/ is missing.
std::vector<RunData> load_suite_runs(const std::string& suite_directory);

}  // namespace cairn::stats
