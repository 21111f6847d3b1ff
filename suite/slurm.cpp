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
  s += R"sh(#!/bin/bash
# One array task per run of the suite (written by cairn suite --emit-slurm; see suite/SUITE.md).
# A task lays out its run, runs or resumes it and analyses it; a finished run is skipped.
# Before the time limit Slurm sends USR1 to this script: the run writes its final snapshot,
# the task requeues itself and the next attempt resumes it exactly.
#SBATCH --job-name=cairn-run
)sh";
  s += "#SBATCH --array=0-" + std::to_string(n_runs - 1) + "\n";
  s += "#SBATCH --cpus-per-task=" + std::to_string(o.cpus_per_task) + "\n";
  s += placement_lines(o);
  s += "#SBATCH --requeue\n";
  s += "#SBATCH --signal=B:USR1@" + std::to_string(o.signal_before_s) + "\n";
  s += "#SBATCH --open-mode=append\n";
  s += "#SBATCH --output=" + (logs / "run_%A_%a.log").string() + "\n";
  s += R"sh(set -uo pipefail
# The traps first: the warning may come at any time (USR1 would otherwise end this shell).
child="" warned="" signalled=""
# USR1: the time-limit warning. TERM/INT: scancel or the limit itself (no requeue).
on_warning() { warned=1; signalled=1; [ -n "$child" ] && kill -TERM "$child" 2>/dev/null; }
on_stop() { signalled=1; [ -n "$child" ] && kill -TERM "$child" 2>/dev/null; }
trap on_warning USR1
trap on_stop TERM INT
)sh";
  s += "SUITE=" + shell_quote(root.string()) + "\n";
  s += "SUITE_FILE=" + shell_quote(suite_file) + "\n";
  s += "CAIRN=" + shell_quote(cairn_binary) + "\n";
  s += R"sh(ATTEMPT=${SLURM_RESTART_COUNT:-0}
NAME=$(sed -n "$((SLURM_ARRAY_TASK_ID + 1))p" "$SUITE/runs.txt")
[ -n "$NAME" ] || { echo "no run number $SLURM_ARRAY_TASK_ID in $SUITE/runs.txt"; exit 1; }
LOG="$SUITE/slurm/logs/run_${SLURM_ARRAY_JOB_ID}_${SLURM_ARRAY_TASK_ID}_attempt${ATTEMPT}.log"
echo "$(date '+%F %T') $NAME: attempt $ATTEMPT on $(hostname), output in $LOG"
export OMP_NUM_THREADS=${SLURM_CPUS_PER_TASK:-1}
"$CAIRN" suite "$SUITE_FILE" --out "$SUITE" --only "$NAME" --jobs 1 --no-report --run-log "$LOG" >>"$LOG" 2>&1 &
child=$!
[ -n "$warned" ] && kill -TERM "$child" 2>/dev/null  # the warning came before $child was set
wait "$child"; rc=$?
# A trap interrupts `wait`; wait again for the child's own exit status.
while [ -n "$signalled" ]; do
  signalled=""
  wait "$child"; r=$?
  [ "$r" -eq 127 ] || rc=$r
done
if [ "$rc" -eq 0 ]; then
  echo "$(date '+%F %T') $NAME: finished"; exit 0
fi
if [ -n "$warned" ] && [ "$rc" -eq 143 ]; then
  echo "$(date '+%F %T') $NAME: stopped before the time limit (final snapshot written); requeued"
)sh";
  // The task by array id and index: one task's SLURM_JOB_ID equals the array's id, and
  // requeueing that would requeue every task of the array, finished ones included.
  s += R"sh(  scontrol requeue "${SLURM_ARRAY_JOB_ID}_${SLURM_ARRAY_TASK_ID}" && exit 0
  echo "$NAME: scontrol requeue ${SLURM_ARRAY_JOB_ID}_${SLURM_ARRAY_TASK_ID} failed; resubmit with: bash $SUITE/slurm/submit.sh"; exit 1
fi
echo "$(date '+%F %T') $NAME: stopped or failed (exit $rc), not requeued; see $LOG"
exit "$rc"
)sh";
  return s;
}

std::string report_script(const fs::path& root, const std::string& cairn_binary, const SlurmOptions& o) {
  const fs::path slurm = root / "slurm";
  std::string s;
  s += R"sh(#!/bin/bash
# The report of the suite (written by cairn suite --emit-slurm). It starts once every array
# task has ended (and waits again while a task is being requeued), and writes the report only when every run is
# finished; otherwise it names the runs that are not and exits 1.
#SBATCH --job-name=cairn-report
#SBATCH --cpus-per-task=1
)sh";
  s += placement_lines(o);
  s += "#SBATCH --output=" + (slurm / "logs" / "report_%j.log").string() + "\n";
  s += "set -uo pipefail\n";
  s += "SUITE=" + shell_quote(root.string()) + "\nCAIRN=" + shell_quote(cairn_binary) + "\n";
  s += R"sh(ARRAY=${1:-}  # the run array's job id (submit.sh passes it)
WAITS=${2:-0}  # how often this report has already waited for a requeued task
if ! "$CAIRN" suite "$SUITE" --status --check; then
)sh";
  // Slurm counts a task that is being requeued as ended for a moment, so `afterany` may
  // start this job between a task's requeue and its next attempt. A task whose last outcome
  // line says "requeued" has not ended: wait for the array again (30 s later at the
  // earliest, and 10 times at most, so that a task Slurm lost cannot make it loop).
  s += R"sh(  in_play=""
  for log in "$SUITE"/slurm/logs/run_"${ARRAY:-none}"_*.log; do
    case "$log" in *_attempt*.log) continue ;; esac
    [ -f "$log" ] || continue
    last=$(grep -E ': (attempt [0-9]+ on |finished$|stopped |scontrol requeue )' "$log" | tail -n 1)
    case "$last" in *'; requeued') in_play="$in_play ${log##*/}" ;; esac
  done
  if [ -n "$in_play" ] && [ "$WAITS" -lt 10 ]; then
    next=$(sbatch --parsable --begin=now+30 --dependency=afterany:"$ARRAY" "$SUITE/slurm/report.sh" "$ARRAY" $((WAITS + 1))) || { echo "report: could not resubmit; run: bash $SUITE/slurm/submit.sh"; exit 1; }
    echo "report: tasks requeued, not yet restarted (${in_play# }); the report waits for them as job ${next%%;*}"
    exit 0
  fi
  echo "report: not written; once the cause is fixed, resubmit with: bash $SUITE/slurm/submit.sh"
  exit 1
fi
exec "$CAIRN" report "$SUITE"
)sh";
  return s;
}

std::string submit_script(const fs::path& root) {
  const fs::path slurm = root / "slurm";
  std::string s;
  s += R"sh(#!/bin/bash
# Submits the run array and the report job that waits for it (finished runs are skipped,
# so this is also how an unfinished suite is resubmitted).
set -euo pipefail
)sh";
  s += "cd " + shell_quote(slurm.string()) + "\n";
  s += R"sh(ARRAY=$(sbatch --parsable run_array.sh)
ARRAY=${ARRAY%%;*}
REPORT=$(sbatch --parsable --dependency=afterany:$ARRAY report.sh "$ARRAY")
REPORT=${REPORT%%;*}
echo "submitted run array $ARRAY and report job $REPORT"
)sh";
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
