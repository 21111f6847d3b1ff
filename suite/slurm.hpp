#pragma once
// `cairn suite --emit-slurm`: a job array (one task per run) that survives the queue's
// time limit by requeueing itself, and a report job that runs once every run is
// finished. The scripts, their signals and their logs: suite/SUITE.md.
#include <string>
#include <vector>

#include "stats/suite.hpp"

namespace cairn::suite {

struct SlurmOptions {
  int cpus_per_task = 1;
  std::string time;                       // --time (Slurm's format, e.g. "2-00:00:00"); empty: the partition's
  std::string mem;                        // --mem (e.g. "4G"); empty: the partition's default
  std::string partition, account, qos;    // empty: not set
  std::vector<std::string> sbatch_lines;  // more options, "gres=gpu:1" or "--gres=gpu:1" -> "#SBATCH --gres=gpu:1"
  int signal_before_s = 300;              // the warning (USR1 to the batch shell) this long before the limit
};
// Throws Error naming the option when a value would break the script (a newline, or
// a signal time that is not positive).
void check_slurm_options(const SlurmOptions& o);

struct SlurmScripts {
  std::string run_list_path;      // SUITE/runs.txt, one run name per line (the array index order)
  std::string array_script_path;  // SUITE/slurm/run_array.sh
  std::string report_script_path; // SUITE/slurm/report.sh
  std::string submit_script_path; // SUITE/slurm/submit.sh: array job, then the report job
  std::string log_directory;      // SUITE/slurm/logs
};
// The paths write_slurm_scripts writes (nothing is written).
SlurmScripts slurm_script_paths(const std::string& suite_directory);

// Writes SUITE/suite.toml, SUITE/runs.txt and SUITE/slurm/ (no run folder: each array
// task lays out its own run). `suite_file` is the suite file each task reads (an
// absolute path is written); `cairn_binary` is written as an absolute path.
SlurmScripts write_slurm_scripts(const stats::Suite& suite, const std::vector<stats::SuiteRun>& runs,
                                 const std::string& suite_file, const std::string& suite_directory,
                                 const std::string& cairn_binary, const SlurmOptions& options);

}  // namespace cairn::suite
