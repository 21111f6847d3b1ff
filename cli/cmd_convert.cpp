// cairn convert IN OUT: any readable snapshot (Cairn HDF5, PKDGRAV ss, tipsy,
// REBOUND) -> Cairn HDF5, or -> PKDGRAV ss (standard records). Written atomically,
// with a provenance record: /provenance in HDF5, the sidecar OUT.provenance.json for ss.
#include <cstdio>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>

#include "cli/commands.hpp"
#include "cli/option_checks.hpp"
#include "cli/provenance.hpp"
#include "core/atomic_file.hpp"
#include "core/error.hpp"
#include "core/formats.hpp"
#include "core/formats/code_units.hpp"
#include "core/formats/ss.hpp"
#include "core/snapshot.hpp"

namespace cairn::cli {

namespace {

struct ConvertArgs {
  std::string in, out;
  std::string format;                     // "cairn", "ss" or "" (ss for Cairn input, else cairn)
  std::optional<double> length_unit_m, mass_unit_kg, time_unit_s;
  std::optional<std::size_t> snapshot;
  bool all = false;
  std::optional<double> point_mass_radius_m;
  std::string byte_order = "big";
  bool force = false;                      // replace existing output files
};

// Existing output is replaced only with --force.
void refuse_existing(const std::string& path, const ConvertArgs& a) {
  std::error_code ec;
  if (!a.force && std::filesystem::exists(path, ec))
    throw Error(path + ": already exists; pass --force to replace it");
}

// Cairn snapshots need positive radii: give point masses the user's radius or stop.
void fill_point_masses(LoadedSnapshot& s, const ConvertArgs& a) {
  if (s.n_point_masses == 0) return;
  if (!a.point_mass_radius_m)
    throw Error(a.in + ": " + std::to_string(s.n_point_masses) +
                " particles are point masses (radius 0); a Cairn snapshot needs positive radii: pass "
                "--point-mass-radius-m R");
  for (double& r : s.snapshot.particles.radius_m)
    if (r == 0.0) r = *a.point_mass_radius_m;
  s.notes.push_back(std::to_string(s.n_point_masses) + " point masses given radius " +
                    formats::exact_number(*a.point_mass_radius_m) + " m (--point-mass-radius-m)");
}

UnitFlags flags(const ConvertArgs& a) {
  return {a.length_unit_m.has_value(), a.mass_unit_kg.has_value(), a.time_unit_s.has_value()};
}

void write_one(LoadedSnapshot& s, const std::string& out, const std::string& format, const ConvertArgs& a) {
  if (format == "ss") {
    formats::SsWriteOptions w;
    w.order = a.byte_order == "little" ? formats::ByteOrder::little : formats::ByteOrder::big;
    w.length_unit_m = a.length_unit_m;
    w.mass_unit_kg = a.mass_unit_kg;
    w.time_unit_s = a.time_unit_s;
    if (s.format == "pkdgrav-ss") {  // keep colours and original indices
      w.color = s.color;
      w.org_idx.assign(s.original_index.begin(), s.original_index.end());
    }
    formats::write_ss(out, s.snapshot, w);
    // The units recorded are the ones the ss file is written in.
    CodeUnits units = formats::ss_write_units(s.snapshot, w);
    units.length_source = "default: 1 AU (PKDGRAV convention)";
    units.mass_source = "default: 1 M_sun (PKDGRAV convention)";
    units.time_source = "derived so that G = 1 in the file's units";
    ProvenanceRecord p = conversion_provenance(a.in, s, units, flags(a));
    p.notes.push_back("the units above are those of the ss file written (" + out + ")");
    write_text_file_atomically(out + ".provenance.json", provenance_json(p));
  } else {
    fill_point_masses(s, a);
    if (s.contact_pairs)
      s.notes.push_back("the " + std::to_string(s.contact_pairs->size()) +
                        " contact pairs of the sidecar are not stored (Cairn files keep persistent contact "
                        "state only); analysis of the ss file itself uses them");
    s.snapshot.provenance = conversion_provenance(a.in, s, s.code_units, flags(a));
    write_snapshot(out, s.snapshot);
  }
  std::printf("wrote %s (%s, %zu particles, t = %.9g s) from %s (%s %s, snapshot %zu of %zu)\n", out.c_str(),
              format == "ss" ? "pkdgrav-ss standard" : "cairn-hdf5", s.snapshot.particles.size(),
              s.snapshot.time_s, a.in.c_str(), s.format.c_str(), s.variant.c_str(), s.snapshot_index,
              s.n_snapshots_in_file);
  for (const auto& n : s.notes) std::printf("note: %s\n", n.c_str());
}

void convert(const ConvertArgs& a) {
  LoadOptions o;
  o.length_unit_m = a.length_unit_m;
  o.mass_unit_kg = a.mass_unit_kg;
  o.time_unit_s = a.time_unit_s;
  o.snapshot_index = a.snapshot;
  if (a.all) {
    if (a.format == "ss") throw Error("cairn convert --all writes Cairn snapshots only");
    auto series = load_snapshot_series_any(a.in, o);
    for (const auto& s : series)  // refuse before writing anything
      refuse_existing((std::filesystem::path(a.out) / snapshot_file_name(s.snapshot_index)).string(), a);
    std::error_code ec;
    std::filesystem::create_directories(a.out, ec);
    if (ec) throw Error(a.out + ": cannot create the output folder: " + ec.message());
    for (auto& s : series) {
      s.snapshot.step = s.snapshot_index;
      write_one(s, (std::filesystem::path(a.out) / snapshot_file_name(s.snapshot_index)).string(), "cairn", a);
    }
    return;
  }
  LoadedSnapshot s = load_snapshot_any(a.in, o);
  const std::string format = !a.format.empty() ? a.format : s.format == "cairn-hdf5" ? "ss" : "cairn";
  std::error_code ec;
  if (std::filesystem::exists(a.out, ec) && std::filesystem::equivalent(a.in, a.out, ec))
    throw Error(a.out + ": output is the input file");
  refuse_existing(a.out, a);
  if (format == "ss") refuse_existing(a.out + ".provenance.json", a);
  write_one(s, a.out, format, a);
}

}  // namespace

void add_convert_command(CLI::App& app) {
  auto* sub = app.add_subcommand(
      "convert", R"help(Convert a snapshot: any readable format (PKDGRAV ss, tipsy, REBOUND binary or
Simulationarchive, Cairn HDF5; detected by content) -> Cairn HDF5, and Cairn HDF5 ->
PKDGRAV ss (standard records, G = 1, AU, M_sun). The output is written atomically and an
existing file is replaced only with --force.
Unit flags give the foreign file's code units (read or written); by default PKDGRAV's
AU and M_sun, with the time unit derived from G. The output records its source, format,
unit decisions, this command line and the cairn version: /provenance in a Cairn file, the
sidecar OUT.provenance.json beside an ss file (docs/snapshot.md).)help");
  auto a = std::make_shared<ConvertArgs>();
  sub->add_option("IN", a->in, "input snapshot file")->required()->check(CLI::ExistingFile);
  sub->add_option("OUT", a->out, "output file (with --all: a folder for snap_NNNNNN.h5 files)")->required();
  sub->add_option("--format", a->format, "output format: cairn or ss (default: ss for Cairn input, else cairn)")
      ->check(CLI::IsMember({"cairn", "ss"}));
  sub->add_option("--length-unit-m", a->length_unit_m, "code length unit in metres (default 1 AU)")
      ->check(positive_finite());
  sub->add_option("--mass-unit-kg", a->mass_unit_kg, "code mass unit in kilograms (default 1 M_sun)")
      ->check(positive_finite());
  sub->add_option("--time-unit-s", a->time_unit_s, "code time unit in seconds (default: from G)")
      ->check(positive_finite());
  sub->add_option("--snapshot", a->snapshot, "which snapshot of a Simulationarchive (default: the last)");
  sub->add_flag("--all", a->all, "every snapshot of a Simulationarchive, into the folder OUT");
  sub->add_option("--point-mass-radius-m", a->point_mass_radius_m,
                  "radius given to point masses (radius 0), which Cairn snapshots cannot hold")
      ->check(positive_finite());
  sub->add_option("--byte-order", a->byte_order, "ss output byte order: big (XDR, default) or little")
      ->check(CLI::IsMember({"big", "little"}));
  sub->add_flag("--force", a->force, "replace existing output files (default: refuse)");
  sub->callback([a] { convert(*a); });
}

}  // namespace cairn::cli
