#include "suite/slurm.hpp"

#include <filesystem>

#include "core/atomic_file.hpp"
#include "core/error.hpp"
#include "suite/suite_runner.hpp"

namespace cairn::suite {

namespace fs = std::filesystem;

namespace {

std::string shell_quote(const std::string& s) {
  std::string out = "'";
  for (char c : s) {
    if (c == '\'') out += "'\\''";
    else out += c;
  }
  return out + "'";
}

// The #SBATCH lines both jobs share: where and how long they may run.
std::string placement_lines(const SlurmOptions& o) {
  std::string s;
  if (!o.time.empty()) s += "#SBATCH --time=" + o.time + "\n";
  if (!o.mem.empty()) s += "#SBATCH --mem=" + o.mem + "\n";
  if (!o.partition.empty()) s += "#SBATCH --partition=" + o.partition + "\n";
  if (!o.account.empty()) s += "#SBATCH --account=" + o.account + "\n";
  if (!o.qos.empty()) s += "#SBATCH --qos=" + o.qos + "\n";
  // "gres=gpu:1" and "--gres=gpu:1" both give "#SBATCH --gres=gpu:1".
  for (const auto& line : o.sbatch_lines) s += "#SBATCH " + (line[0] == '-' ? line : "--" + line) + "\n";
  return s;
}

std::string array_script(std::size_t n_runs, const fs::path& root, const std::string& suite_file,
                         const std::string& cairn_binary, const SlurmOptions& o) {
  const fs::path logs = root / "slurm" / "logs";
  std::string s;
  s += "#!/bin/bash\n";
  s += "# One array task per run of the suite (written by cairn suite --emit-slurm; see suite/SUITE.md).\n";
  s += "# A task lays out its run, runs or resumes it and analyses it; a finished run is skipped.\n";
  s += "# Before the time limit Slurm sends USR1 to this script: the run writes its final snapshot,\n";
  s += "# the task requeues itself and the next attempt resumes it exactly.\n";
  s += "#SBATCH --job-name=cairn-run\n";
  s += "#SBATCH --array=0-" + std::to_string(n_runs - 1) + "\n";
  s += "#SBATCH --cpus-per-task=" + std::to_string(o.cpus_per_task) + "\n";
  s += placement_lines(o);
  s += "#SBATCH --requeue\n";
  s += "#SBATCH --signal=B:USR1@" + std::to_string(o.signal_before_s) + "\n";
  s += "#SBATCH --open-mode=append\n";
  s += "#SBATCH --output=" + (logs / "run_%A_%a.log").string() + "\n";
  s += "set -uo pipefail\n";
  s += "# The traps first: the warning may come at any time (USR1 would otherwise end this shell).\n";
  s += "child=\"\" warned=\"\" signalled=\"\"\n";
  s += "# USR1: the time-limit warning. TERM/INT: scancel or the limit itself (no requeue).\n";
  s += "on_warning() { warned=1; signalled=1; [ -n \"$child\" ] && kill -TERM \"$child\" 2>/dev/null; }\n";
  s += "on_stop() { signalled=1; [ -n \"$child\" ] && kill -TERM \"$child\" 2>/dev/null; }\n";
  s += "trap on_warning USR1\ntrap on_stop TERM INT\n";
  s += "SUITE=" + shell_quote(root.string()) + "\n";
  s += "SUITE_FILE=" + shell_quote(suite_file) + "\n";
  s += "CAIRN=" + shell_quote(cairn_binary) + "\n";
  s += "ATTEMPT=${SLURM_RESTART_COUNT:-0}\n";
  s += "NAME=$(sed -n \"$((SLURM_ARRAY_TASK_ID + 1))p\" \"$SUITE/runs.txt\")\n";
  s += "[ -n \"$NAME\" ] || { echo \"no run number $SLURM_ARRAY_TASK_ID in $SUITE/runs.txt\"; exit 1; }\n";
  s += "LOG=\"$SUITE/slurm/logs/run_${SLURM_ARRAY_JOB_ID}_${SLURM_ARRAY_TASK_ID}_attempt${ATTEMPT}.log\"\n";
  s += "echo \"$(date '+%F %T') $NAME: attempt $ATTEMPT on $(hostname), output in $LOG\"\n";
  s += "export OMP_NUM_THREADS=${SLURM_CPUS_PER_TASK:-1}\n";
  s += "\"$CAIRN\" suite \"$SUITE_FILE\" --out \"$SUITE\" --only \"$NAME\" --jobs 1 --no-report --run-log \"$LOG\" "
       ">>\"$LOG\" 2>&1 &\n";
  s += "child=$!\n";
  s += "[ -n \"$warned\" ] && kill -TERM \"$child\" 2>/dev/null  # the warning came before $child was set\n";
  s += "wait \"$child\"; rc=$?\n";
  s += "# A trap interrupts `wait`; wait again for the child's own exit status.\n";
  s += "while [ -n \"$signalled\" ]; do\n";
  s += "  signalled=\"\"\n  wait \"$child\"; r=$?\n  [ \"$r\" -eq 127 ] || rc=$r\ndone\n";
  s += "if [ \"$rc\" -eq 0 ]; then\n";
  s += "  echo \"$(date '+%F %T') $NAME: finished\"; exit 0\nfi\n";
  s += "if [ -n \"$warned\" ] && [ \"$rc\" -eq 143 ]; then\n";
  s += "  echo \"$(date '+%F %T') $NAME: stopped before the time limit (final snapshot written); requeued\"\n";
  // The task by array id and index: one task's SLURM_JOB_ID equals the array's id, and
  // requeueing that would requeue every task of the array, finished ones included.
  s += "  scontrol requeue \"${SLURM_ARRAY_JOB_ID}_${SLURM_ARRAY_TASK_ID}\" && exit 0\n";
  s += "  echo \"$NAME: scontrol requeue ${SLURM_ARRAY_JOB_ID}_${SLURM_ARRAY_TASK_ID} failed; resubmit with: bash "
       "$SUITE/slurm/submit.sh\"; exit 1\n";
  s += "fi\n";
  s += "echo \"$(date '+%F %T') $NAME: stopped or failed (exit $rc), not requeued; see $LOG\"\n";
  s += "exit \"$rc\"\n";
  return s;
}

std::string report_script(const fs::path& root, const std::string& cairn_binary, const SlurmOptions& o) {
  const fs::path slurm = root / "slurm";
  std::string s;
  s += "#!/bin/bash\n";
  s += "# The report of the suite (written by cairn suite --emit-slurm). It starts once every array\n";
  s += "# task has ended (and waits again while a task is being requeued), and writes the report only when every run is\n";
  s += "# finished; otherwise it names the runs that are not and exits 1.\n";
  s += "#SBATCH --job-name=cairn-report\n#SBATCH --cpus-per-task=1\n";
  s += placement_lines(o);
  s += "#SBATCH --output=" + (slurm / "logs" / "report_%j.log").string() + "\n";
  s += "set -uo pipefail\n";
  s += "SUITE=" + shell_quote(root.string()) + "\nCAIRN=" + shell_quote(cairn_binary) + "\n";
  s += "ARRAY=${1:-}  # the run array's job id (submit.sh passes it)\n";
  s += "WAITS=${2:-0}  # how often this report has already waited for a requeued task\n";
  s += "if ! \"$CAIRN\" suite \"$SUITE\" --status --check; then\n";
  // Slurm counts a task that is being requeued as ended for a moment, so `afterany` may
  // start this job between a task's requeue and its next attempt. A task whose last outcome
  // line says "requeued" has not ended: wait for the array again (30 s later at the
  // earliest, and 10 times at most, so that a task Slurm lost cannot make it loop).
  s += "  in_play=\"\"\n";
  s += "  for log in \"$SUITE\"/slurm/logs/run_\"${ARRAY:-none}\"_*.log; do\n";
  s += "    case \"$log\" in *_attempt*.log) continue ;; esac\n";
  s += "    [ -f \"$log\" ] || continue\n";
  s += "    last=$(grep -E ': (attempt [0-9]+ on |finished$|stopped |scontrol requeue )' \"$log\" | tail -n 1)\n";
  s += "    case \"$last\" in *'; requeued') in_play=\"$in_play ${log##*/}\" ;; esac\n";
  s += "  done\n";
  s += "  if [ -n \"$in_play\" ] && [ \"$WAITS\" -lt 10 ]; then\n";
  s += "    next=$(sbatch --parsable --begin=now+30 --dependency=afterany:\"$ARRAY\" \"$SUITE/slurm/report.sh\" "
       "\"$ARRAY\" $((WAITS + 1))) || { echo \"report: could not resubmit; run: bash $SUITE/slurm/submit.sh\"; exit 1; }\n";
  s += "    echo \"report: tasks requeued, not yet restarted (${in_play# }); the report waits for them as job ${next%%;*}\"\n";
  s += "    exit 0\n  fi\n";
  s += "  echo \"report: not written; once the cause is fixed, resubmit with: bash $SUITE/slurm/submit.sh\"\n";
  s += "  exit 1\nfi\n";
  s += "exec \"$CAIRN\" report \"$SUITE\"\n";
  return s;
}

std::string submit_script(const fs::path& root) {
  const fs::path slurm = root / "slurm";
  std::string s;
  s += "#!/bin/bash\n";
  s += "# Submits the run array and the report job that waits for it (finished runs are skipped,\n";
  s += "# so this is also how an unfinished suite is resubmitted).\n";
  s += "set -euo pipefail\n";
  s += "cd " + shell_quote(slurm.string()) + "\n";
  s += "ARRAY=$(sbatch --parsable run_array.sh)\nARRAY=${ARRAY%%;*}\n";
  s += "REPORT=$(sbatch --parsable --dependency=afterany:$ARRAY report.sh \"$ARRAY\")\nREPORT=${REPORT%%;*}\n";
  s += "echo \"submitted run array $ARRAY and report job $REPORT\"\n";
  s += "echo \"watch it with: cairn suite " + root.string() + " --status\"\n";
  return s;
}

}  // namespace

void check_slurm_options(const SlurmOptions& o) {
  const std::vector<std::pair<std::string, std::string>> values = {
      {"--time", o.time}, {"--mem", o.mem}, {"--partition", o.partition}, {"--account", o.account}, {"--qos", o.qos}};
  for (const auto& [name, value] : values)
    if (value.find_first_of("\n\r") != std::string::npos) throw Error(name + ": a value may not hold a line break");
  for (const auto& line : o.sbatch_lines) {
    if (line.find_first_of("\n\r") != std::string::npos)
      throw Error("--sbatch-line \"" + line + "\": may not hold a line break (repeat the option instead)");
    if (line.empty() || line == "-" || line == "--")
      throw Error("--sbatch-line: give an sbatch option such as gres=gpu:1");
  }
  if (o.cpus_per_task < 1) throw Error("--cpus-per-task must be at least 1");
  if (o.signal_before_s < 1) throw Error("--signal-before must be at least 1 s");
}

SlurmScripts slurm_script_paths(const std::string& suite_directory) {
  const fs::path root = fs::absolute(suite_directory).lexically_normal();
  const fs::path slurm = root / "slurm";
  SlurmScripts s;
  s.run_list_path = (root / "runs.txt").string();
  s.array_script_path = (slurm / "run_array.sh").string();
  s.report_script_path = (slurm / "report.sh").string();
  s.submit_script_path = (slurm / "submit.sh").string();
  s.log_directory = (slurm / "logs").string();
  return s;
}

SlurmScripts write_slurm_scripts(const stats::Suite& suite, const std::vector<stats::SuiteRun>& runs,
                                 const std::string& suite_file, const std::string& suite_directory,
                                 const std::string& cairn_binary, const SlurmOptions& options) {
  if (runs.empty()) throw Error("suite has no runs");
  check_slurm_options(options);
  const fs::path root = fs::absolute(suite_directory).lexically_normal();
  const SlurmScripts s = slurm_script_paths(suite_directory);
  write_suite_record(suite, runs, root.string());
  fs::create_directories(s.log_directory);
  const std::string suite_path = fs::absolute(suite_file).lexically_normal().string();
  write_text_file_atomically(s.array_script_path, array_script(runs.size(), root, suite_path, cairn_binary, options));
  write_text_file_atomically(s.report_script_path, report_script(root, cairn_binary, options));
  write_text_file_atomically(s.submit_script_path, submit_script(root));
  for (const auto& p : {s.array_script_path, s.report_script_path, s.submit_script_path})
    fs::permissions(p, fs::perms::owner_exec | fs::perms::group_exec | fs::perms::others_exec, fs::perm_options::add);
  return s;
}

}  // namespace cairn::suite
