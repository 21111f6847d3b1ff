#include "suite/command.hpp"

#include <algorithm>
#include <filesystem>
#include <ostream>
#include <set>

#include "core/error.hpp"
#include "core/scene.hpp"
#include "stats/suite.hpp"
#include "suite/process.hpp"
#include "suite/scheduler.hpp"
#include "suite/suite_runner.hpp"

namespace cairn::suite {

namespace fs = std::filesystem;

namespace {

std::vector<stats::SuiteRun> select_runs(const std::vector<stats::SuiteRun>& runs, const std::vector<std::string>& only,
                                         const std::string& suite_path) {
  if (only.empty()) return runs;
  std::vector<stats::SuiteRun> selected;
  for (const auto& name : only) {
    const auto it = std::find_if(runs.begin(), runs.end(), [&](const stats::SuiteRun& r) { return r.name == name; });
    if (it == runs.end()) throw FileError(suite_path, "--only " + name, "the suite has no run of that name (see --dry-run)");
    selected.push_back(*it);
  }
  return selected;
}

int print_status(const SuiteCommandOptions& o, std::ostream& out) {
  const std::string dir = o.out.empty() ? o.suite : o.out;
  std::vector<RunStatus> states;
  for (const auto& name : read_run_list(dir)) states.push_back(run_status(dir, name));
  out << format_status(states) << std::flush;
  if (o.check) {
    std::string list;
    std::size_t n = 0;
    for (const auto& s : states) {
      if (s.state == RunState::finished) continue;
      ++n;
      list += (list.empty() ? "" : ", ") + s.name + " (" + run_state_name(s.state) + ")";
    }
    if (n > 0)
      throw Error(std::to_string(n) + " of " + std::to_string(states.size()) + " runs of " + dir +
                  " are not finished: " + list);
  }
  return 0;
}

void print_dry_run(const SuiteCommandOptions& o, const std::vector<stats::SuiteRun>& runs, std::ostream& out) {
  for (const auto& run : runs) {
    const std::string dir = run_directory(o.out, run.name);
    const RunStage stage = run_stage(dir);
    const char* what = o.emit_slurm ? "array task"
                       : stage == RunStage::analysed ? "already analysed, would be skipped"
                       : stage == RunStage::started  ? "would be resumed"
                                                     : "would be started";
    out << run.name << "  seed " << run.seed;
    for (const auto& [key, value] : run.parameters) out << "  " << key << " = " << value;
    out << "  (" << what << ")\n";
  }
  if (o.emit_slurm) {
    const SlurmScripts s = slurm_script_paths(o.out);
    out << "would write " << s.run_list_path << ", " << s.array_script_path << ", " << s.report_script_path << " and "
        << s.submit_script_path << "\n";
  } else {
    out << "would lay out " << o.out << "/runs/NAME for each run and run them\n";
  }
  out << "dry run: " << runs.size() << " runs, nothing written\n";
}

}  // namespace

std::string resolve_suite_path(const std::string& s) {
  if (fs::exists(s)) return s;
  const std::string shipped = find_cairn_resource("data/suites/" + s + (s.ends_with(".toml") ? "" : ".toml"));
  if (!shipped.empty()) return shipped;
  throw Error(s + ": no such suite file (and no data/suites/" + s + ".toml shipped with this build)");
}

int run_suite_command(const SuiteCommandOptions& o, std::ostream& out) {
  if (o.status) return print_status(o, out);
  if (o.check) throw Error("cairn suite: --check goes with --status");
  if (o.out.empty()) throw Error("cairn suite: missing --out DIR (the suite folder)");
  if (o.emit_slurm) check_slurm_options(o.slurm);
  const std::string suite_path = resolve_suite_path(o.suite);
  const stats::Suite suite = stats::parse_suite_file(suite_path);
  const std::vector<stats::SuiteRun> all_runs = stats::expand_suite(suite);
  for (const auto& run : all_runs) parse_scene_text(run.scene_text, suite_path + " (run " + run.name + ")");
  const std::vector<stats::SuiteRun> runs = select_runs(all_runs, o.only, suite_path);
  const std::string suite_name = suite.name.empty() ? suite_path : suite.name;

  if (o.dry_run) {
    out << "suite " << suite_name << ": " << runs.size() << " runs in " << o.out << "\n";
    print_dry_run(o, runs, out);
    return 0;
  }
  const std::string cairn = current_executable_path();
  if (o.emit_slurm) {
    if (!o.only.empty()) throw Error("cairn suite: --emit-slurm writes the whole suite; drop --only");
    const SlurmScripts s = write_slurm_scripts(suite, all_runs, suite_path, o.out, cairn, o.slurm);
    out << "suite " << suite_name << ": " << all_runs.size() << " runs (" << s.run_list_path << ")\n"
        << "slurm: job array " << s.array_script_path << " (one task per run; run folders are made by the tasks)\n"
        << "slurm: report job " << s.report_script_path << " (once every run is finished)\n"
        << "slurm: submit both with: bash " << s.submit_script_path << "\n"
        << "slurm: watch with: cairn suite " << o.out << " --status\n";
    return 0;
  }

  lay_out_suite_folder(suite, all_runs, runs, o.out);
  out << "suite " << suite_name << ": ";
  const LocalRunOutcome outcome = run_suite_locally(runs, o.out, {cairn, o.jobs, o.run_log}, out);
  if (outcome.stop_signal != 0) return 128 + outcome.stop_signal;

  if (!o.no_report && outcome.failures.size() < runs.size()) {
    ForwardStopSignals stop;  // stopping now stops the report too, and waits for it
    const auto r = run_process({cairn, "report", o.out}, "", {});
    if (stop.received() != 0) return 128 + stop.received();
    if (!(r.started && r.exit_code == 0))
      throw Error("cairn report " + o.out + " failed (" + (r.started ? "exit " + std::to_string(r.exit_code) : r.error) +
                  ")");
  }
  if (!outcome.failures.empty()) {
    std::string list;
    for (const auto& f : outcome.failures) list += (list.empty() ? "" : ", ") + f;
    throw Error(std::to_string(outcome.failures.size()) + " of " + std::to_string(runs.size()) + " runs failed: " +
                list + "; see the logs named above. Finished runs are kept: run the same command again to resume");
  }
  return 0;
}

}  // namespace cairn::suite
