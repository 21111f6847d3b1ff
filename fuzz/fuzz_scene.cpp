// libFuzzer: the scene parser (core/scene.hpp). Any input is a parsed scene or a
// cairn::Error; a parsed scene satisfies the documented ranges.
#include <cmath>
#include <cstdint>
#include <string>

#include "core/error.hpp"
#include "core/scene.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    const cairn::Scene s = cairn::parse_scene_text(text, "fuzz.toml");
    if (!(s.run.t_end_s > 0.0) || !std::isfinite(s.run.t_end_s)) __builtin_trap();
    if (s.run.diagnostics_every_steps < 1) __builtin_trap();
    if (s.cloud && (s.cloud->n_particles < 1 || s.cloud->n_particles > 100000000)) __builtin_trap();
  } catch (const cairn::Error&) {
  }
  return 0;
}
