#pragma once
// Tipsy snapshots (gasoline, ChaNGa, pkdgrav's ss2bin), decoded from the byte
// layout: core/FORMATS.md "tipsy".
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "core/formats/byte_io.hpp"
#include "core/particles.hpp"

namespace cairn::formats {

inline constexpr std::size_t kTipsyHeaderBytes = 32;
inline constexpr std::size_t kTipsyGasBytes = 48;   // all-float records
inline constexpr std::size_t kTipsyDarkBytes = 36;
inline constexpr std::size_t kTipsyStarBytes = 44;

struct TipsyFile {
  std::string variant;          // "standard" (big-endian) or "native" (little-endian), "+double-pos" ...
  ByteOrder order = ByteOrder::big;
  bool double_pos = false;      // positions stored as f64
  bool double_vel = false;      // velocities stored as f64
  bool precision_ambiguous = false;  // file size fits double pos or double vel alike
  bool extended_counts = false; // PKDGRAV3 40-bit counts from the pad word
  double time = 0.0;            // code units (expansion factor in cosmological runs)
  std::int32_t ndim = 3;
  std::uint64_t n_gas = 0, n_dark = 0, n_star = 0;
  Particles particles;          // gas, then dark, then star; id = record index; code units;
                                // radius = eps (dark, star) or hsmooth (gas)
};

struct TipsyProbe {
  bool matched = false;
  bool signature = false;       // header fields consistent (ndim, counts), size wrong
  std::string reason;
};
TipsyProbe probe_tipsy(std::span<const std::uint8_t> bytes);

// Decodes either byte order and every precision variant; throws FileError
// naming the offset and the expected sizes.
TipsyFile parse_tipsy(std::span<const std::uint8_t> bytes, const std::string& file);

}  // namespace cairn::formats
