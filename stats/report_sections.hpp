#pragma once
// Internals of write_report (stats/report.cpp): the state every report section
// shares and one function per table and per figure. Adding an item to the report:
// write a `void write_...(ReportContext&)` here and list it in report_sections()
// (stats/report.cpp) where its text belongs in report.md.
#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <tuple>
#include <vector>

#include "stats/csv_table.hpp"
#include "stats/report.hpp"
#include "stats/statistics.hpp"
#include "stats/suite_data.hpp"

namespace cairn::stats::report_detail {

using Row = std::vector<std::string>;

// Rows of tables 2-3: one per suite label and contact/rotation setting.
// `extra` holds the values of every other scene key that differs between the runs
// (ReportContext::varied_keys, in that order), so a row never mixes two values of a key.
struct PointKey {
  std::string suite;
  double f, eps_n, eps_t, mu_s, mu_r, mu_t;
  std::vector<std::string> extra;
  auto tie() const { return std::tie(suite, f, eps_n, eps_t, mu_s, mu_r, mu_t, extra); }
  bool operator<(const PointKey& o) const { return tie() < o.tie(); }
};
PointKey point_key(const RunData& r, const std::vector<std::string>& varied_keys);
Row key_cells(const PointKey& k);   // the fixed cells, then the extra values
extern const Row key_header;        // suite, f, eps_n, eps_t, mu_s, mu_r, mu_t (then varied_keys)
// Scene keys ("section.key") whose values differ between the runs, beyond the paper's axes
// (f, eps_n, eps_t, mu_s, mu_r, mu_t) and the per-run seed; a key absent from a scene
// counts as the value "" (the default). Sorted.
std::vector<std::string> varied_scene_keys(const std::vector<const RunData*>& runs);
Row run_cells(const RunData& r);    // the run columns of per-run figure rows
extern const Row run_header;        // run, suite, f, eps_n, eps_t, mu_s

// The published values in data/paper/ (ReportOptions::paper_tables_directory);
// a table is empty when the folder or the file is absent.
struct PaperValues {
  std::optional<CsvTable> suite_parameters;  // table1_suite_parameters.csv
  std::optional<CsvTable> planetesimals;     // table2_planetesimals_per_cloud.csv
  std::optional<CsvTable> binaries;          // table3_binaries_per_cloud.csv
  std::optional<CsvTable> shapes;            // table4_shape_frequency.csv
  std::optional<CsvTable> orbit_classes;     // table5_orbit_classes.csv
  std::optional<CsvTable> headline;          // headline_numbers.csv
};
PaperValues load_paper_values(const ReportOptions& o);
// The `value` cell of a headline_numbers.csv quantity, as published; nullopt when absent.
std::optional<std::string> headline_value(const PaperValues& paper, const std::string& quantity);
// Runs of table 1 (all suites, or one suite label); nullopt without table 1.
std::optional<long long> paper_run_count(const PaperValues& paper, const std::optional<std::string>& suite);

struct FigureEntry {
  std::string stem;  // PNG name without extension
  std::string title;
  std::vector<std::string> csv_files;
};

// The runs of a report: every SUITE/runs/NAME, or the one run of a run folder
// (is_single_run_folder); a single run that is not analysed is an Error saying what to run.
std::vector<RunData> load_report_runs(const std::string& directory, bool single_run);

// "Written by `COMMAND` with cairn V (commit C); ... provenance.json." for report.md's head.
std::string provenance_sentence(const std::string& command_line);

struct ReportContext {
  ReportContext(const std::string& suite_directory, const ReportOptions& options);
  const ReportOptions& o;
  std::string suite_directory;                               // or the run folder when single_run
  bool single_run = false;                                   // is_single_run_folder(suite_directory)
  std::vector<RunData> all_runs;                             // every run folder
  std::vector<const RunData*> runs;                          // the analysed ones
  std::vector<std::string> varied_keys;                      // varied_scene_keys(runs)
  std::map<PointKey, std::vector<const RunData*>> by_point;  // analysed runs per table row
  PaperValues paper;
  std::filesystem::path report_dir;                          // SUITE/report
  std::vector<std::string> files;                            // written, relative to report_dir
  std::vector<FigureEntry> figures;                          // in report order
  std::vector<std::string> figure_notes;                     // paragraphs above the figure list
  std::string md;                                            // report.md so far

  void csv(const std::string& relative, const Row& header, const std::vector<Row>& rows);
  void text(const std::string& relative, const std::string& content);
};

// Number cells: shortest round trip (CSV), fixed digits or 3 significant (Markdown; "–" when undefined).
std::string num(double v);
std::string num(const std::optional<double>& v);
std::string fixed(double v, int digits);
std::string fixed(const std::optional<double>& v, int digits);
std::string sci(const std::optional<double>& v);
Row concat(Row a, const Row& b);
std::string markdown_table(const Row& header, const std::vector<Row>& rows);

bool is_planetesimal(const AggregateRow& a, const ReportOptions& o);
std::size_t count_planetesimals(const RunData& run, const ReportOptions& o);
// Binaries in the paper's sense: not bouncing, both members planetesimals.
std::vector<const BinaryRow*> true_binaries(const RunData& run, const ReportOptions& o);
std::size_t count_binary_systems(const std::vector<const BinaryRow*>& binaries);
const BinaryRow* most_massive(const std::vector<const BinaryRow*>& binaries);
// Systems after a mass cut; planetesimals at or above the cut that no system lists count as
// singles; a bouncing group (systems.csv bouncing_groups) is one member.
std::vector<SystemPoint> systems_after_cut(const RunData& run, long long cut);
// Members (one per listed aggregate, group set for bouncing groups) of a system.
std::vector<Member> system_members(const RunData& run, const SystemRow& s);
double particle_radius_m(const RunParameters& p);

// A planetesimal with a positive period: its spin and whether it is a member of a
// multiple system (>= 2 planetesimal members; a triple's third member included).
struct SpinningBody {
  const AggregateRow* aggregate;
  double spin_rev_per_day;
  bool binary_member;
};
std::vector<SpinningBody> spinning_planetesimals(const RunData& run, const ReportOptions& o);

// Comparability (stats/report_comparability.cpp). The smallest a/R_Hill a binary can have in
// these runs: its members (>= min_particles particles each) touch as solid spheres.
struct ResolvableOrbits {
  bool known = false;      // no run with n_particles and mass: nothing derived
  double any_pair = 0.0;   // lightest member beside the rest of the cloud (the lowest possible)
  double equal_pair = 0.0; // two equal members of min_particles (any equal pair: mass-independent)
  double a_sun_au = 0.0;
};
double contact_a_over_rhill(double n1, double n2, double particle_mass_kg, double density_kg_m3, double a_sun_au);
ResolvableOrbits resolvable_orbits(const std::vector<const RunData*>& runs, long long min_particles);
// The note beside a table-5 row [low, high): "yes", "**partly**: ..." or "**not comparable**: ...".
std::string orbit_class_comparability(const ResolvableOrbits& r, double low, double high);
// The paragraph under table 5 saying where that floor lies and why ("" when unknown).
std::string orbit_floor_note(const ResolvableOrbits& r);

// Sections, in report order (stats/report.cpp lists them).
void write_title(ReportContext& c);
void write_caveat(ReportContext& c);  // the suite file's `caveat`, above the tables
void write_resolution(ReportContext& c);
void write_table2_planetesimals(ReportContext& c);
void write_table3_binaries(ReportContext& c);
void write_table4_shapes(ReportContext& c);
void write_table5_orbit_classes(ReportContext& c);
void write_convergence(ReportContext& c);  // stats/report_convergence.cpp
void write_fig_growth_largest(ReportContext& c);
void write_fig_size_distribution(ReportContext& c);
void write_fig_mf_hmf_per_f(ReportContext& c);
void write_fig_mf_hmf_per_mass_cut(ReportContext& c);
void write_fig_accretion_vs_mass_ratio(ReportContext& c);
void write_fig_orbits_vs_a_over_rhill(ReportContext& c);
void write_fig_radius_ratio_cdf(ReportContext& c);
void write_fig_inclination_cdf(ReportContext& c);
void write_fig_period_vs_accretion_largest(ReportContext& c);
void write_fig_spin_vs_diameter(ReportContext& c);
void write_fig_period_distribution(ReportContext& c);
void write_fig_shape_frequency_per_f(ReportContext& c);
void write_fig_shape_frequency_per_contact(ReportContext& c);
void write_fig_beta_gamma_by_shape(ReportContext& c);
void write_fig_phi_contours(ReportContext& c);
void write_runs_csv(ReportContext& c);
void write_figures_and_pictures(ReportContext& c);
void write_headline_numbers(ReportContext& c);
void write_runs_markdown(ReportContext& c);

}  // namespace cairn::stats::report_detail
