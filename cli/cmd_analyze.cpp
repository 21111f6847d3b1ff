// `cairn analyze SNAPSHOT|RUN_DIR [--out DIR] ...`: contacts -> aggregates ->
// planetesimals, bound systems, mutual orbits, spins and shapes (analysis/).
// A RUN_DIR is analysed snapshot by snapshot: DIR/<stem>/ for each, the final
// snapshot's catalogue also in DIR/, and DIR/growth.csv (one row per snapshot).
#include <cmath>
#include <filesystem>
#include <iostream>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "analysis/catalogue.hpp"
#include "analysis/catalogue_io.hpp"
#include "cli/commands.hpp"
#include "core/atomic_file.hpp"
#include "core/error.hpp"
#include "core/formats.hpp"
#include "core/units.hpp"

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

Vec3 parse_axis(const std::string& text) {
  std::stringstream ss(text);
  std::string item;
  std::vector<double> v;
  while (std::getline(ss, item, ',')) {
    try {
      std::size_t used = 0;
      v.push_back(std::stod(item, &used));
      if (used != item.size()) throw std::invalid_argument(item);
    } catch (const std::exception&) {
      throw Error("--reference-axis: cannot read '" + item + "' as a number (expected x,y,z)");
    }
  }
  if (v.size() != 3) throw Error("--reference-axis: expected three numbers x,y,z, got '" + text + "'");
  const Vec3 axis(v[0], v[1], v[2]);
  if (!axis.allFinite() || !(axis.norm() > 0.0))
    throw Error("--reference-axis: must be a finite nonzero vector, got '" + text + "'");
  return axis;
}

// Flags override /cloud; without either, mass and a_sun are an error naming the flags.
CloudReference cloud_reference(const AnalyzeOptions& o, const Snapshot& s, const std::string& file) {
  CloudReference c;
  if (s.cloud) {
    c.mass_kg = s.cloud->mass_kg;
    c.a_sun_m = s.cloud->a_sun_m;
    c.reference_axis = s.cloud->angular_momentum_direction;
  }
  if (*o.mass_flag) c.mass_kg = o.cloud_mass_kg;
  if (*o.a_sun_flag) c.a_sun_m = o.a_sun_au * units::AU_m;
  if (*o.axis_flag) c.reference_axis = parse_axis(o.reference_axis);
  std::string missing;
  if (!(c.mass_kg > 0.0)) missing += " --cloud-mass-kg M";
  if (!(c.a_sun_m > 0.0)) missing += " --a-sun-au X";
  if (!missing.empty())
    throw Error(file + ": no /cloud group gives the cloud mass and heliocentric distance; pass" + missing);
  return c;
}

// Folder name for a snapshot: its stem, or its whole name when the "extension" is
// a step number (PKDGRAV's ss.000100000).
std::string snapshot_stem(const std::string& file) {
  const fs::path p(file);
  const std::string ext = p.extension().string();
  const bool numeric = ext.size() > 1 && ext.find_first_not_of("0123456789", 1) == std::string::npos;
  return numeric ? p.filename().string() : p.stem().string();
}

AnalysisParams analysis_params(const AnalyzeOptions& o) {
  AnalysisParams p;
  p.aggregates.min_particles = o.min_particles;
  p.aggregates.contact_tolerance = o.contact_tolerance;
  p.hill_factor = o.hill_factor;
  p.bulk_density_kg_m3 = o.bulk_density_kg_m3;
  if (*o.cap_flag) p.max_multiplicity = o.max_multiplicity;
  p.check_stability = !o.no_stability;
  return p;
}

Catalogue analyze_file(const AnalyzeOptions& o, const std::string& file, bool print_notes) {
  LoadOptions lo;
  if (*o.length_flag) lo.length_unit_m = o.length_unit_m;
  if (*o.mass_unit_flag) lo.mass_unit_kg = o.mass_unit_kg;
  if (*o.time_flag) lo.time_unit_s = o.time_unit_s;
  const LoadedSnapshot loaded = load_snapshot_any(file, lo);
  if (print_notes)
    for (const std::string& n : loaded.notes) std::cerr << "note: " << file << ": " << n << "\n";
  if (!loaded.has_velocity)
    std::cerr << "warning: " << file << ": the file holds no velocities (read as zero): bound systems, "
                 "orbits and spins in this catalogue are not meaningful\n";
  if (!loaded.has_spin && print_notes)
    std::cerr << "note: " << file << ": the file holds no particle spins (read as zero)\n";
  const CloudReference cloud = cloud_reference(o, loaded.snapshot, file);
  if (print_notes && !loaded.snapshot.cloud && !*o.axis_flag)
    std::cerr << "note: " << file << ": no /cloud and no --reference-axis: inclinations are against +z\n";
  std::optional<std::span<const IndexPair>> contacts;
  if (loaded.contact_pairs) contacts = std::span<const IndexPair>(*loaded.contact_pairs);
  try {
    return analyze_snapshot(loaded.snapshot, cloud, analysis_params(o), contacts);
  } catch (const FileError&) {
    throw;
  } catch (const Error& e) {
    throw Error(file + ": " + e.what());
  }
}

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
  if (!fs::is_directory(input)) {
    const std::string out =
        o.out.empty() ? (input.parent_path() / (snapshot_stem(o.input) + "_catalogue")).string() : o.out;
    const Catalogue c = analyze_file(o, o.input, true);
    write_catalogue(out, c);
    report("", o.input, c);
    std::cerr << "catalogue written to " << out << "\n";
    return;
  }
  std::vector<std::string> files = list_snapshot_series(o.input);
  if (files.empty())
    throw FileError(o.input, "", "no snapshots found (expected snap_NNNNNN.h5 or numbered ss outputs)");
  if (o.final_only) files = {files.back()};
  const fs::path out = o.out.empty() ? input / "catalogue" : fs::path(o.out);
  std::vector<GrowthRow> growth;
  for (std::size_t k = 0; k < files.size(); ++k) {
    const Catalogue c = analyze_file(o, files[k], k == 0);
    write_catalogue((out / snapshot_stem(files[k])).string(), c);
    if (k + 1 == files.size()) write_catalogue(out.string(), c);
    growth.push_back(growth_row(c));
    report("[" + std::to_string(k + 1) + "/" + std::to_string(files.size()) + "] ", files[k], c);
  }
  if (!o.final_only) write_text_file_atomically((out / "growth.csv").string(), growth_csv(growth));
  std::cerr << "catalogues written to " << out.string() << "\n";
}

}  // namespace

void add_analyze_command(CLI::App& app) {
  auto o = std::make_shared<AnalyzeOptions>();
  auto* sub = app.add_subcommand(
      "analyze",
      "Catalogue one snapshot or every snapshot of a run: aggregates (touching spheres), planetesimals\n"
      "(>= --min-particles), bound systems and mutual orbits, spins and shapes. Writes aggregates.csv,\n"
      "systems.csv, binaries.csv, orbits.csv, summary.csv and catalogue.h5. For a RUN_DIR: DIR/<snapshot>/\n"
      "per snapshot, the final one also in DIR/, and DIR/growth.csv.");
  sub->add_option("input", o->input, "snapshot file (any supported format) or run folder")->required();
  sub->add_option("--out", o->out,
                  "output folder (default: RUN_DIR/catalogue, or <stem>_catalogue/ next to a SNAPSHOT)");
  sub->add_option("--min-particles", o->min_particles, "particles needed for a planetesimal (default 10)")
      ->check(CLI::Range(std::size_t{1}, std::size_t{1000000000}));
  sub->add_option("--contact-tolerance", o->contact_tolerance,
                  "spheres touch when |x_i - x_j| <= (r_i + r_j)(1 + tol) (default 0.01)")
      ->check(CLI::NonNegativeNumber);
  sub->add_option("--hill-factor", o->hill_factor, "bound pairs need a < f R_Hill (default 1)")
      ->check(CLI::PositiveNumber);
  sub->add_option("--bulk-density-kg-m3", o->bulk_density_kg_m3,
                  "bulk density of the shape ellipsoid and of omega_d (default 660)")
      ->check(CLI::PositiveNumber);
  o->cap_flag = sub->add_option("--max-multiplicity", o->max_multiplicity,
                                "largest system allowed (default: no cap)")
                    ->check(CLI::Range(2, 1 << 30));
  sub->add_flag("--no-stability", o->no_stability, "skip the Mardling-Aarseth test when systems grow");
  o->a_sun_flag = sub->add_option("--a-sun-au", o->a_sun_au,
                                  "heliocentric distance (AU) for the Hill radius; overrides /cloud")
                      ->check(CLI::PositiveNumber);
  o->mass_flag = sub->add_option("--cloud-mass-kg", o->cloud_mass_kg,
                                 "cloud mass (kg) for mass fractions; overrides /cloud")
                     ->check(CLI::PositiveNumber);
  o->axis_flag = sub->add_option("--reference-axis", o->reference_axis,
                                 "x,y,z: axis for inclinations (default: /cloud's angular momentum, else +z)");
  sub->add_flag("--final-only", o->final_only, "for a RUN_DIR, analyse only the last snapshot (no growth.csv)");
  o->length_flag = sub->add_option("--length-unit-m", o->length_unit_m, "code length unit of a foreign file")
                       ->check(CLI::PositiveNumber);
  o->mass_unit_flag = sub->add_option("--mass-unit-kg", o->mass_unit_kg, "code mass unit of a foreign file")
                          ->check(CLI::PositiveNumber);
  o->time_flag = sub->add_option("--time-unit-s", o->time_unit_s, "code time unit of a foreign file")
                     ->check(CLI::PositiveNumber);
  sub->callback([o] { run_analyze(*o); });
}

}  // namespace cairn::cli
