#pragma once
// Cairn's HDF5 snapshot (format_version 1; docs/snapshot.md).
//
//   /                      attrs format="cairn-snapshot", format_version=1, time_s, step, G
//   /particles/{id,mass,radius,position,velocity,spin}   (each with a `units` attribute)
//   /contacts/   optional  persistent contact history for an exact restart
//   /integrator/ optional  accelerations at the snapshot time (exact KDK restart)
//   /cloud       optional  attrs mass_kg, radius_m, a_sun_m, f_rotation,
//                          angular_momentum_direction[3]
//   /frame       optional  attrs type="hill", orbital_frequency_rad_s (tides on)
//   /scene       optional  attrs toml, seed, code_version, command_line
//   /provenance  optional  attrs command_line, code_version, source_* and the unit decisions
//                          (files written by `cairn convert`)
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "core/particles.hpp"
#include "core/units.hpp"

namespace cairn {

inline constexpr const char* kSnapshotFormat = "cairn-snapshot";
inline constexpr int kSnapshotFormatVersion = 1;

// One persistent contact, keyed by the ordered id pair (id_a < id_b). Vectors are
// in the inertial (simulation) frame. Sizes are all equal to the number of contacts.
struct ContactHistory {
  std::vector<std::uint64_t> id_a, id_b;
  std::vector<Vec3> shear_m;        // tangential spring displacement S
  std::vector<Vec3> normal_prev;    // unit normal (a -> b) at the previous step
  std::vector<Vec3> roll_rad;       // rolling angular displacement
  std::vector<double> twist_rad;    // twisting angular displacement
  // Pairs whose contact ended at the last step with the impulse until its exit taken ahead
  // (integrator/SSDEM.md sec. 5.4): the next step adds no force for them. Ids, a < b, sorted;
  // not counted by size().
  std::vector<std::uint64_t> ended_ahead_a, ended_ahead_b;
  std::size_t size() const { return id_a.size(); }
  void clear();
};

// Accelerations at the snapshot's time, so the next opening kick is exact.
struct IntegratorState {
  std::vector<Vec3> acceleration_m_s2;
  std::vector<Vec3> angular_acceleration_rad_s2;
  // The multi-rate k ([gravity] every_steps) the run was stepping with; 0 = not recorded
  // (no gravity, or a snapshot written before 2026-12-25, when the default k was 1).
  std::uint64_t every_steps = 0;
  // Multi-rate with multirate = "spread": gravity at the start of the outer step the snapshot
  // is inside (or at its end, on a boundary), which the rest of that outer step applies;
  // empty otherwise (integrator/GRAVITY.md sec. 8).
  std::vector<Vec3> slow_acceleration_m_s2;
};

struct CloudInfo {
  double mass_kg = 0.0;
  double radius_m = 0.0;
  double a_sun_m = 0.0;
  double f_rotation = 0.0;
  Vec3 angular_momentum_direction = Vec3::UnitZ();
};

// Hill (co-rotating) frame: velocities in the file are relative to a frame that
// rotates about +z at orbital_frequency_rad_s, x radial, y along the orbit.
struct FrameInfo {
  double orbital_frequency_rad_s = 0.0;
};

struct SceneRecord {
  std::string toml;          // full scene text as run
  std::uint64_t seed = 0;
  std::string code_version;  // version_line() of the writer
  std::string command_line;  // the command that wrote the file (empty when not recorded)
};

// Where a converted file came from and every decision taken to convert it.
struct ProvenanceRecord {
  std::string command_line;                 // the command that wrote the file
  std::string code_version;                 // version_line() of the writer
  std::string source_path;                  // the input file, absolute
  std::string source_format;                // e.g. "pkdgrav-ss", "tipsy", "rebound", "cairn-hdf5"
  std::string source_variant;               // e.g. "standard-be"
  std::uint64_t source_snapshot_index = 0;  // which snapshot of the source file (0-based)
  std::uint64_t source_n_snapshots = 1;     // snapshots the source file holds
  // The source's code units (x_SI = x_code * unit), for formats in code units.
  std::optional<double> length_unit_m, mass_unit_kg, time_unit_s, G_code;
  std::string length_unit_source, mass_unit_source, time_unit_source;  // "--length-unit-m", "default: ..."
  std::vector<std::string> notes;           // every assumption the reader and converter made
};

struct Snapshot {
  double time_s = 0.0;
  std::uint64_t step = 0;
  double G = units::G_SI;
  Particles particles;
  std::optional<ContactHistory> contacts;
  std::optional<IntegratorState> integrator;
  std::optional<CloudInfo> cloud;
  std::optional<FrameInfo> frame;
  std::optional<SceneRecord> scene;
  std::optional<ProvenanceRecord> provenance;
};

// Writes to `path` atomically (a temporary name in the same folder, then rename):
// a crash never leaves a partial file under the final name. Throws FileError.
void write_snapshot(const std::string& path, const Snapshot& snap);

// Reads and validates (schema, shapes, N consistency, finite values, positive
// mass and radius, unique ids). Throws FileError naming file, dataset, index.
Snapshot read_snapshot(const std::string& path);

// True when `path` is an HDF5 file whose root says format = "cairn-snapshot".
bool is_cairn_snapshot(const std::string& path);

// Snapshot file name for a step: "snap_000123.h5" (at least six digits).
std::string snapshot_file_name(std::uint64_t step);

}  // namespace cairn
