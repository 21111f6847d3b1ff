#pragma once
// The parts of `cairn suite` that need no process: laying out the suite folder,
// telling what each run still needs, and the Slurm scripts.
#include <string>
#include <vector>

#include "stats/suite.hpp"

namespace cairn::stats {

enum class RunStage {
  fresh,      // no snapshot yet: `cairn run SCENE --out RUN`
  started,    // snapshots but no catalogue: `cairn run --resume RUN`, then analyze
  analysed    // catalogue/ holds aggregates.csv, systems.csv, binaries.csv: skipped
};
RunStage run_stage(const std::string& run_directory);
const char* run_stage_name(RunStage s);

// Writes SUITE/suite.toml (the suite text as run) and, for every run not yet
// started, SUITE/runs/NAME/scene.toml and suite_scene.toml (the same text, kept
// because `cairn run` rewrites scene.toml). A started run whose suite_scene.toml
// differs from the suite's scene is an error naming the run, so results never mix.
void lay_out_suite_folder(const Suite& suite, const std::vector<SuiteRun>& runs, const std::string& suite_directory);

struct SlurmScripts {
  std::string run_list_path;      // SUITE/slurm/runs.txt, one run name per line
  std::string array_script_path;  // SUITE/slurm/run_array.sh
  std::string report_script_path; // SUITE/slurm/report.sh
  std::string submit_script_path; // SUITE/slurm/submit.sh: array job, then report afterany
};
// `cairn_binary` is written into the scripts as an absolute path.
SlurmScripts write_slurm_scripts(const std::vector<SuiteRun>& runs, const std::string& suite_directory,
                                 const std::string& cairn_binary, int cpus_per_task);

}  // namespace cairn::stats
