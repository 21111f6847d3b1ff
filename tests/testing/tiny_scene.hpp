#pragma once
// A 60-particle collapse with contacts that runs in about a second: the scene of the
// end-to-end tests that need a real run folder (analyze, report, provenance, docs).
#include <filesystem>
#include <sstream>
#include <string>

namespace cairn::testing {

inline constexpr const char* kTinyScene = R"([run]
t_end_s = 2.0e4
dt_s = "auto"
output_every_s = 1.0e4

[cloud]
n_particles = 60
radius_over_rhill = 0.3
f_rotation = 0.4

[contacts]
k_n = 1.0e12
steps_per_collision = 10
)";

// 120 particles over two free-fall times: a few planetesimals and a binary (seed fixed).
// The scene of the report end-to-end test and (through suite_base) the base of the suite one.
inline constexpr const char* kTwoFreeFallScene = R"([run]
t_end_s = 1.0e6
dt_s = "auto"
output_every_s = 2.5e5
seed = 7

[cloud]
n_particles = 120
mass_kg = 4.19e18
particle_density_kg_m3 = 1000.0
a_sun_au = 1.0
radius_over_rhill = 0.3
f_rotation = 0.4

[gravity]
theta = 0.5

[contacts]
k_n = 1.0e12
eps_n = 0.5
eps_t = 1.0
steps_per_collision = 10
)";

// A scene's tables as a suite's base: each [table] line becomes [base.table], and the
// seed line is dropped (a suite gives each run its seed from seed_base).
inline std::string suite_base(const std::string& scene) {
  std::istringstream in(scene);
  std::string out, line;
  while (std::getline(in, line)) {
    if (line.rfind("seed = ", 0) == 0) continue;
    out += (line.rfind("[", 0) == 0 ? "[base." + line.substr(1) : line) + "\n";
  }
  return out;
}

// A path in single quotes, for a shell command line.
inline std::string shell_quoted(const std::filesystem::path& p) { return "'" + p.string() + "'"; }

}  // namespace cairn::testing
