// Suite folder layout, run stages (what a resumed suite still has to do) and the
// Slurm scripts, on constructed folders.
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include <unistd.h>

#include <gtest/gtest.h>

#include "core/error.hpp"
#include "stats/suite.hpp"
#include "stats/suite_runner.hpp"

namespace fs = std::filesystem;
using namespace cairn::stats;

namespace {

const char* three_runs = R"(
name = "three"
[base.run]
t_end_s = 10.0
[base.cloud]
n_particles = 50
[[group]]
runs_per_point = 1
[[group.axis]]
keys = ["cloud.f_rotation"]
label = "f"
values = [0.2, 0.4, 0.6]
)";

std::string slurp(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

struct TempDir {
  fs::path path = fs::temp_directory_path() / ("cairn_runner_test_" + std::to_string(::getpid()));
  TempDir() { fs::remove_all(path); }
  ~TempDir() { fs::remove_all(path); }
};

}  // namespace

TEST(SuiteRunner, LaysOutOneSceneFolderPerRun) {
  TempDir tmp;
  const Suite suite = parse_suite_text(three_runs, "three.toml", ".");
  const auto runs = expand_suite(suite);
  lay_out_suite_folder(suite, runs, tmp.path.string());
  EXPECT_EQ(slurp(tmp.path / "suite.toml"), std::string(three_runs));
  std::size_t n = 0;
  for (const auto& e : fs::directory_iterator(tmp.path / "runs")) {
    EXPECT_TRUE(fs::exists(e.path() / "scene.toml"));
    ++n;
  }
  EXPECT_EQ(n, 3u);
  EXPECT_EQ(slurp(tmp.path / "runs" / "s1-f0.4-r01" / "scene.toml"), runs[1].scene_text);
}

TEST(SuiteRunner, StagesFollowTheFilesPresent) {
  TempDir tmp;
  const fs::path run = tmp.path / "r";
  fs::create_directories(run);
  EXPECT_EQ(run_stage(run.string()), RunStage::fresh);
  std::ofstream(run / "diagnostics.csv") << "time_s\n";
  EXPECT_EQ(run_stage(run.string()), RunStage::fresh);  // no snapshot yet: start over
  std::ofstream(run / "snap_000100.h5") << "x";
  EXPECT_EQ(run_stage(run.string()), RunStage::started);
  fs::create_directories(run / "catalogue");
  std::ofstream(run / "catalogue" / "aggregates.csv") << "a\n";
  std::ofstream(run / "catalogue" / "systems.csv") << "a\n";
  EXPECT_EQ(run_stage(run.string()), RunStage::started);  // binaries.csv still missing
  std::ofstream(run / "catalogue" / "binaries.csv") << "a\n";
  EXPECT_EQ(run_stage(run.string()), RunStage::analysed);
}

TEST(SuiteRunner, ChangedSceneUnderAStartedRunIsAnError) {
  TempDir tmp;
  const Suite suite = parse_suite_text(three_runs, "three.toml", ".");
  const auto runs = expand_suite(suite);
  lay_out_suite_folder(suite, runs, tmp.path.string());
  std::ofstream(tmp.path / "runs" / "s1-f0.2-r01" / "snap_000010.h5") << "x";
  std::string changed = three_runs;
  changed.replace(changed.find("t_end_s = 10.0"), 14, "t_end_s = 20.0");
  const Suite suite2 = parse_suite_text(changed, "three.toml", ".");
  try {
    lay_out_suite_folder(suite2, expand_suite(suite2), tmp.path.string());
    FAIL() << "expected an error";
  } catch (const cairn::Error& e) {
    EXPECT_NE(std::string(e.what()).find("s1-f0.2-r01"), std::string::npos) << e.what();
  }
  // The same suite again is fine (a resume).
  EXPECT_NO_THROW(lay_out_suite_folder(suite, runs, tmp.path.string()));
}

TEST(SuiteRunner, SlurmArrayHasOneTaskPerRun) {
  TempDir tmp;
  const Suite suite = parse_suite_text(three_runs, "three.toml", ".");
  const auto runs = expand_suite(suite);
  lay_out_suite_folder(suite, runs, tmp.path.string());
  const auto s = write_slurm_scripts(runs, tmp.path.string(), "/opt/cairn/bin/cairn", 4);
  std::istringstream list(slurp(s.run_list_path));
  std::string line;
  std::size_t n = 0;
  while (std::getline(list, line)) EXPECT_EQ(line, runs[n++].name);
  EXPECT_EQ(n, 3u);
  const std::string array = slurp(s.array_script_path);
  EXPECT_NE(array.find("#SBATCH --array=0-2\n"), std::string::npos) << array;
  EXPECT_NE(array.find("#SBATCH --cpus-per-task=4\n"), std::string::npos);
  EXPECT_NE(array.find("run --resume"), std::string::npos);
  EXPECT_NE(array.find("'/opt/cairn/bin/cairn'"), std::string::npos);
  EXPECT_NE(slurp(s.submit_script_path).find("--dependency=afterany:"), std::string::npos);
  EXPECT_NE(slurp(s.report_script_path).find(" report "), std::string::npos);
}
