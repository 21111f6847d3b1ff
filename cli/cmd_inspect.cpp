// cairn inspect FILE [--json]: validate one snapshot and summarise it: metadata, the
// particles (N, mass, extent, centre of mass, energies), its contacts, and the
// catalogue written beside it by `cairn analyze`, when there is one.
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <optional>
#include <string>
#include <vector>

#include "analysis/run_folder.hpp"
#include "cli/commands.hpp"
#include "core/formats.hpp"
#include "integrator/diagnostics.hpp"
#include "stats/csv_table.hpp"

#include <nlohmann/json.hpp>

namespace cairn::cli {

namespace {

namespace fs = std::filesystem;

// The catalogue of this snapshot, from its summary.csv (analysis/catalogue_io.cpp).
struct CatalogueSummary {
  std::string directory;
  long long n_aggregates = 0, n_planetesimals = 0, n_systems = 0, n_multiple_systems = 0;
  double largest_mass_fraction = 0.0;
};

struct ParticleSummary {
  Vec3 com_m = Vec3::Zero();
  double mass_kg = 0.0;
  double bounding_radius_m = 0.0;
  Vec3 extent_min_m = Vec3::Zero(), extent_max_m = Vec3::Zero();  // box holding every sphere
  double kinetic_J = 0.0, spin_J = 0.0;
  std::optional<CatalogueSummary> catalogue;
  std::string catalogue_note;  // why a catalogue found beside the file was not used
};

// `cairn analyze` writes <stem>_catalogue/ beside a snapshot, and RUN/catalogue/<stem>/
// for each snapshot of a run folder (analysis/run_folder.hpp).
void find_catalogue(const std::string& path, std::uint64_t step, ParticleSummary& out) {
  const fs::path file(path);
  const std::string stem = snapshot_stem(path);
  for (const fs::path dir : {file.parent_path() / (stem + "_catalogue"), file.parent_path() / "catalogue" / stem}) {
    const fs::path summary = dir / "summary.csv";
    std::error_code ec;
    if (!fs::exists(summary, ec)) continue;
    const stats::CsvTable t = stats::read_csv_file(summary.string());
    if (t.rows.empty()) continue;
    const auto col = [&t](const char* name) { return stats::require_column(t, name); };
    if (static_cast<std::uint64_t>(stats::cell_integer(t, 0, col("step"))) != step) {
      out.catalogue_note = dir.string() + " is of step " + t.rows[0][col("step")] + ", not this snapshot's";
      continue;
    }
    CatalogueSummary c;
    c.directory = dir.string();
    c.n_aggregates = stats::cell_integer(t, 0, col("n_aggregates"));
    c.n_planetesimals = stats::cell_integer(t, 0, col("n_planetesimals"));
    c.n_systems = stats::cell_integer(t, 0, col("n_systems"));
    c.n_multiple_systems = stats::cell_integer(t, 0, col("n_multiple_systems"));
    c.largest_mass_fraction = stats::cell_double(t, 0, col("largest_mass_fraction"));
    out.catalogue = c;
    out.catalogue_note.clear();
    return;
  }
}

ParticleSummary summarise(const std::string& path, const Snapshot& s) {
  const Particles& p = s.particles;
  ParticleSummary m;
  m.com_m = centre_of_mass_m(p);
  m.mass_kg = total_mass_kg(p);
  m.bounding_radius_m = bounding_radius_m(p);
  if (!p.empty()) {
    m.extent_min_m = m.extent_max_m = p.position_m[0];
    for (std::size_t i = 0; i < p.size(); ++i) {
      m.extent_min_m = m.extent_min_m.cwiseMin(p.position_m[i] - Vec3::Constant(p.radius_m[i]));
      m.extent_max_m = m.extent_max_m.cwiseMax(p.position_m[i] + Vec3::Constant(p.radius_m[i]));
    }
  }
  // The run's own energy sums (integrator/diagnostics.hpp): no potential, no tides.
  const Diagnostics d = compute_diagnostics(p, {}, std::nullopt);
  m.kinetic_J = d.kinetic_J;
  m.spin_J = d.spin_J;
  find_catalogue(path, s.step, m);
  return m;
}

nlohmann::ordered_json vec(const Vec3& v) { return {v.x(), v.y(), v.z()}; }

// JSON through nlohmann-json in key order; a non-finite number is written as null, a byte
// that is not UTF-8 (a file name's) as U+FFFD.
std::string inspect_json(const std::string& path, const LoadedSnapshot& loaded, const ParticleSummary& m,
                         const std::vector<std::string>& groups) {
  const Snapshot& s = loaded.snapshot;
  nlohmann::ordered_json j;
  j["file"] = path;
  j["format"] = loaded.format;
  j["variant"] = loaded.variant;
  j["n_particles"] = s.particles.size();
  j["time_s"] = s.time_s;
  j["step"] = s.step;
  j["total_mass_kg"] = m.mass_kg;
  j["centre_of_mass_m"] = vec(m.com_m);
  j["bounding_radius_m"] = m.bounding_radius_m;
  j["extent_min_m"] = vec(m.extent_min_m);
  j["extent_max_m"] = vec(m.extent_max_m);
  j["kinetic_energy_J"] = m.kinetic_J;
  j["spin_energy_J"] = m.spin_J;
  j["has_velocity"] = loaded.has_velocity;
  j["has_spin"] = loaded.has_spin;
  j["optional_groups"] = groups;
  j["n_contacts"] = s.contacts ? s.contacts->size() : 0;
  if (m.catalogue) {
    const CatalogueSummary& c = *m.catalogue;
    j["catalogue"] = {{"directory", c.directory},
                      {"n_aggregates", c.n_aggregates},
                      {"n_planetesimals", c.n_planetesimals},
                      {"n_systems", c.n_systems},
                      {"n_multiple_systems", c.n_multiple_systems},
                      {"largest_mass_fraction", c.largest_mass_fraction}};
  } else {
    j["catalogue"] = nullptr;
  }
  if (s.provenance)
    j["converted_from"] = {{"source_path", s.provenance->source_path},
                           {"source_format", s.provenance->source_format},
                           {"command_line", s.provenance->command_line},
                           {"code_version", s.provenance->code_version}};
  else
    j["converted_from"] = nullptr;
  std::vector<std::string> notes = loaded.notes;
  if (!m.catalogue_note.empty()) notes.push_back(m.catalogue_note);
  j["notes"] = notes;
  return j.dump(-1, ' ', false, nlohmann::ordered_json::error_handler_t::replace) + "\n";
}

void inspect(const std::string& path, bool as_json) {
  const LoadedSnapshot loaded = load_snapshot_any(path);
  const Snapshot& s = loaded.snapshot;
  const Particles& p = s.particles;
  const ParticleSummary m = summarise(path, s);
  std::vector<std::string> groups;
  if (s.contacts) groups.push_back("contacts");
  if (s.integrator) groups.push_back("integrator");
  if (s.cloud) groups.push_back("cloud");
  if (s.frame) groups.push_back("frame");
  if (s.scene) groups.push_back("scene");
  if (s.provenance) groups.push_back("provenance");

  if (as_json) {
    std::cout << inspect_json(path, loaded, m, groups);
    return;
  }
  const Vec3 &lo = m.extent_min_m, &hi = m.extent_max_m;
  std::printf("file              %s\n", path.c_str());
  std::printf("format            %s (%s)\n", loaded.format.c_str(), loaded.variant.c_str());
  std::printf("particles         %zu\n", p.size());
  std::printf("time              %.6g s (step %llu)\n", s.time_s, static_cast<unsigned long long>(s.step));
  std::printf("total mass        %.6g kg\n", m.mass_kg);
  std::printf("centre of mass    (%.6g, %.6g, %.6g) m\n", m.com_m.x(), m.com_m.y(), m.com_m.z());
  std::printf("bounding radius   %.6g m\n", m.bounding_radius_m);
  std::printf("extent            x [%.6g, %.6g]  y [%.6g, %.6g]  z [%.6g, %.6g] m\n", lo.x(), hi.x(), lo.y(), hi.y(),
              lo.z(), hi.z());
  std::printf("kinetic energy    %.6g J (1/2 sum m v^2, %s frame)\n", m.kinetic_J, s.frame ? "Hill" : "file's");
  std::printf("spin energy       %.6g J (1/2 sum I w^2, I = 2/5 m r^2)\n", m.spin_J);
  std::string list;
  for (const auto& g : groups) list += (list.empty() ? "" : ", ") + g;
  std::printf("optional groups   %s\n", list.empty() ? "(none)" : list.c_str());
  if (s.contacts)
    std::printf("contacts          %zu persistent\n", s.contacts->size());
  else
    std::printf("contacts          (no /contacts group)\n");
  if (m.catalogue) {
    const CatalogueSummary& c = *m.catalogue;
    std::printf("catalogue         %s\n", c.directory.c_str());
    std::printf("aggregates        %lld (%lld planetesimals), %lld systems (%lld multiple), largest %.6g of the cloud\n",
                c.n_aggregates, c.n_planetesimals, c.n_systems, c.n_multiple_systems, c.largest_mass_fraction);
  }
  if (s.provenance)
    std::printf("converted from    %s (%s) by: %s\n", s.provenance->source_path.c_str(),
                s.provenance->source_format.c_str(), s.provenance->command_line.c_str());
  if (!loaded.has_velocity) std::printf("velocities        absent in the file (shown as zero)\n");
  if (!loaded.has_spin) std::printf("spins             absent in the file (shown as zero)\n");
  for (const auto& n : loaded.notes) std::printf("note              %s\n", n.c_str());
  if (!m.catalogue_note.empty()) std::printf("note              %s\n", m.catalogue_note.c_str());
}

}  // namespace

void add_inspect_command(CLI::App& app) {
  auto* sub = app.add_subcommand(
      "inspect", R"help(Validate a snapshot (Cairn HDF5 or another code's file) and print N, time, total mass,
centre of mass, bounding radius, extent, kinetic and spin energy, which optional groups it
holds, its contact count, and the aggregates of the catalogue `cairn analyze` wrote beside it.)help");
  auto file = std::make_shared<std::string>();
  auto as_json = std::make_shared<bool>(false);
  sub->add_option("FILE", *file, "snapshot file")->required();
  sub->add_flag("--json", *as_json, "machine-readable output (one JSON object)");
  sub->callback([file, as_json] { inspect(*file, *as_json); });
}

}  // namespace cairn::cli
