// `cairn analyze SNAPSHOT|RUN_DIR [--out DIR] ...`: the arguments, then
// analysis/run_folder.hpp (one snapshot, or a run folder with its growth.csv).
#include <cmath>
#include <filesystem>
#include <iostream>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "analysis/catalogue.hpp"
#include "analysis/catalogue_io.hpp"
#include "analysis/persistence.hpp"
#include "analysis/run_folder.hpp"
#include "cli/commands.hpp"
#include "cli/option_checks.hpp"
#include "cli/provenance.hpp"
#include "render/xdmf.hpp"
#include "core/error.hpp"
#include "core/folder_lock.hpp"
#include "core/units.hpp"
#include "core/text.hpp"

namespace cairn::cli {

namespace {

namespace fs = std::filesystem;

struct AnalyzeOptions {
  std::string input;
  std::string out;
  std::size_t min_particles = 10;
  double contact_tolerance = 1.0e-2;
  double hill_factor = 1.0;
  double bulk_density_kg_m3 = 660.0;
  int max_multiplicity = 0;
  bool no_stability = false;
  double a_sun_au = 0.0;
  double cloud_mass_kg = 0.0;
  std::string reference_axis;
  bool final_only = false;
  std::string hill_cut = "if-tides";
  std::string pair_order = "shortest-period";
  std::string planetesimal_criterion = "particles";
  double planetesimal_min_mass_kg = kPaperPlanetesimalMinMassKg;
  int persistence = PersistenceParams{}.required_snapshots;
  double length_unit_m = 0.0, mass_unit_kg = 0.0, time_unit_s = 0.0;
  // Which optional flags were given.
  CLI::Option* a_sun_flag = nullptr;
  CLI::Option* mass_flag = nullptr;
  CLI::Option* axis_flag = nullptr;
  CLI::Option* cap_flag = nullptr;
  CLI::Option* length_flag = nullptr;
  CLI::Option* mass_unit_flag = nullptr;
  CLI::Option* time_flag = nullptr;
};

SnapshotAnalysisOptions analysis_options(const AnalyzeOptions& o) {
  SnapshotAnalysisOptions a;
  a.params.aggregates.min_particles = o.min_particles;
  a.params.aggregates.contact_tolerance = o.contact_tolerance;
  a.params.hill_factor = o.hill_factor;
  a.params.bulk_density_kg_m3 = o.bulk_density_kg_m3;
  if (*o.cap_flag) a.params.max_multiplicity = o.max_multiplicity;
  a.params.check_stability = !o.no_stability;
  a.params.hill_cut = o.hill_cut == "always" ? HillCut::always : o.hill_cut == "never" ? HillCut::never : HillCut::if_tides;
  a.params.pair_order = o.pair_order == "most-bound" ? PairOrder::most_bound : PairOrder::shortest_period;
  a.params.planetesimal_criterion = o.planetesimal_criterion == "mass"   ? PlanetesimalCriterion::mass
                                    : o.planetesimal_criterion == "both" ? PlanetesimalCriterion::both
                                                                         : PlanetesimalCriterion::particles;
  a.params.planetesimal_min_mass_kg = o.planetesimal_min_mass_kg;
  a.params.persistence.required_snapshots = o.persistence;
  if (*o.length_flag) a.load.length_unit_m = o.length_unit_m;
  if (*o.mass_unit_flag) a.load.mass_unit_kg = o.mass_unit_kg;
  if (*o.time_flag) a.load.time_unit_s = o.time_unit_s;
  if (*o.mass_flag) a.cloud_mass_kg = o.cloud_mass_kg;
  if (*o.a_sun_flag) a.a_sun_m = o.a_sun_au * units::AU_m;
  if (*o.axis_flag) a.reference_axis = parse_vec3(o.reference_axis, "--reference-axis");
  a.command_line = command_line();
  return a;
}

void print_line(const std::string& line) { std::cerr << line << "\n"; }

void report(const std::string& prefix, const std::string& file, const Catalogue& c) {
  int n_multiple = 0;
  for (const SystemRecord& s : c.systems) n_multiple += s.multiplicity > 1;
  std::cerr << prefix << file << ": t = " << c.time_s << " s, " << c.n_particles << " particles, "
            << c.aggregate_mass_kg.size() << " aggregates, " << c.planetesimals.size()
            << " planetesimals, " << n_multiple << " multiple systems, largest "
            << c.largest_mass_kg() / c.cloud.mass_kg << " of the cloud\n";
}

void run_analyze(const AnalyzeOptions& o) {
  const fs::path input(o.input);
  if (!fs::exists(input)) throw FileError(o.input, "", "no such file or folder");
  const SnapshotAnalysisOptions options = analysis_options(o);
  if (!fs::is_directory(input)) {
    const std::string out =
        o.out.empty() ? (input.parent_path() / (snapshot_stem(o.input) + "_catalogue")).string() : o.out;
    const Catalogue c = analyze_snapshot_file(o.input, options, true, print_line);
    fs::create_directories(out);  // the lock lives in it: one writer per catalogue folder
    const FolderLock lock(out, "cairn analyze " + o.input);
    write_catalogue(out, c, {options.command_line, o.input});
    report("", o.input, c);
    std::cerr << "catalogue written to " << out << "\n";
    return;
  }
  const fs::path out = o.out.empty() ? input / "catalogue" : fs::path(o.out);
  analyze_run_folder(o.input, out.string(), options, o.final_only, print_line,
                     [](std::size_t k, std::size_t n, const std::string& file, const Catalogue& c) {
                       report("[" + std::to_string(k) + "/" + std::to_string(n) + "] ", file, c);
                     });
  std::cerr << "catalogues written to " << out.string() << "\n";
  if (o.out.empty()) {  // the XDMF points into RUN_DIR/catalogue/<stem>/ for the aggregate ids
    try {
      std::cerr << "ParaView/VisIt time series: " << render::write_xdmf(o.input, {}, command_line()).path << "\n";
    } catch (const std::exception& e) {
      std::cerr << "note: no snapshots.xmf written: " << e.what() << "\n";
    }
  }
}

}  // namespace

void add_analyze_command(CLI::App& app) {
  auto o = std::make_shared<AnalyzeOptions>();
  auto* sub = app.add_subcommand(
      "analyze", R"help(Catalogue one snapshot or every snapshot of a run: aggregates (touching spheres), planetesimals
(>= --min-particles), bound systems and mutual orbits, spins and shapes. Writes aggregates.csv,
systems.csv, binaries.csv, orbits.csv, summary.csv, catalogue.h5 and provenance.json (this command,
the cairn version and commit). For a RUN_DIR: DIR/<snapshot>/ per snapshot, the final one also in
DIR/, and DIR/growth.csv.)help");
  sub->add_option("input", o->input, "snapshot file (any supported format) or run folder")->required();
  sub->add_option("--out", o->out,
                  "output folder (default: RUN_DIR/catalogue, or <stem>_catalogue/ next to a SNAPSHOT)");
  sub->add_option("--min-particles", o->min_particles, "particles needed for a planetesimal (default 10)")
      ->check(CLI::Range(std::size_t{1}, std::size_t{1000000000}));
  sub->add_option("--contact-tolerance", o->contact_tolerance,
                  "spheres touch when |x_i - x_j| <= (r_i + r_j)(1 + tol) (default 0.01)")
      ->check(non_negative_finite());
  sub->add_option("--hill-factor", o->hill_factor, "bound pairs need a < f R_Hill (default 1)")
      ->check(positive_finite());
  sub->add_option("--bulk-density-kg-m3", o->bulk_density_kg_m3,
                  "bulk density of the shape ellipsoid and of omega_d (default 660)")
      ->check(positive_finite());
  o->cap_flag = sub->add_option("--max-multiplicity", o->max_multiplicity,
                                "largest system allowed (default: no cap)")
                    ->check(CLI::Range(2, 1 << 30))
                    ->default_str("no cap");
  sub->add_flag("--no-stability", o->no_stability, "skip the Mardling-Aarseth test when systems grow");
  o->a_sun_flag = sub->add_option("--a-sun-au", o->a_sun_au,
                                  "heliocentric distance (AU) for the Hill radius; overrides /cloud")
                      ->check(positive_finite())
                      ->default_str("/cloud");
  o->mass_flag = sub->add_option("--cloud-mass-kg", o->cloud_mass_kg,
                                 "cloud mass (kg) for mass fractions; overrides /cloud")
                     ->check(positive_finite())
                     ->default_str("/cloud");
  o->axis_flag = sub->add_option("--reference-axis", o->reference_axis,
                                 "x,y,z: axis for inclinations (default: /cloud's angular momentum, else +z)");
  sub->add_option("--hill-cut", o->hill_cut,
                  "bound pairs need a < f R_Hill: if-tides (only when the snapshot has the solar tide), always, never")
      ->capture_default_str()->check(CLI::IsMember({"if-tides", "always", "never"}));
  sub->add_option("--pair-order", o->pair_order,
                  "hierarchy pairing: shortest-period (keeps moons of binary members) or most-bound")
      ->capture_default_str()->check(CLI::IsMember({"shortest-period", "most-bound"}));
  sub->add_option("--planetesimal-criterion", o->planetesimal_criterion,
                  "particles (>= --min-particles), mass (>= --planetesimal-min-mass-kg) or both")
      ->capture_default_str()->check(CLI::IsMember({"particles", "mass", "both"}));
  sub->add_option("--planetesimal-min-mass-kg", o->planetesimal_min_mass_kg,
                  "mass threshold of the mass criteria (default: 10 paper particles)")
      ->capture_default_str()->check(positive_finite());
  sub->add_option("--persistence", o->persistence,
                  "a RUN_DIR pair counts as bound when bound in the last K analysed snapshots (1: single snapshot)")
      ->capture_default_str()->check(CLI::Range(1, 1000));
  sub->add_flag("--final-only", o->final_only, "for a RUN_DIR, analyse only the last snapshot (no growth.csv)");
  o->length_flag = sub->add_option("--length-unit-m", o->length_unit_m, "code length unit of a foreign file")
                       ->check(positive_finite())
                       ->default_str("the format's");
  o->mass_unit_flag = sub->add_option("--mass-unit-kg", o->mass_unit_kg, "code mass unit of a foreign file")
                          ->check(positive_finite())
                          ->default_str("the format's");
  o->time_flag = sub->add_option("--time-unit-s", o->time_unit_s, "code time unit of a foreign file")
                     ->check(positive_finite())
                     ->default_str("from G");
  sub->callback([o] { run_analyze(*o); });
}

}  // namespace cairn::cli
