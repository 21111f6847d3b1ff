#include "suite/scheduler.hpp"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <mutex>
#include <ostream>
#include <thread>

#include "core/astro.hpp"
#include "core/scene.hpp"
#include "integrator/contacts.hpp"
#include "integrator/simulation.hpp"
#include "suite/process.hpp"
#include "suite/suite_runner.hpp"

namespace cairn::suite {

namespace fs = std::filesystem;

namespace {

std::string seconds(double s) {
  char b[32];
  std::snprintf(b, sizeof b, "%.1f s", s);
  return b;
}

std::string exit_text(const ProcessResult& r) {
  return r.started ? "exited " + std::to_string(r.exit_code) : r.error;
}

// Relative cost of one run (start_order): N log2 N per step times the number of steps.
double estimated_cost(const stats::SuiteRun& run) {
  try {
    const Scene scene = parse_scene_text(run.scene_text, run.name);
    if (!scene.cloud || scene.cloud->n_particles < 2) return 0.0;
    const CloudParams& c = *scene.cloud;
    double dt_s = scene.run.dt_s.value_or(0.0);
    if (scene.contacts) {
      const double m_kg = c.mass_kg / static_cast<double>(c.n_particles);
      const double r_m = sphere_radius_m(m_kg, c.particle_density_kg_m3);
      Particles pair;
      pair.push_back(1, m_kg, r_m, Vec3(0, 0, 0), Vec3::Zero(), Vec3::Zero());
      pair.push_back(2, m_kg, r_m, Vec3(4 * r_m, 0, 0), Vec3::Zero(), Vec3::Zero());
      dt_s = choose_timestep_s(*scene.contacts, make_contact_model(*scene.contacts, pair), scene.run.dt_s);
    }
    if (!(dt_s > 0.0)) return 0.0;
    const double n = static_cast<double>(c.n_particles);
    return n * std::log2(n) * static_cast<double>(end_step_for(scene.run.t_end_s, dt_s));
  } catch (const std::exception&) {
    return 0.0;  // `cairn run` reports a bad scene itself, naming the key
  }
}

// Shared by the workers of one run_suite_locally call.
struct Pool {
  const std::vector<stats::SuiteRun>& runs;
  const std::string& suite_directory;
  const LocalRunOptions& options;
  std::ostream& out;
  const ForwardStopSignals& stop;
  std::vector<std::string> env;
  std::vector<RunStage> stages;
  std::vector<std::size_t> order;  // start_order(runs)
  std::mutex mutex;
  std::atomic<std::size_t> next{0};
  std::atomic<std::size_t> n_done{0};
  std::vector<std::string> failures;

  void say(const std::string& line) {
    std::lock_guard<std::mutex> lock(mutex);
    out << line << "\n" << std::flush;
  }
  std::string progress() const { return std::to_string(n_done.load()) + "/" + std::to_string(runs.size()) + " done"; }

  // One run: run (or resume), then analyze.
  void run_one(std::size_t i) {
    const auto& run = runs[i];
    const fs::path dir = run_directory(suite_directory, run.name);
    const std::string log = options.run_log.empty() ? (dir / "run.log").string() : options.run_log;
    const std::string tag = "[" + std::to_string(i + 1) + "/" + std::to_string(runs.size()) + "] " + run.name;
    if (stages[i] == RunStage::analysed) {
      ++n_done;
      say(tag + ": already analysed, skipped (" + progress() + ")");
      return;
    }
    clear_run_failure(dir.string());
    const auto start = std::chrono::steady_clock::now();
    const bool resume = stages[i] == RunStage::started;
    const std::vector<std::string> run_argv =
        resume ? std::vector<std::string>{options.cairn_binary, "run", "--resume", dir.string()}
               : std::vector<std::string>{options.cairn_binary, "run", (dir / "scene.toml").string(), "--out", dir.string()};
    say(tag + (resume ? ": resuming" : ": running"));
    std::string failed_step = "run";
    ProcessResult r = run_process(run_argv, log, env);
    if (r.started && r.exit_code == 0 && stop.received() == 0) {
      failed_step = "analyze";
      r = run_process({options.cairn_binary, "analyze", dir.string(), "--out", (dir / "catalogue").string()}, log, env);
    }
    const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    if (r.started && r.exit_code == 0 && stop.received() == 0) {
      ++n_done;
      say(tag + ": done in " + seconds(wall) + " (" + progress() + ")");
    } else if (stop.received() != 0) {
      say(tag + ": stopped by signal " + std::to_string(stop.received()) + " (cairn " + failed_step + " " +
          exit_text(r) + "); run the same command again to resume");
    } else {
      record_run_failure(dir.string(), "cairn " + failed_step + " " + exit_text(r), log);
      {
        std::lock_guard<std::mutex> lock(mutex);
        failures.push_back(run.name + " (" + failed_step + ")");
      }
      say(tag + ": FAILED (cairn " + failed_step + " " + exit_text(r) + "), see " + log);
    }
  }

  void work() {
    for (std::size_t k = next++; k < runs.size() && stop.received() == 0; k = next++) run_one(order[k]);
  }
};

}  // namespace

std::vector<std::size_t> start_order(const std::vector<stats::SuiteRun>& runs) {
  std::vector<double> cost;
  cost.reserve(runs.size());
  for (const auto& run : runs) cost.push_back(estimated_cost(run));
  std::vector<std::size_t> order(runs.size());
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return cost[a] > cost[b]; });
  return order;
}

LocalRunOutcome run_suite_locally(const std::vector<stats::SuiteRun>& runs, const std::string& suite_directory,
                                  const LocalRunOptions& options, std::ostream& out) {
  const unsigned hardware = std::max(1u, std::thread::hardware_concurrency());
  const int jobs = std::max(1, std::min<int>(options.jobs > 0 ? options.jobs : static_cast<int>(hardware),
                                             static_cast<int>(runs.size())));
  ForwardStopSignals stop;  // before the workers start: they inherit the blocked signals
  Pool pool{runs, suite_directory, options, out, stop, {}, {}, start_order(runs), {}, {}, {}, {}};
  // Each run gets an equal share of the cores unless the user fixed OMP_NUM_THREADS;
  // results do not depend on it (reproducible by construction).
  if (!std::getenv("OMP_NUM_THREADS"))
    pool.env.push_back("OMP_NUM_THREADS=" + std::to_string(std::max(1u, hardware / static_cast<unsigned>(jobs))));
  std::size_t n_analysed = 0, n_started = 0;
  for (const auto& run : runs) {
    pool.stages.push_back(run_stage(run_directory(suite_directory, run.name)));
    n_analysed += pool.stages.back() == RunStage::analysed;
    n_started += pool.stages.back() == RunStage::started;
  }
  out << runs.size() << " runs in " << suite_directory << " (" << n_analysed << " already analysed, " << n_started
      << " to resume), " << jobs << " at a time\n"
      << std::flush;

  const auto suite_start = std::chrono::steady_clock::now();
  std::vector<std::thread> workers;
  for (int j = 0; j < jobs; ++j) workers.emplace_back([&pool] { pool.work(); });
  for (auto& t : workers) t.join();
  const double total = std::chrono::duration<double>(std::chrono::steady_clock::now() - suite_start).count();

  LocalRunOutcome outcome;
  outcome.n_runs = runs.size();
  outcome.n_finished = pool.n_done.load();
  outcome.failures = pool.failures;
  std::sort(outcome.failures.begin(), outcome.failures.end());
  outcome.stop_signal = stop.received();
  out << "suite: " << outcome.n_finished << " of " << runs.size() << " runs analysed in " << seconds(total)
      << (outcome.stop_signal ? " (stopped by a signal)" : "") << "\n"
      << std::flush;
  return outcome;
}

}  // namespace cairn::suite
