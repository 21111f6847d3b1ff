// libFuzzer: REBOUND binary / Simulationarchive reader (index, then every snapshot).
#include <algorithm>
#include <cstdint>
#include <span>

#include "core/error.hpp"
#include "core/formats/rebound.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::span<const std::uint8_t> bytes(data, size);
  try {
    const auto idx = cairn::formats::index_rebound(bytes, "fuzz");
    const std::size_t n = std::min<std::size_t>(idx.snapshots.size(), 64);
    for (std::size_t k = 0; k < n; ++k) {
      try {
        (void)cairn::formats::decode_rebound(bytes, "fuzz", idx, k);
      } catch (const cairn::Error&) {
      }
    }
  } catch (const cairn::Error&) {
  }
  return 0;
}
