#pragma once
// Analysing a snapshot file or a whole run folder (what `cairn analyze` does):
// load any supported format, fix the cloud reference (user overrides, else /cloud),
// catalogue it, and for a run folder write OUT/<snapshot stem>/ per snapshot, the
// final catalogue also in OUT/, and OUT/growth.csv (one row per snapshot, in series
// order; not written when only the final snapshot is analysed). stats/ reads
// these folders back (stats/suite_data.hpp).
#include <functional>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "analysis/catalogue.hpp"
#include "core/formats.hpp"

namespace cairn {

struct SnapshotAnalysisOptions {
  AnalysisParams params;
  LoadOptions load;                        // code units of foreign files
  std::optional<double> cloud_mass_kg;     // overrides /cloud
  std::optional<double> a_sun_m;           // overrides /cloud
  std::optional<Vec3> reference_axis;      // overrides /cloud's angular momentum direction
  std::string command_line;                // recorded in every catalogue folder written (provenance.json)
};

// One line for the user ("note: ..." or "warning: ..."); empty function: dropped.
using AnalysisMessage = std::function<void(const std::string& line)>;

// The overrides win over /cloud; a missing mass or a_sun is an Error naming the
// `cairn analyze` flags that supply them.
CloudReference cloud_reference(const SnapshotAnalysisOptions& o, const Snapshot& s, const std::string& file);

// Loads and catalogues one file. `notes`: also report format notes and missing spins
// (the warning about missing velocities is always reported). `previous`: binding records
// of earlier snapshots of the same run, oldest first (persistence, analysis/persistence.hpp).
Catalogue analyze_snapshot_file(const std::string& file, const SnapshotAnalysisOptions& o, bool notes,
                                const AnalysisMessage& message, std::span<const BindingRecord> previous = {});

// Folder name for a snapshot: its stem, or its whole name when the "extension" is a
// step number (PKDGRAV's ss.000100000).
std::string snapshot_stem(const std::string& file);

// Called after each snapshot of a run folder: 1-based index, count, file, its catalogue.
using RunFolderProgress =
    std::function<void(std::size_t k, std::size_t n, const std::string& file, const Catalogue& c)>;

// Analyses every snapshot of `run_directory` (list_snapshot_series), or only the last
// when final_only, into out_directory as described above. Each snapshot is checked
// against the ones before it: a pair counts as bound when bound in the last K =
// o.params.persistence.required_snapshots analysed snapshots (final_only analyses the
// last K and writes only the final one). A snapshot that cannot be read (FileError:
// truncated, corrupt) is skipped with a "warning: skipped FILE (cannot be read: ...)"
// message and left out of growth.csv and of the persistence history; the final catalogue
// is the last readable snapshot's. Every folder written gets its
// provenance.json (o.command_line; the per-snapshot ones name their snapshot, OUT's the run
// folder and lists growth.csv). out_directory's lock (core/folder_lock.hpp) is held from the
// first write to the last: a second writer into it is refused with an Error naming the
// holder. Throws FileError when the folder holds no snapshot or none of them can be read.
void analyze_run_folder(const std::string& run_directory, const std::string& out_directory,
                        const SnapshotAnalysisOptions& o, bool final_only, const AnalysisMessage& message,
                        const RunFolderProgress& progress);

}  // namespace cairn
