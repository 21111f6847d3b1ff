#pragma once
// A 60-particle collapse with contacts that runs in about a second: the scene of the
// end-to-end tests that need a real run folder (analyze, report, provenance, docs).
#include <filesystem>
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

// A path in single quotes, for a shell command line.
inline std::string shell_quoted(const std::filesystem::path& p) { return "'" + p.string() + "'"; }

}  // namespace cairn::testing
