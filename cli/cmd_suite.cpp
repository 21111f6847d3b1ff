// `cairn suite SUITE --out DIR`: lays out the suite folder, runs every scene in
// parallel as `cairn run` / `cairn analyze` subprocesses (resumable), then writes
// the report with `cairn report`. `--emit-slurm` writes a Slurm job array instead.
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "cli/commands.hpp"
#include "core/error.hpp"
#include "core/scene.hpp"
#include "stats/process.hpp"
#include "stats/suite.hpp"
#include "stats/suite_runner.hpp"

namespace cairn::cli {

namespace {

namespace fs = std::filesystem;

struct SuiteCommandOptions {
  std::string suite = "demo";       // a file, or the name of a suite shipped in data/suites/
  std::string out;
  int jobs = 0;                     // 0: one per hardware thread
  bool emit_slurm = false;
  int cpus_per_task = 1;
  bool no_report = false;
};

std::string resolve_suite_path(const std::string& s) {
  if (fs::exists(s)) return s;
  const std::string shipped = stats::find_cairn_resource("data/suites/" + s + (s.ends_with(".toml") ? "" : ".toml"));
  if (!shipped.empty()) return shipped;
  throw Error(s + ": no such suite file (and no data/suites/" + s + ".toml shipped with this build)");
}

std::string seconds(double s) {
  char b[32];
  std::snprintf(b, sizeof b, "%.1f s", s);
  return b;
}

void run_suite(const SuiteCommandOptions& o) {
  const std::string suite_path = resolve_suite_path(o.suite);
  const stats::Suite suite = stats::parse_suite_file(suite_path);
  const std::vector<stats::SuiteRun> runs = stats::expand_suite(suite);
  for (const auto& run : runs) parse_scene_text(run.scene_text, suite_path + " (run " + run.name + ")");
  stats::lay_out_suite_folder(suite, runs, o.out);
  const std::string cairn = stats::current_executable_path();

  if (o.emit_slurm) {
    const auto s = stats::write_slurm_scripts(runs, o.out, cairn, o.cpus_per_task);
    std::cout << "suite " << suite.name << ": " << runs.size() << " runs laid out in " << o.out << "\n"
              << "slurm: job array " << s.array_script_path << " (one task per run)\n"
              << "slurm: report job " << s.report_script_path << "\n"
              << "slurm: submit both with: bash " << s.submit_script_path << "\n";
    return;
  }

  const unsigned hardware = std::max(1u, std::thread::hardware_concurrency());
  const int jobs = std::max(1, std::min<int>(o.jobs > 0 ? o.jobs : static_cast<int>(hardware), static_cast<int>(runs.size())));
  // Each run gets an equal share of the cores unless the user fixed OMP_NUM_THREADS;
  // results do not depend on it (DESIGN.md: reproducible).
  std::vector<std::string> env;
  if (!std::getenv("OMP_NUM_THREADS"))
    env.push_back("OMP_NUM_THREADS=" + std::to_string(std::max(1u, hardware / static_cast<unsigned>(jobs))));

  std::vector<stats::RunStage> stages;
  std::size_t n_done = 0, n_started = 0;
  for (const auto& run : runs) {
    stages.push_back(stats::run_stage((fs::path(o.out) / "runs" / run.name).string()));
    n_done += stages.back() == stats::RunStage::analysed;
    n_started += stages.back() == stats::RunStage::started;
  }
  std::cout << "suite " << (suite.name.empty() ? suite_path : suite.name) << ": " << runs.size() << " runs in "
            << o.out << " (" << n_done << " already analysed, " << n_started << " to resume), " << jobs
            << " at a time\n"
            << std::flush;

  std::mutex print_mutex;
  std::atomic<std::size_t> next{0};
  std::atomic<std::size_t> finished{0};
  std::vector<std::string> failures;
  const auto suite_start = std::chrono::steady_clock::now();
  auto say = [&](const std::string& line) {
    std::lock_guard<std::mutex> lock(print_mutex);
    std::cout << line << "\n" << std::flush;
  };
  auto worker = [&] {
    for (std::size_t i = next++; i < runs.size(); i = next++) {
      const auto& run = runs[i];
      const fs::path dir = fs::path(o.out) / "runs" / run.name;
      const std::string log = (dir / "run.log").string();
      const std::string tag = "[" + std::to_string(i + 1) + "/" + std::to_string(runs.size()) + "] " + run.name;
      if (stages[i] == stats::RunStage::analysed) {
        say(tag + ": already analysed, skipped (" + std::to_string(++finished) + "/" + std::to_string(runs.size()) + " done)");
        continue;
      }
      const auto start = std::chrono::steady_clock::now();
      std::vector<std::string> run_argv =
          stages[i] == stats::RunStage::started
              ? std::vector<std::string>{cairn, "run", "--resume", dir.string()}
              : std::vector<std::string>{cairn, "run", (dir / "scene.toml").string(), "--out", dir.string()};
      say(tag + (stages[i] == stats::RunStage::started ? ": resuming" : ": running"));
      auto r = stats::run_process(run_argv, log, env);
      if (r.started && r.exit_code == 0) {
        r = stats::run_process({cairn, "analyze", dir.string(), "--out", (dir / "catalogue").string()}, log, env);
        if (!(r.started && r.exit_code == 0)) {
          std::lock_guard<std::mutex> lock(print_mutex);
          failures.push_back(run.name + " (analyze)");
        }
      } else {
        std::lock_guard<std::mutex> lock(print_mutex);
        failures.push_back(run.name + " (run)");
      }
      const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      const std::size_t k = ++finished;
      if (r.started && r.exit_code == 0)
        say(tag + ": done in " + seconds(wall) + " (" + std::to_string(k) + "/" + std::to_string(runs.size()) + " done)");
      else
        say(tag + ": FAILED (" + (r.started ? "exit " + std::to_string(r.exit_code) : r.error) + "), see " + log);
    }
  };
  std::vector<std::thread> pool;
  for (int j = 0; j < jobs; ++j) pool.emplace_back(worker);
  for (auto& t : pool) t.join();
  const double total = std::chrono::duration<double>(std::chrono::steady_clock::now() - suite_start).count();
  std::cout << "suite: " << runs.size() - failures.size() << " of " << runs.size() << " runs analysed in "
            << seconds(total) << "\n"
            << std::flush;

  if (!o.no_report && failures.size() < runs.size()) {
    const auto r = stats::run_process({cairn, "report", o.out}, "", {});
    if (!(r.started && r.exit_code == 0))
      throw Error("cairn report " + o.out + " failed (" + (r.started ? "exit " + std::to_string(r.exit_code) : r.error) + ")");
  }
  if (!failures.empty()) {
    std::sort(failures.begin(), failures.end());
    std::string list;
    for (const auto& f : failures) list += (list.empty() ? "" : ", ") + f;
    throw Error(std::to_string(failures.size()) + " of " + std::to_string(runs.size()) + " runs failed: " + list +
                "; see each run.log. Finished runs are kept: run the same command again to resume");
  }
}

}  // namespace

void add_suite_command(CLI::App& app) {
  auto o = std::make_shared<SuiteCommandOptions>();
  auto* sub = app.add_subcommand(
      "suite",
      "Run a suite of collapse runs (a base scene x a parameter grid x runs per point), analyse\n"
      "each run and write the report. Resumable: analysed runs are skipped, interrupted ones resumed.");
  sub->add_option("SUITE", o->suite, "suite file, or demo / quick / paper (data/suites/)")->capture_default_str();
  sub->add_option("--out", o->out, "suite folder to write (runs/NAME/..., report/)")->required();
  sub->add_option("--jobs,-j", o->jobs, "runs at a time (default: one per hardware thread)")->check(CLI::NonNegativeNumber);
  sub->add_flag("--emit-slurm", o->emit_slurm, "write a Slurm job array (one task per run) and a report job instead of running");
  sub->add_option("--cpus-per-task", o->cpus_per_task, "Slurm cpus per array task")->capture_default_str()->check(CLI::PositiveNumber);
  sub->add_flag("--no-report", o->no_report, "run and analyse only");
  sub->callback([o] { run_suite(*o); });
}

}  // namespace cairn::cli
