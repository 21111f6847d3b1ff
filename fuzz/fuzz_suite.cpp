// libFuzzer: the suite parser (stats/suite.hpp) and its expansion. Any input is a suite
// or a cairn::Error; every expanded run has a name and a scene text.
#include <cstdint>
#include <string>

#include "core/error.hpp"
#include "stats/suite.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    const cairn::stats::Suite suite = cairn::stats::parse_suite_text(text, "fuzz_suite.toml", "/nonexistent-fuzz-dir");
    // Expand only small grids: the size of a grid is the parser's business, not a crash.
    double runs = 0.0;
    for (const auto& g : suite.groups) {
      double point = static_cast<double>(g.runs_per_point);
      for (const auto& axis : g.axes) point *= static_cast<double>(axis.values.size());
      runs += point;
    }
    if (runs > 2000.0) return 0;
    for (const auto& r : cairn::stats::expand_suite(suite))
      if (r.name.empty() || r.scene_text.empty()) __builtin_trap();
  } catch (const cairn::Error&) {
  }
  return 0;
}
