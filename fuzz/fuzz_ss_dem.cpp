// libFuzzer: SSDEM .dem contact sidecar reader (N taken from the header itself).
#include <cstdint>
#include <span>

#include "core/error.hpp"
#include "core/formats/ss.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::span<const std::uint8_t> bytes(data, size);
  std::size_t n = 0;
  if (size >= 12)
    n = (std::size_t{data[8]} << 24) | (std::size_t{data[9]} << 16) | (std::size_t{data[10]} << 8) | data[11];
  try {
    const auto dem = cairn::formats::parse_ss_dem(bytes, "fuzz", n);
    for (const auto& [a, b] : dem.pairs)
      if (!(a < b && b < n)) __builtin_trap();
  } catch (const cairn::Error&) {
  }
  return 0;
}
