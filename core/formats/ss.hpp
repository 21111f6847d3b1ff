#pragma once
// PKDGRAV ss ("Solar System", Richardson's ssio) files and the SSDEM .dem
// contact sidecar, decoded from their byte layouts (core/FORMATS.md "PKDGRAV ss").
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "core/formats.hpp"
#include "core/formats/byte_io.hpp"
#include "core/particles.hpp"

namespace cairn::formats {

inline constexpr std::int32_t kSsMagicStandard = -1;
inline constexpr std::int32_t kSsMagicReduced = -10101;
inline constexpr std::size_t kSsHeaderBytes = 16;
inline constexpr std::size_t kSsLegacy24HeaderBytes = 24;  // PKDGRAV3-repo copy (f64 dEcoll)
inline constexpr std::size_t kSsStandardRecordBytes = 96;
inline constexpr std::size_t kSsReducedRecordBytes = 28;

// One ss file as stored: values in the file's code units.
struct SsFile {
  std::string variant;             // standard-be, standard-le, reduced-be, reduced-le, legacy-be, legacy24-be
  ByteOrder order = ByteOrder::big;
  bool reduced = false;            // reduced: velocity and spin absent
  double time = 0.0;               // code units
  std::int32_t header_word = 0;    // magic number, or the legacy header's pad word
  double d_ecoll = 0.0;            // 24-byte header variant only
  Particles particles;             // code units; id = record index (iOrder)
  std::vector<std::int32_t> color;
  std::vector<std::int32_t> org_idx;
};

// Outcome of looking at a buffer: which ss layout it has, or why it is none.
struct SsProbe {
  bool matched = false;
  bool signature = false;          // an ss magic number was found (mis-sized ss file)
  std::string reason;              // when not matched: what was checked (offsets, sizes)
};
SsProbe probe_ss(std::span<const std::uint8_t> bytes);

// Decodes any ss variant; throws FileError naming the offset and expected size.
SsFile parse_ss(std::span<const std::uint8_t> bytes, const std::string& file);

// SSDEM contact sidecar (<ssfile>.dem): every touching pair (i < j, record
// indices), sorted, each once. n_particles must match the ss file's N.
struct SsDemFile {
  double time = 0.0;
  std::int32_t n_max_overlaps = 0;
  std::int32_t n_max_wall_overlaps = -1;
  bool rotation_dashpot = false;
  std::vector<IndexPair> pairs;
};
SsDemFile parse_ss_dem(std::span<const std::uint8_t> bytes, const std::string& file,
                       std::size_t n_particles);

// Cairn -> ss (standard records, 16-byte header with magic -1).
struct SsWriteOptions {
  ByteOrder order = ByteOrder::big;      // XDR; little = MPI-IO native files
  std::optional<double> length_unit_m;   // default 1 AU
  std::optional<double> mass_unit_kg;    // default 1 M_sun
  std::optional<double> time_unit_s;     // default: chosen so that the file's G is 1
  std::vector<std::int32_t> color;       // per particle; empty: 3 (PLANETESIMAL)
  std::vector<std::int32_t> org_idx;     // per particle; empty: the particle's id
};
// The code units the writer uses for a snapshot (and that the reader then assumes).
CodeUnits ss_write_units(const Snapshot& snap, const SsWriteOptions& options);
std::vector<std::uint8_t> encode_ss(const Snapshot& snap, const SsWriteOptions& options,
                                    const std::string& file);
// Writes atomically (temporary name, then rename).
void write_ss(const std::string& path, const Snapshot& snap, const SsWriteOptions& options = {});

}  // namespace cairn::formats
