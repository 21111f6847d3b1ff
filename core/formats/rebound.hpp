#pragma once
// REBOUND binary files and Simulationarchives (little-endian LP64 struct dumps),
// decoded from the byte layout: core/FORMATS.md "REBOUND". 3.x-4.x files use
// typed fields and 128-byte particles, 5.x named fields and 112-byte particles.
// Every snapshot after the first stores only the fields that differ from
// snapshot 0; it is rebuilt by overlaying them on snapshot 0.
#include <cstdint>
#include <map>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "core/formats/byte_io.hpp"
#include "core/particles.hpp"

namespace cairn::formats {

inline constexpr std::size_t kReboundHeaderBytes = 64;
inline constexpr std::size_t kReboundParticleBytesV3 = 128;
inline constexpr std::size_t kReboundParticleBytesV5 = 112;
inline constexpr const char* kReboundMagic = "REBOUND Binary File. Version: ";

struct ReboundFieldRef {
  std::size_t offset = 0;   // of the data
  std::size_t size = 0;
};
using ReboundFields = std::map<std::string, ReboundFieldRef>;  // by name (3.x-4.x: names of known ids, else "#id")

// Where every snapshot's fields are; built without decoding particles.
struct ReboundIndex {
  std::string version;      // "4.0.0"
  int major = 0, minor = 0, patch = 0;
  bool named_fields = false;  // 5.x
  int sa_version = 0;         // simulationarchive_version of snapshot 0 (0 when absent)
  std::vector<ReboundFields> snapshots;  // fields as stored (later ones: only changed fields)
};

bool looks_like_rebound(std::span<const std::uint8_t> bytes);
ReboundIndex index_rebound(std::span<const std::uint8_t> bytes, const std::string& file);

// One snapshot in the file's code units.
struct ReboundSnapshot {
  double t = 0.0, G = 1.0;
  std::optional<double> dt;
  bool has_G = false;
  std::size_t n_total = 0, n_var = 0;
  std::optional<std::uint64_t> n_active;     // absent or "all" when not set
  Particles particles;                       // real particles with m > 0; spin zero
  std::vector<std::uint64_t> index_in_file;  // each kept particle's index in the file
  std::vector<std::string> names;            // 5.x names ("" when unnamed); empty for 3.x-4.x
  std::size_t n_massless_dropped = 0;
  bool ids_from_hash = false;                // 3.x-4.x: every hash non-zero and unique
  std::vector<std::uint32_t> unit_hashes;    // python_unit_* values, non-zero ones
};
ReboundSnapshot decode_rebound(std::span<const std::uint8_t> bytes, const std::string& file,
                               const ReboundIndex& index, std::size_t k);

// MurmurHash3 (x86, 32-bit) with REBOUND's seed, as used for its unit names.
std::uint32_t rebound_hash(const std::string& name);

// A REBOUND Python unit name recovered from its hash.
struct ReboundUnit {
  std::string name;
  char dimension = '?';     // 'L', 'M' or 'T'
  double si = 0.0;          // metres, kilograms or seconds
};
std::optional<ReboundUnit> rebound_unit_from_hash(std::uint32_t hash);

}  // namespace cairn::formats
