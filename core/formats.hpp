#pragma once
// Reading snapshots from any supported code behind one interface. Detection is
// by content, never by extension. Cairn HDF5 is always supported; foreign
// formats (PKDGRAV ss, tipsy, REBOUND) are added by the readers in core/formats/.
// Byte layouts and unit rules: core/FORMATS.md.
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "core/neighbours.hpp"
#include "core/snapshot.hpp"

namespace cairn {

struct LoadOptions {
  // Unit overrides for foreign files in code units (G = 1 systems).
  std::optional<double> length_unit_m;
  std::optional<double> mass_unit_kg;
  std::optional<double> time_unit_s;     // default: derived so that G_code maps to G_SI
  // Which snapshot of a multi-snapshot file (REBOUND Simulationarchive); default the last.
  std::optional<std::size_t> snapshot_index;
  bool read_sidecars = true;             // PKDGRAV <ssfile>.dem contact sidecar
};

// The unit system a foreign file's numbers are in: x_SI = x_code * unit.
struct CodeUnits {
  double length_m = 1.0;
  double mass_kg = 1.0;
  double time_s = 1.0;
  double G_code = 1.0;                    // G in the file's units (REBOUND stores it; ss: 1)
  // Where each unit came from: "user override", the format's convention or the file's
  // own unit, or for time "derived: ..." from G (set by formats::resolve_units).
  std::string length_source, mass_source, time_source;
};

struct LoadedSnapshot {
  Snapshot snapshot;                      // in SI
  std::string format;                     // "cairn-hdf5", "pkdgrav-ss", "tipsy", "rebound", ...
  std::string variant;                    // e.g. "standard-be", "reduced", "v5"
  bool has_velocity = true;               // false: the file holds none (arrays are zero)
  bool has_spin = true;
  std::optional<std::vector<IndexPair>> contact_pairs;  // from a contact sidecar, when present
  std::vector<std::string> notes;         // assumptions made (units, absent fields, point masses)

  // What foreign formats know beyond Cairn's particle state (empty when unknown).
  std::optional<CodeUnits> code_units;    // units of the file's numbers (foreign formats)
  std::optional<double> timestep_s;       // integrator step stored in the file (REBOUND dt)
  std::vector<std::int32_t> color;        // ss colour code per particle
  std::vector<std::int64_t> original_index;  // ss org_idx per particle
  std::vector<std::int64_t> aggregate_id;    // per particle: -1 - org_idx when org_idx < 0, else -1
  std::vector<std::string> particle_names;   // REBOUND 5 particle names ("" when unnamed)
  std::size_t n_point_masses = 0;         // particles with radius 0 (no contacts can form)
  std::size_t snapshot_index = 0;         // index of this snapshot within its file
  std::size_t n_snapshots_in_file = 1;
};

// Reads one snapshot of any supported format. Throws FileError listing what was
// tried when nothing matches.
LoadedSnapshot load_snapshot_any(const std::string& path, const LoadOptions& options = {});

// Every snapshot one file holds, in file order (a REBOUND Simulationarchive holds
// many; every other format one). options.snapshot_index is ignored.
std::vector<LoadedSnapshot> load_snapshot_series_any(const std::string& path,
                                                     const LoadOptions& options = {});

// Number of snapshots in one file (cheap: no particle decoding for archives).
std::size_t count_snapshots_any(const std::string& path);

// Snapshot files of a run folder in time order: Cairn's snap_NNNNNN.h5 and
// PKDGRAV-style numbered outputs (ss.000100000, any digit count).
std::vector<std::string> list_snapshot_series(const std::string& dir);

}  // namespace cairn
