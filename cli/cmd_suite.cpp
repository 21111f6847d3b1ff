// `cairn suite`: the options, then one call to the suite library (suite/command.hpp),
// which lays out the folder, runs the runs, emits the Slurm scripts or reports the state.
#include <iostream>
#include <memory>
#include <string>

#include "cli/commands.hpp"
#include "suite/command.hpp"

namespace cairn::cli {

void add_suite_command(CLI::App& app) {
  auto o = std::make_shared<suite::SuiteCommandOptions>();
  auto* sub = app.add_subcommand(
      "suite", R"help(Run a suite of collapse runs (a base scene x a parameter grid x runs per point), analyse
each run and write the report. Resumable: analysed runs are skipped, interrupted ones resumed.
SIGINT/SIGTERM/SIGHUP stop the running runs cleanly (final snapshots) and exit with 128 + the signal.
`cairn suite DIR --status` shows where every run of a suite folder is.)help");
  sub->add_option("SUITE", o->suite, "suite file, or demo / quick / paper (data/suites/); with --status: the suite folder")
      ->capture_default_str();
  sub->add_option("--out", o->out, "suite folder to write (runs/NAME/..., report/)");
  sub->add_option("--jobs,-j", o->jobs, "runs at a time (default: one per hardware thread)")->check(CLI::NonNegativeNumber);
  sub->add_option("--only", o->only, "run only this run (a name as --dry-run lists it; repeat for more)")
      ->allow_extra_args(false);
  sub->add_flag("--dry-run", o->dry_run, "print the runs and what each needs; write nothing");
  sub->add_flag("--status", o->status,
                "one line per run of the suite folder (not started / running at t / finished / failed) and totals");
  sub->add_flag("--check", o->check, "with --status: exit 1 naming the runs that are not finished");
  sub->add_flag("--no-report", o->no_report, "run and analyse only");
  sub->add_option("--run-log", o->run_log, "append every run's output to this file (default: runs/NAME/run.log)");
  auto* slurm = sub->add_option_group("Slurm", "with --emit-slurm");
  slurm->add_flag("--emit-slurm", o->emit_slurm,
                  "write a Slurm job array (one task per run, requeued at the time limit) and a report job instead of "
                  "running");
  slurm->add_option("--cpus-per-task", o->slurm.cpus_per_task, "cpus per array task")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  slurm->add_option("--time", o->slurm.time, "time limit of each job (sbatch --time, e.g. 1-00:00:00)");
  slurm->add_option("--mem", o->slurm.mem, "memory per job (sbatch --mem, e.g. 4G)");
  slurm->add_option("--partition", o->slurm.partition, "sbatch --partition");
  slurm->add_option("--account", o->slurm.account, "sbatch --account");
  slurm->add_option("--qos", o->slurm.qos, "sbatch --qos");
  slurm->add_option("--sbatch-line", o->slurm.sbatch_lines, "another sbatch option for both jobs, e.g. gres=gpu:1 (repeat for more)")
      ->allow_extra_args(false);
  slurm->add_option("--signal-before", o->slurm.signal_before_s,
                    "seconds before the time limit at which a run stops and requeues itself")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  sub->callback([o] {
    const int code = suite::run_suite_command(*o, std::cout);
    if (code != 0) throw CLI::RuntimeError(code);
  });
}

}  // namespace cairn::cli
