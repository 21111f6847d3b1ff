// libFuzzer: tipsy reader.
#include <cstdint>
#include <span>

#include "core/error.hpp"
#include "core/formats/tipsy.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  try {
    const auto t = cairn::formats::parse_tipsy(std::span<const std::uint8_t>(data, size), "fuzz");
    if (t.particles.size() != t.n_gas + t.n_dark + t.n_star) __builtin_trap();
  } catch (const cairn::Error&) {
  }
  return 0;
}
