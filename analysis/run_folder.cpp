#include "analysis/run_folder.hpp"

#include <filesystem>
#include <optional>

#include "analysis/catalogue_io.hpp"
#include "core/atomic_file.hpp"
#include "core/error.hpp"
#include "core/folder_lock.hpp"

namespace cairn {

namespace fs = std::filesystem;

CloudReference cloud_reference(const SnapshotAnalysisOptions& o, const Snapshot& s, const std::string& file) {
  CloudReference c;
  if (s.cloud) {
    c.mass_kg = s.cloud->mass_kg;
    c.a_sun_m = s.cloud->a_sun_m;
    c.reference_axis = s.cloud->angular_momentum_direction;
  }
  if (o.cloud_mass_kg) c.mass_kg = *o.cloud_mass_kg;
  if (o.a_sun_m) c.a_sun_m = *o.a_sun_m;
  if (o.reference_axis) c.reference_axis = *o.reference_axis;
  std::string missing;
  if (!(c.mass_kg > 0.0)) missing += " --cloud-mass-kg M";
  if (!(c.a_sun_m > 0.0)) missing += " --a-sun-au X";
  if (!missing.empty())
    throw Error(file + ": no /cloud group gives the cloud mass and heliocentric distance; pass" + missing);
  return c;
}

Catalogue analyze_snapshot_file(const std::string& file, const SnapshotAnalysisOptions& o, bool notes,
                                const AnalysisMessage& message, std::span<const BindingRecord> previous) {
  auto say = [&](const std::string& line) {
    if (message) message(line);
  };
  const LoadedSnapshot loaded = load_snapshot_any(file, o.load);
  if (notes)
    for (const std::string& n : loaded.notes) say("note: " + file + ": " + n);
  if (!loaded.has_velocity)
    say("warning: " + file + ": the file holds no velocities (read as zero): bound systems, "
        "orbits and spins in this catalogue are not meaningful");
  if (!loaded.has_spin && notes) say("note: " + file + ": the file holds no particle spins (read as zero)");
  const CloudReference cloud = cloud_reference(o, loaded.snapshot, file);
  if (notes && !loaded.snapshot.cloud && !o.reference_axis)
    say("note: " + file + ": no /cloud and no --reference-axis: inclinations are against +z");
  std::optional<std::span<const IndexPair>> contacts;
  if (loaded.contact_pairs) contacts = std::span<const IndexPair>(*loaded.contact_pairs);
  try {
    return analyze_snapshot(loaded.snapshot, cloud, o.params, contacts, previous);
  } catch (const FileError&) {
    throw;
  } catch (const Error& e) {
    throw Error(file + ": " + e.what());
  }
}

std::string snapshot_stem(const std::string& file) {
  const fs::path p(file);
  const std::string ext = p.extension().string();
  const bool numeric = ext.size() > 1 && ext.find_first_not_of("0123456789", 1) == std::string::npos;
  return numeric ? p.filename().string() : p.stem().string();
}

void analyze_run_folder(const std::string& run_directory, const std::string& out_directory,
                        const SnapshotAnalysisOptions& o, bool final_only, const AnalysisMessage& message,
                        const RunFolderProgress& progress) {
  std::vector<std::string> files = list_snapshot_series(run_directory);
  if (files.empty())
    throw FileError(run_directory, "", "no snapshots found (expected snap_NNNNNN.h5 or numbered ss outputs)");
  validate(o.params.persistence);
  const std::size_t K = static_cast<std::size_t>(o.params.persistence.required_snapshots);
  // final_only: the last K snapshots, so the final one still gets its persistence check.
  const std::size_t first = final_only && files.size() > K ? files.size() - K : 0;
  const fs::path out(out_directory);
  std::vector<GrowthRow> growth;
  std::vector<BindingRecord> history;  // the last K - 1 snapshots' single-snapshot binding
  // A snapshot that cannot be read (truncated by a crash or a full disk, corrupt) is
  // skipped with a warning naming it; the others are catalogued and the final catalogue is
  // the last readable snapshot's. Only when none can be read is it an error.
  std::vector<std::string> skipped;
  std::vector<std::string> errors(files.size());
  std::size_t last_readable = files.size();
  for (std::size_t k = files.size(); k-- > first;) {
    try {  // find the last readable snapshot first: it is the one written to OUT/ too
      load_snapshot_any(files[k], o.load);
      last_readable = k;
      break;
    } catch (const FileError& e) {
      errors[k] = e.what();
    }
  }
  if (last_readable == files.size())
    throw FileError(run_directory, "", "no snapshot of the run can be read; the last one: " + errors.back());
  fs::create_directories(out_directory);  // the lock lives in it: one writer per catalogue folder
  const FolderLock lock(out_directory, "cairn analyze " + run_directory);
  bool first_analysed = true;
  for (std::size_t k = first; k <= last_readable; ++k) {
    std::optional<Catalogue> read;
    try {
      read = analyze_snapshot_file(files[k], o, first_analysed, message, history);
    } catch (const FileError& e) {
      if (message) message(std::string("warning: skipped ") + files[k] + " (cannot be read: " + e.what() + ")");
      skipped.push_back(files[k]);
      continue;
    }
    first_analysed = false;
    const Catalogue& c = *read;
    history.push_back(binding_record(c));
    if (history.size() + 1 > K) history.erase(history.begin());
    const bool last = k == last_readable;
    if (final_only && !last) continue;
    write_catalogue((out / snapshot_stem(files[k])).string(), c, {o.command_line, files[k]});
    if (last) write_catalogue(out.string(), c, {o.command_line, files[k]});
    growth.push_back(growth_row(c));
    if (progress) progress(k + 1, files.size(), files[k], c);
  }
  for (std::size_t k = last_readable + 1; k < files.size(); ++k) {
    if (message)
      message(std::string("warning: skipped ") + files[k] + " (cannot be read: " + errors[k] +
              "); the final catalogue is that of " + files[last_readable]);
    skipped.push_back(files[k]);
  }
  if (!skipped.empty() && message)
    message("warning: " + std::to_string(skipped.size()) + " of " + std::to_string(files.size() - first) +
            " snapshots skipped as unreadable (named above)");
  if (final_only) return;
  write_text_file_atomically((out / "growth.csv").string(), growth_csv(growth));
  // OUT holds the final catalogue and the run's growth curve: its record names the run folder.
  std::vector<std::string> written = catalogue_file_names();
  written.push_back("growth.csv");
  write_output_provenance(out.string(), {o.command_line, run_directory}, written);
}

}  // namespace cairn
