#pragma once
// Suite files: a base scene plus parameter grids, expanded into one scene per run.
// Format and conventions: data/suites/*.toml and stats/REPORT.md.
#include <cstdint>
#include <string>
#include <utility>
#include <variant>
#include <vector>

namespace cairn::stats {

// A TOML scalar or array of scalars, kept with its type so that the scene text
// written for a run says exactly what the suite said.
struct SceneValue {
  std::variant<long long, double, bool, std::string, std::vector<SceneValue>> value;
};
std::string toml_literal(const SceneValue& v);   // e.g. 0.2, 100000, true, "ics.h5", [1.0, 2.0]

// A scene as sections of key = value (plus top-level keys such as `initial`).
struct FlatScene {
  std::vector<std::pair<std::string, SceneValue>> top_level;
  std::vector<std::pair<std::string, std::vector<std::pair<std::string, SceneValue>>>> sections;
};
// Sets "section.key" (or a top-level "key"), adding the section or key when absent.
void set_scene_value(FlatScene& scene, const std::string& dotted_key, const SceneValue& value);
std::string scene_to_toml(const FlatScene& scene);
FlatScene flat_scene_from_toml_text(const std::string& text, const std::string& origin);

struct SuiteAxis {
  std::vector<std::string> keys;                   // "section.key"; several = varied together
  std::string label;                               // used in run names ("f", "eps", ...)
  std::vector<std::vector<SceneValue>> values;     // one tuple (one value per key) per grid value
};

struct SuiteGroup {
  std::string suite_label;                         // the "suite" column of the tables ("1", "2")
  std::uint64_t runs_per_point = 1;
  std::vector<std::pair<std::string, SceneValue>> fixed;  // "section.key" = value for every run
  std::vector<SuiteAxis> axes;                     // Cartesian product over the axes
};

struct Suite {
  std::string name;
  std::string description;
  std::string caveat;                              // what the numbers can / cannot be compared with (report)
  std::uint64_t seed_base = 1;                     // k-th run of the expansion (0-based): seed_base + k
  FlatScene base;
  std::vector<SuiteGroup> groups;
  std::string source_text;
  std::string origin;
};

// Most runs one suite may expand to (runs_per_point x grid points, summed over the groups).
inline constexpr std::uint64_t kMaxSuiteRuns = 10000;

// Throws cairn::FileError naming the file and key (also when the suite expands to more than
// kMaxSuiteRuns runs: refused before anything is expanded). A relative `base_scene` path is
// taken relative to the suite file's folder.
Suite parse_suite_text(const std::string& text, const std::string& origin,
                       const std::string& base_directory);
Suite parse_suite_file(const std::string& path);

struct SuiteRun {
  std::string name;                                // s<suite>-<label><value>...-r<NN>
  std::string suite_label;
  std::size_t point_index = 0;                     // grid point within its group (0-based)
  std::uint64_t run_index = 1;                     // 1-based within its grid point
  std::uint64_t seed = 1;
  std::vector<std::pair<std::string, std::string>> parameters;  // "section.key" -> literal
  std::string scene_text;                          // full scene TOML for this run
};
// Every run in a fixed order (group, grid point, run index). Throws when two
// runs would get the same name.
std::vector<SuiteRun> expand_suite(const Suite& suite);

// The suite label encoded in a run folder name ("s2-f0.4-...-r01" -> "2"); "1" when
// the name does not start with s<label>- (catalogues from elsewhere).
std::string suite_label_from_run_name(const std::string& name);

}  // namespace cairn::stats
