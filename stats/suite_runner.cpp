#include "stats/suite_runner.hpp"

#include <filesystem>
#include <fstream>
#include <sstream>

#include "core/atomic_file.hpp"
#include "core/error.hpp"

namespace cairn::stats {

namespace fs = std::filesystem;

RunStage run_stage(const std::string& run_directory) {
  const fs::path dir(run_directory);
  const fs::path cat = dir / "catalogue";
  if (fs::exists(cat / "aggregates.csv") && fs::exists(cat / "systems.csv") && fs::exists(cat / "binaries.csv"))
    return RunStage::analysed;
  if (fs::is_directory(dir)) {
    for (const auto& e : fs::directory_iterator(dir)) {
      const std::string n = e.path().filename().string();
      if (n.rfind("snap_", 0) == 0 && e.path().extension() == ".h5") return RunStage::started;
    }
  }
  return RunStage::fresh;
}

const char* run_stage_name(RunStage s) {
  switch (s) {
    case RunStage::fresh: return "fresh";
    case RunStage::started: return "started";
    case RunStage::analysed: return "analysed";
  }
  return "?";
}

void lay_out_suite_folder(const Suite& suite, const std::vector<SuiteRun>& runs, const std::string& suite_directory) {
  const fs::path root(suite_directory);
  fs::create_directories(root / "runs");
  write_text_file_atomically((root / "suite.toml").string(), suite.source_text);
  for (const SuiteRun& run : runs) {
    const fs::path dir = root / "runs" / run.name;
    fs::create_directories(dir);
    // `cairn run` rewrites scene.toml as it ran it, so the suite's own text is kept in
    // suite_scene.toml and compared there.
    const fs::path ours = dir / "suite_scene.toml";
    if (run_stage(dir.string()) != RunStage::fresh) {
      if (fs::exists(ours)) {
        std::ifstream in(ours);
        std::stringstream existing;
        existing << in.rdbuf();
        if (existing.str() != run.scene_text)
          throw FileError(ours.string(), "run " + run.name,
                          "this run was started from a different scene than the suite now gives; use a new --out "
                          "folder (or delete the run folder to redo it)");
      }
      continue;
    }
    write_text_file_atomically(ours.string(), run.scene_text);
    write_text_file_atomically((dir / "scene.toml").string(), run.scene_text);
  }
}

namespace {
std::string shell_quote(const std::string& s) {
  std::string out = "'";
  for (char c : s) {
    if (c == '\'') out += "'\\''";
    else out += c;
  }
  return out + "'";
}
}  // namespace

SlurmScripts write_slurm_scripts(const std::vector<SuiteRun>& runs, const std::string& suite_directory,
                                 const std::string& cairn_binary, int cpus_per_task) {
  if (runs.empty()) throw Error("suite has no runs");
  const fs::path root = fs::absolute(suite_directory).lexically_normal();
  const fs::path slurm = root / "slurm";
  fs::create_directories(slurm / "logs");
  SlurmScripts s;
  s.run_list_path = (slurm / "runs.txt").string();
  s.array_script_path = (slurm / "run_array.sh").string();
  s.report_script_path = (slurm / "report.sh").string();
  s.submit_script_path = (slurm / "submit.sh").string();
  std::string list;
  for (const auto& r : runs) list += r.name + "\n";
  write_text_file_atomically(s.run_list_path, list);

  const std::string q_root = shell_quote(root.string());
  const std::string q_bin = shell_quote(cairn_binary);
  std::string array;
  array += "#!/bin/bash\n";
  array += "# One array task per run of the suite (written by cairn suite --emit-slurm).\n";
  array += "# Resumable: a finished run is skipped, an interrupted one resumed.\n";
  array += "#SBATCH --job-name=cairn-run\n";
  array += "#SBATCH --array=0-" + std::to_string(runs.size() - 1) + "\n";
  array += "#SBATCH --cpus-per-task=" + std::to_string(cpus_per_task) + "\n";
  array += "#SBATCH --output=" + (slurm / "logs" / "run_%a.log").string() + "\n";
  array += "set -euo pipefail\n";
  array += "SUITE=" + q_root + "\nCAIRN=" + q_bin + "\n";
  array += "export OMP_NUM_THREADS=${SLURM_CPUS_PER_TASK:-1}\n";
  array += "NAME=$(sed -n \"$((SLURM_ARRAY_TASK_ID + 1))p\" \"$SUITE/slurm/runs.txt\")\n";
  array += "RUN=\"$SUITE/runs/$NAME\"\n";
  array += "CAT=\"$RUN/catalogue\"\n";
  array += "if [ -f \"$CAT/aggregates.csv\" ] && [ -f \"$CAT/systems.csv\" ] && [ -f \"$CAT/binaries.csv\" ]; then\n";
  array += "  echo \"$NAME: already analysed\"; exit 0\nfi\n";
  array += "if compgen -G \"$RUN/snap_*.h5\" > /dev/null; then\n";
  array += "  \"$CAIRN\" run --resume \"$RUN\"\nelse\n";
  array += "  \"$CAIRN\" run \"$RUN/scene.toml\" --out \"$RUN\"\nfi\n";
  array += "\"$CAIRN\" analyze \"$RUN\" --out \"$CAT\"\n";
  write_text_file_atomically(s.array_script_path, array);

  std::string report;
  report += "#!/bin/bash\n# The report of the suite, after every array task (written by cairn suite --emit-slurm).\n";
  report += "#SBATCH --job-name=cairn-report\n#SBATCH --cpus-per-task=1\n";
  report += "#SBATCH --output=" + (slurm / "logs" / "report.log").string() + "\n";
  report += "set -euo pipefail\n";
  report += q_bin + " report " + q_root + "\n";
  write_text_file_atomically(s.report_script_path, report);

  std::string submit;
  submit += "#!/bin/bash\n# Submits the run array and the report job that waits for it.\nset -euo pipefail\n";
  submit += "cd " + shell_quote(slurm.string()) + "\n";
  submit += "ARRAY=$(sbatch --parsable run_array.sh)\n";
  submit += "sbatch --dependency=afterany:${ARRAY%%;*} report.sh\n";
  submit += "echo \"submitted run array $ARRAY and its report job\"\n";
  write_text_file_atomically(s.submit_script_path, submit);
  for (const auto& p : {s.array_script_path, s.report_script_path, s.submit_script_path})
    fs::permissions(p, fs::perms::owner_exec | fs::perms::group_exec | fs::perms::others_exec, fs::perm_options::add);
  return s;
}

}  // namespace cairn::stats
