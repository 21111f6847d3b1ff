#include "integrator/simulation.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <limits>
#include <regex>
#include <sstream>

#include <unistd.h>

#ifdef _OPENMP
#include <omp.h>
#endif

#include "core/atomic_file.hpp"
#include "core/error.hpp"
#include "core/file_checks.hpp"
#include "core/folder_lock.hpp"
#include "core/formats.hpp"
#include "core/snapshot.hpp"
#include "core/text.hpp"
#include "core/units.hpp"
#include "core/version.hpp"
#include "integrator/contact_guards.hpp"
#include "integrator/contacts.hpp"
#include "integrator/initial_conditions.hpp"

namespace cairn {

namespace fs = std::filesystem;

namespace {

using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

constexpr const char* kDiagnosticsFile = "diagnostics.csv";
constexpr const char* kSceneFile = "scene.toml";
constexpr const char* kProvenanceFile = "provenance.txt";
// Overlap warnings: at most one line per this many steps (the count in between is reported).
constexpr std::uint64_t kOverlapWarningEverySteps = 1000;
// diagnostics.csv is rewritten (atomically) at every snapshot and at most this often otherwise.
constexpr double kDiagnosticsFlushInterval_s = 10.0;
// The progress line is redrawn at most this often.
constexpr double kProgressLineInterval_s = 0.5;

std::string join_path(const std::string& dir, const std::string& name) {
  return (fs::path(dir) / name).string();
}

std::string format_duration(double seconds) {
  if (!std::isfinite(seconds) || seconds < 0.0) return "--:--:--";
  const auto s = static_cast<long long>(seconds + 0.5);
  char buf[64];
  std::snprintf(buf, sizeof buf, "%02lld:%02lld:%02lld", s / 3600, (s / 60) % 60, s % 60);
  return buf;
}

// Everything a run needs to start or continue stepping.
struct RunState {
  Scene scene;
  Particles particles;
  std::optional<CloudInfo> cloud;
  std::uint64_t step = 0;
  std::optional<IntegratorState> integrator;   // a_n from a snapshot (exact restart)
  std::optional<ContactHistory> contacts;
  std::string csv_text;                        // diagnostics.csv so far (header included)
  std::optional<Diagnostics> first_row;        // reference for conservation errors
  double wall_offset_s = 0.0;                  // wall_s of the run before this invocation
  bool have_row_at_start = false;
};

std::optional<double> hill_frequency(const Scene& scene, const std::optional<CloudInfo>& cloud) {
  if (!scene.tides || !scene.tides->enabled) return std::nullopt;
  double a_sun_m = 0.0;
  if (cloud && cloud->a_sun_m > 0.0) a_sun_m = cloud->a_sun_m;
  else if (scene.cloud) a_sun_m = scene.cloud->a_sun_au * units::AU_m;
  if (!(a_sun_m > 0.0))
    throw SceneError(scene.origin +
                     ": [tides] enabled = true needs the heliocentric distance: give [cloud] "
                     "a_sun_au or start from a snapshot whose /cloud has a_sun_m");
  return orbital_frequency_rad_s(units::G_SI, a_sun_m);
}

// Largest number of targets --check-forces sums exactly (every k-th particle beyond it),
// so the O(N^2) oracle stays at O(N * this) for the paper's N.
constexpr std::size_t kCheckForcesMaxTargets = 4096;

void check_forces(const Particles& p, const GravityOptions& gravity_options, std::ostream& log,
                  RunResult& result) {
  const std::size_t n = p.size();
  if (n == 0) return;
  std::vector<Vec3> tree(n);
  Gravity gravity(gravity_options);
  gravity.compute(p.position_m, p.mass_kg, p.radius_m, tree);
  const std::size_t stride = (n + kCheckForcesMaxTargets - 1) / kCheckForcesMaxTargets;
  std::vector<std::size_t> targets;
  for (std::size_t i = 0; i < n; i += stride) targets.push_back(i);
  std::vector<Vec3> direct(targets.size());
  gravity_direct_targets(p.position_m, p.mass_kg, p.radius_m, gravity_options.G, targets, direct);
  std::vector<double> err(targets.size());
  for (std::size_t k = 0; k < targets.size(); ++k) {
    const Vec3 diff = tree[targets[k]] - direct[k];
    const double scale = direct[k].norm();
    err[k] = scale > 0.0 ? diff.norm() / scale : diff.norm();
  }
  std::sort(err.begin(), err.end());
  const std::size_t m = err.size();
  const auto quantile = [&](double q) {
    return err[std::min(m - 1, static_cast<std::size_t>(std::floor(q * static_cast<double>(m - 1) + 0.5)))];
  };
  result.check_forces_median = quantile(0.5);
  result.check_forces_p99 = quantile(0.99);
  log << "check-forces: " << (gravity_options.direct ? "direct" : gravity_options.fmm ? "fmm" : "tree") << " (theta = "
      << gravity_options.theta << ") vs direct sum at " << m << " of " << n
      << " particles: median |da|/|a| = " << *result.check_forces_median
      << ", 99th percentile = " << *result.check_forces_p99 << "\n";
}

Snapshot make_snapshot(const RunState& state, const Particles& p, std::uint64_t step, double time_s,
                       const Stepper& stepper, const std::string& command_line) {
  Snapshot snap;
  snap.time_s = time_s;
  snap.step = step;
  snap.G = units::G_SI;
  snap.particles = p;
  if (stepper.contacts()) snap.contacts = stepper.contacts()->history();
  snap.integrator = stepper.integrator_state();
  snap.cloud = state.cloud;
  if (stepper.options().hill_frequency_rad_s)
    snap.frame = FrameInfo{*stepper.options().hill_frequency_rad_s};
  snap.scene = SceneRecord{state.scene.source_text, state.scene.run.seed, version_line(), command_line};
  return snap;
}

// The step size: from the collision time with [contacts], else [run] dt_s. Shared by a
// fresh run, a resume and the "already finished?" test of a resume.
double run_timestep_s(const Scene& scene, const Particles& p, std::optional<ContactModel>* model_out) {
  if (scene.contacts) {
    ContactModel model = make_contact_model(*scene.contacts, p);
    const double dt = choose_timestep_s(*scene.contacts, model, scene.run.dt_s);
    if (model_out) *model_out = std::move(model);
    return dt;
  }
  if (!scene.run.dt_s)
    throw SceneError(scene.origin +
                     ": [run] dt_s = \"auto\" needs a [contacts] section (the step comes from the "
                     "collision time); give dt_s in seconds");
  return *scene.run.dt_s;
}

// What the loop needs to know before its first step: the stepper's physics switches and
// the step counts derived from the scene.
struct RunPlan {
  StepperOptions stepper_options;
  double dt_s = 0.0;
  double t_end_s = 0.0;
  double last_dt_s = 0.0;           // the last step, shortened to land on t_end_s
  std::uint64_t end_step = 0;
  std::uint64_t output_every = 0;   // snapshot interval (steps)
  std::uint64_t diag_every = 1;     // diagnostics interval (steps)
  // A diagnostics row is due at step s (every snapshot step has one).
  bool is_diag_step(std::uint64_t s) const {
    return s % diag_every == 0 || s % output_every == 0 || s == end_step;
  }
  // Every output_every steps and at the end, but a regular snapshot less than half an
  // interval before the end is left out: the final one stands for it (one last snapshot).
  bool is_snapshot_step(std::uint64_t s) const {
    if (s == end_step) return true;
    return s % output_every == 0 && (end_step - s) * 2 >= output_every;
  }
  double time_of(std::uint64_t s) const { return time_at_step(s, t_end_s, dt_s); }
};

RunPlan plan_run(const RunState& state) {
  const Scene& scene = state.scene;
  RunPlan plan;
  std::optional<ContactModel> model;
  plan.dt_s = run_timestep_s(scene, state.particles, &model);
  plan.stepper_options.dt_s = plan.dt_s;
  plan.stepper_options.main_dt_s = plan.dt_s;
  plan.stepper_options.contacts = std::move(model);
  if (scene.gravity) {
    GravityOptions g;
    g.G = units::G_SI;
    g.theta = scene.gravity->theta;
    g.fmm = scene.gravity->use_fmm;
    g.direct = scene.gravity->use_direct;
    g.every_steps = static_cast<int>(scene.gravity->every_steps);
    g.multirate = scene.gravity->multirate;
    g.near_reach = scene.gravity->near_reach;
    g.near_taper = scene.gravity->near_taper;
    plan.stepper_options.gravity = g;
  }
  plan.stepper_options.hill_frequency_rad_s = hill_frequency(scene, state.cloud);
  plan.end_step = end_step_for(scene.run.t_end_s, plan.dt_s);
  plan.stepper_options.end_step = plan.end_step;  // multi-rate: the last outer step closes there
  plan.t_end_s = scene.run.t_end_s;
  // Last step h' = t_end - (end_step - 1) h, in (0, h]; h itself when they agree to round-off.
  plan.last_dt_s = plan.t_end_s - static_cast<double>(plan.end_step - 1) * plan.dt_s;
  if (!(plan.last_dt_s > 0.0) || std::abs(plan.last_dt_s - plan.dt_s) <= 1e-9 * plan.dt_s) plan.last_dt_s = plan.dt_s;
  plan.output_every = output_every_steps_for(scene.run.output_every_s, plan.dt_s);
  plan.diag_every = scene.run.diagnostics_every_steps;  // >= 1: scene_range::diagnostics_every_steps
  CAIRN_ASSERT(plan.diag_every >= 1 && plan.dt_s > 0.0);
  return plan;
}

void announce_run(const RunState& state, const RunPlan& plan, std::ostream& log) {
  const StepperOptions& so = plan.stepper_options;
  std::ostringstream msg;
  msg << std::setprecision(6) << "dt = " << plan.dt_s << " s";
  if (so.contacts) {
    const double tau = so.contacts->collision_time_s;
    msg << "; collision time of the lightest pair tau = " << tau << " s, tau/dt = " << tau / plan.dt_s;
  }
  msg << "; " << state.particles.size() << " particles; steps " << state.step << " -> " << plan.end_step
      << " (t_end = " << state.scene.run.t_end_s << " s)";
  if (so.hill_frequency_rad_s) msg << "; Hill frame, Omega = " << *so.hill_frequency_rad_s << " rad/s";
  if (!state.scene.gravity) msg << "; no self-gravity";
  log << msg.str() << "\n";
  if (so.contacts && so.contacts->scheme == ContactScheme::trapezoid) {
    const double steps = so.contacts->collision_time_s / plan.dt_s;
    const double needed = steps_for_peak_overlap_within_one_percent(so.contacts->eps_n);
    std::ostringstream w;
    w << "warning: [contacts] eps_n = " << so.contacts->eps_n << " at tau/dt = " << std::setprecision(3) << steps;
    if (steps < needed)
      log << w.str() << ": the peak overlap of a collision can exceed the oscillator's by more than 1 % "
             "(integrator/SSDEM.md sec. 5.4); tau/dt >= " << needed << " keeps it within 1 %\n";
  }
}

// The built-in progress reporter: a self-overwriting line or rate-limited log lines.
class ProgressPrinter {
 public:
  ProgressPrinter(const RunOptions& options, std::ostream& log) : log_(log), interval_s_(options.log_interval_s) {
    mode_ = options.progress;
    if (mode_ == ProgressMode::automatic)
      mode_ = isatty(fileno(stderr)) ? ProgressMode::line : ProgressMode::plain;
  }
  void operator()(const RunProgress& at) {
    if (mode_ == ProgressMode::quiet) return;
    line_open_ = mode_ == ProgressMode::line;
    const bool force_line = at.snapshot_written && mode_ == ProgressMode::plain;
    const double interval = mode_ == ProgressMode::line ? kProgressLineInterval_s : interval_s_;
    if (!force_line && seconds_since(last_report_) < interval) return;
    last_report_ = Clock::now();
    const double done = static_cast<double>(at.step - at.first_step);
    const double todo = static_cast<double>(at.end_step - at.step);
    const double eta = done > 0.0 ? at.elapsed_s / done * todo : NAN;
    const double pct = 100.0 * static_cast<double>(at.step) / static_cast<double>(at.end_step);
    std::ostringstream line;
    line << std::setprecision(4) << "step " << at.step << "/" << at.end_step << "  t = " << at.time_s
         << " s  (" << std::fixed << std::setprecision(1) << pct << " %)  ETA " << format_duration(eta);
    if (mode_ == ProgressMode::line) log_ << "\r" << line.str() << "   " << std::flush;
    else log_ << line.str() << "\n";
  }
  // Ends an open progress line so that a message starts on its own line.
  void break_line() {
    if (line_open_) log_ << "\n";
    line_open_ = false;
  }

 private:
  std::ostream& log_;
  double interval_s_;
  ProgressMode mode_;
  Clock::time_point last_report_ = Clock::now();
  bool line_open_ = false;
};

// The contact energy columns of a row (integrator/SSDEM.md sec. 8).
void fill_contact_energy(const Stepper& stepper, Diagnostics& d) {
  const DissipatedEnergy e = stepper.dissipated();
  d.contact_elastic_J = stepper.last_contact_stats().elastic_J;
  d.dissipated_normal_J = e.normal_J;
  d.dissipated_tangential_J = e.tangential_J;
  d.dissipated_rolling_J = e.rolling_J;
  d.dissipated_twisting_J = e.twisting_J;
  d.dissipated_J = e.total_J();
  d.running_max_overlap_fraction =
      std::max(stepper.take_running_max_overlap_fraction(), d.max_overlap_fraction);
}

// The dissipated energy so far, from the last row of a resumed run's diagnostics.csv.
DissipatedEnergy dissipated_from_csv(const std::string& csv_text) {
  DissipatedEnergy e;
  std::size_t end = csv_text.find_last_not_of('\n');
  if (end == std::string::npos) return e;
  const std::size_t begin = csv_text.rfind('\n', end);
  const std::string line = csv_text.substr(begin == std::string::npos ? 0 : begin + 1,
                                           end + 1 - (begin == std::string::npos ? 0 : begin + 1));
  if (line.rfind("time_s", 0) == 0) return e;  // the header only
  const Diagnostics d = parse_diagnostics_csv_row(line);
  e.normal_J = d.dissipated_normal_J;
  e.tangential_J = d.dissipated_tangential_J;
  e.rolling_J = d.dissipated_rolling_J;
  e.twisting_J = d.dissipated_twisting_J;
  return e;
}

// The run's output: diagnostics rows (kept in state.csv_text, flushed atomically) and
// snapshots, with the I/O time they take.
class Recorder {
 public:
  Recorder(RunState& state, const std::string& out_dir, Clock::time_point t_start, RunResult& result)
      : state_(state), out_dir_(out_dir), t_start_(t_start), result_(result) {
    if (state_.csv_text.empty()) state_.csv_text = diagnostics_csv_header() + "\n";
  }
  void add_row(std::uint64_t step, double time_s, const Stepper& stepper, std::span<const double> potential) {
    Diagnostics d = compute_diagnostics(state_.particles, potential, stepper.options().hill_frequency_rad_s);
    d.time_s = time_s;
    d.step = step;
    d.wall_s = state_.wall_offset_s + seconds_since(t_start_);
    if (stepper.contacts()) {
      d.n_contacts = stepper.last_contact_stats().n_contacts;
      d.max_overlap_fraction = stepper.last_contact_stats().max_overlap_fraction;
      fill_contact_energy(stepper, d);
    }
    state_.csv_text += diagnostics_csv_row(d) + "\n";
    if (!state_.first_row) state_.first_row = d;
    last_row_ = d;
  }
  void flush_csv() {
    const auto t0 = Clock::now();
    write_text_file_atomically(join_path(out_dir_, kDiagnosticsFile), state_.csv_text);
    last_flush_ = Clock::now();
    io_s_ += seconds_since(t0);
  }
  bool csv_is_stale() const { return seconds_since(last_flush_) > kDiagnosticsFlushInterval_s; }
  void write_snap(std::uint64_t step, double time_s, const Stepper& stepper, const std::string& command_line) {
    const auto t0 = Clock::now();
    const std::string path = join_path(out_dir_, snapshot_file_name(step));
    write_snapshot(path, make_snapshot(state_, state_.particles, step, time_s, stepper, command_line));
    io_s_ += seconds_since(t0);
    result_.final_snapshot = path;
    ++result_.n_snapshots_written;
  }
  const std::optional<Diagnostics>& last_row() const { return last_row_; }
  double io_s() const { return io_s_; }

 private:
  RunState& state_;
  const std::string& out_dir_;
  Clock::time_point t_start_;
  RunResult& result_;
  double io_s_ = 0.0;
  Clock::time_point last_flush_ = Clock::now();
  std::optional<Diagnostics> last_row_;
};

// The potential now, for a row at a step whose force evaluation did not compute it.
std::vector<double> potential_now(const Particles& p, const StepperOptions& so) {
  std::vector<double> phi;
  if (so.gravity) {
    std::vector<Vec3> acc(p.size());
    phi.resize(p.size());
    Gravity extra(*so.gravity);
    extra.compute(p.position_m, p.mass_kg, p.radius_m, acc, phi);
  }
  return phi;
}

// Overlap warnings, at most one line per kOverlapWarningEverySteps.
class OverlapWarner {
 public:
  explicit OverlapWarner(const StepperOptions& so)
      : warn_fraction_(so.contacts ? so.contacts->overlap_warn_fraction : 0.0) {}
  void check(const Stepper& stepper, std::uint64_t step, ProgressPrinter& printer, std::ostream& log) {
    if (!stepper.contacts()) return;
    const ContactStepStats& cs = stepper.last_contact_stats();
    if (!(cs.max_overlap_fraction > warn_fraction_)) return;
    if (warned_ && step - last_warning_ < kOverlapWarningEverySteps) {
      ++suppressed_;
      return;
    }
    printer.break_line();
    log << "warning: step " << step << ": overlap " << cs.max_overlap_fraction
        << " of the smaller radius between particles " << cs.max_overlap_id_a << " and "
        << cs.max_overlap_id_b << " (overlap_warn_fraction = " << warn_fraction_ << ")";
    if (suppressed_ > 0) log << "; " << suppressed_ << " more steps since the last warning";
    log << "\n";
    warned_ = true;
    last_warning_ = step;
    suppressed_ = 0;
  }

 private:
  double warn_fraction_;
  bool warned_ = false;
  std::uint64_t last_warning_ = 0;
  std::uint64_t suppressed_ = 0;
};

// The stepper with a_n at the start: from the snapshot (exact) or from the forces (with
// the potential for the first diagnostics row).
void start_stepper(RunState& state, Stepper& stepper) {
  if (state.contacts && stepper.contacts()) stepper.contacts()->set_history(*state.contacts);
  if (stepper.contacts() && state.first_row) stepper.set_dissipated(dissipated_from_csv(state.csv_text));
  if (state.integrator) {
    stepper.set_accelerations(*state.integrator, state.particles.size());
  } else {
    stepper.compute_initial_accelerations(state.particles, state.step, !state.have_row_at_start);
    // The springs as stored: the evaluation at the start added one step's increment
    // (the stored history is already the one the forces at this time used).
    if (state.contacts && stepper.contacts()) stepper.contacts()->set_history(*state.contacts);
  }
}

// Steps from state.step to plan.end_step (or until options.should_stop), recording as it
// goes; returns the step reached.
std::uint64_t step_loop(RunState& state, const RunPlan& plan, Stepper& stepper, Recorder& recorder,
                        const RunOptions& options, std::ostream& log, const std::string& out_dir,
                        Clock::time_point t_start, RunResult& result) {
  Particles& p = state.particles;
  ProgressPrinter printer(options, log);
  const std::function<void(const RunProgress&)> progress =
      options.on_progress ? options.on_progress : std::function<void(const RunProgress&)>(std::ref(printer));
  OverlapWarner overlaps(plan.stepper_options);
  ContactGuards guards(state.scene.contacts ? &*state.scene.contacts : nullptr, options.strict,
                       state.scene.gravity ? &*state.scene.gravity : nullptr);
  if (stepper.contacts()) guards.start(stepper.last_contact_stats(), plan.dt_s, log);
  const std::uint64_t first_step = state.step;
  std::uint64_t step = state.step;
  const std::string& cmd = options.command_line;
  // The shortened last step: a stepper with h' that starts from the accelerations and the
  // contact history of the main one, exactly as a resume from step end_step - 1 would.
  std::optional<Stepper> last;
  Stepper* active = &stepper;
  try {
    while (step < plan.end_step) {
      const std::uint64_t next = step + 1;
      const bool diag_next = plan.is_diag_step(next);
      if (next == plan.end_step && plan.last_dt_s != plan.dt_s) {
        StepperOptions so = plan.stepper_options;
        so.dt_s = plan.last_dt_s;
        last.emplace(so);
        if (stepper.contacts() && last->contacts()) last->contacts()->set_history(stepper.contacts()->history());
        last->set_accelerations(stepper.integrator_state(), p.size());
        if (stepper.contacts()) last->set_dissipated(stepper.dissipated());  // the tally goes on
        active = &*last;
      }
      active->advance(p, step, diag_next);
      step = next;
      overlaps.check(*active, step, printer, log);
      if (active->contacts()) guards.check_step(active->last_contact_stats(), step, log);
      const double t = plan.time_of(step);

      const bool snap_due = plan.is_snapshot_step(step);
      if (diag_next) recorder.add_row(step, t, *active, active->potential_J_kg());
      if (diag_next && state.first_row) guards.check_row(*state.first_row, *recorder.last_row(), log);
      if (snap_due) {
        recorder.flush_csv();  // the row of a snapshot step is on disk before the snapshot itself
        recorder.write_snap(step, t, *active, cmd);
      } else if (diag_next && recorder.csv_is_stale()) {
        recorder.flush_csv();
      }

      if (step < plan.end_step && options.should_stop && options.should_stop(step)) {
        printer.break_line();
        if (!snap_due) {
          if (!diag_next) recorder.add_row(step, t, *active, potential_now(p, plan.stepper_options));
          recorder.flush_csv();
          recorder.write_snap(step, t, *active, cmd);
        }
        result.interrupted = true;
        log << "interrupted at step " << step << " (t = " << t << " s): wrote " << result.final_snapshot
            << "; continue with: cairn run --resume " << out_dir << "\n";
        break;
      }
      progress(RunProgress{step, first_step, plan.end_step, t, seconds_since(t_start), snap_due});
    }
  } catch (const std::exception&) {
    // E.g. an overlap past overlap_stop_fraction: keep the diagnostics up to here (the
    // last snapshot stays the newest resumable state) and report.
    printer.break_line();
    recorder.flush_csv();
    throw;
  }
  printer.break_line();
  recorder.flush_csv();
  return step;
}

// The largest running_max_overlap_fraction in the rows of diagnostics.csv.
double max_running_overlap(const std::string& csv_text) {
  double v = 0.0;
  std::istringstream in(csv_text);
  std::string line;
  while (std::getline(in, line))
    if (!line.empty() && line.rfind("time_s", 0) != 0)
      v = std::max(v, parse_diagnostics_csv_row(line).running_max_overlap_fraction);
  return v;
}

// Wall times, conservation errors and the closing summary lines.
void summarize_run(const RunState& state, const RunPlan& plan, const Stepper& stepper,
                   const Recorder& recorder, Clock::time_point t_start, std::ostream& log,
                   RunResult& result) {
  if (const Gravity* g = stepper.gravity()) {
    result.gravity_counters = g->counters();
    result.times.tree_build_s = g->counters().build_s;
    result.times.gravity_s = g->counters().walk_s + stepper.times().near_gravity_s;
  }
  const PhaseTimes& pt = stepper.times();
  result.times.tides_s = pt.tides_s;
  result.times.contact_search_s = pt.contact_search_s;
  result.times.contact_forces_s = pt.contact_forces_s;
  result.times.kick_drift_s = pt.kick_drift_s;
  result.times.io_s = recorder.io_s();
  result.times.total_s = seconds_since(t_start);
  if (state.first_row && recorder.last_row())
    result.errors = conservation_errors(*state.first_row, *recorder.last_row());

  std::ostringstream s;
  s << std::setprecision(3);
  s << (result.interrupted ? "stopped" : "finished") << " at step " << result.final_step << " (t = "
    << plan.time_of(result.final_step) << " s); last snapshot " << result.final_snapshot << "\n";
  if (result.errors) {
    s << "conservation since step " << state.first_row->step << ": |dE|/|E0| = " << result.errors->energy
      << ", |dP|/sum(m|v|) = " << result.errors->momentum << ", |dL|/|L0| = "
      << result.errors->angular_momentum;
    s << " (|dP| = " << result.errors->momentum_abs_kg_m_s << " kg m/s, |dL| = "
      << result.errors->angular_momentum_abs_kg_m2_s << " kg m^2/s)";
    if (plan.stepper_options.contacts) {
      const Diagnostics& last = *recorder.last_row();
      s << "; contacts dissipated " << last.dissipated_J - state.first_row->dissipated_J
        << " J (normal " << last.dissipated_normal_J << ", tangential " << last.dissipated_tangential_J
        << ", rolling " << last.dissipated_rolling_J << ", twisting " << last.dissipated_twisting_J
        << "): |d(E + elastic + dissipated)|/max(|E0|, dissipated) = "
        << result.errors->energy_with_dissipation << "; max overlap over every step "
        << max_running_overlap(state.csv_text);
    }
    if (plan.stepper_options.hill_frequency_rad_s)
      s << " (Hill frame: E is the Jacobi integral; P and L are not conserved under tides)";
    s << "\n";
  }
  const RunTimes& t = result.times;
  s << "wall time " << t.total_s << " s: tree build " << t.tree_build_s << ", gravity " << t.gravity_s
    << ", contact search " << t.contact_search_s << ", contact forces " << t.contact_forces_s
    << ", tides " << t.tides_s << ", kick/drift " << t.kick_drift_s << ", I/O " << t.io_s << "\n";
  log << s.str();
}

// The loop shared by a fresh run and a resume: set-up, first row (and snapshot 0 of a
// fresh run), the steps, the summary.
RunResult run_loop(RunState& state, const std::string& out_dir, const RunOptions& options) {
  const auto t_start = Clock::now();
  std::ostream& log = options.log ? *options.log : std::cerr;
#ifdef _OPENMP
  if (options.threads > 0) omp_set_num_threads(options.threads);
#else
  if (options.threads > 1) log << "note: built without OpenMP; --threads ignored\n";
#endif
  const RunPlan plan = plan_run(state);
  RunResult result;
  result.dt_s = plan.dt_s;
  result.start_step = state.step;
  result.end_step = plan.end_step;

  Stepper stepper(plan.stepper_options);
  announce_run(state, plan, log);
  if (options.check_forces) {
    if (plan.stepper_options.gravity) check_forces(state.particles, *plan.stepper_options.gravity, log, result);
    else log << "check-forces: the scene has no [gravity]; nothing to compare\n";
  }
  start_stepper(state, stepper);

  Recorder recorder(state, out_dir, t_start, result);
  const double t0 = plan.time_of(state.step);
  if (!state.have_row_at_start) {
    if (state.integrator) recorder.add_row(state.step, t0, stepper, potential_now(state.particles, plan.stepper_options));
    else recorder.add_row(state.step, t0, stepper, stepper.potential_J_kg());
  }
  if (state.step == 0 && !state.integrator) {
    // The initial state is itself a snapshot: analysis and restarts can start from it.
    recorder.flush_csv();
    recorder.write_snap(0, t0, stepper, options.command_line);
  }
  result.final_step = step_loop(state, plan, stepper, recorder, options, log, out_dir, t_start, result);
  summarize_run(state, plan, stepper, recorder, t_start, log, result);
  return result;
}

// Removes the temporary files (".NAME.tmp.PID.K") a writer killed mid-write left in dir.
// Only called with the folder's lock held, so no live writer owns them.
void remove_stale_temporaries(const std::string& dir, std::ostream& log) {
  std::error_code ec;
  std::size_t removed = 0;
  for (const auto& entry : fs::directory_iterator(dir, ec)) {
    const std::string name = entry.path().filename().string();
    if (!is_atomic_temporary_name(name)) continue;
    std::error_code rm;
    if (fs::remove(entry.path(), rm)) ++removed;
  }
  if (removed > 0) log << "note: removed " << removed << " temporary file(s) a stopped writer left in " << dir << "\n";
}

// diagnostics.csv with more than a start of this run would have written (its header and
// rows of step 0, as a start that failed before snapshot 0 leaves): an earlier run's history.
bool holds_earlier_diagnostics(const std::string& path) {
  std::ifstream in(path);
  if (!in) return false;
  std::string line;
  if (!std::getline(in, line)) return false;
  if (line != diagnostics_csv_header()) return true;
  while (std::getline(in, line)) {
    if (line.empty()) continue;
    try {
      if (parse_diagnostics_csv_row(line).step != 0) return true;
    } catch (const Error&) {
      return true;
    }
  }
  return false;
}

// scene.toml with a text other than the scene about to run (`cairn suite` writes the
// run's own scene there first, and runs it from there).
bool holds_other_scene(const std::string& path, const std::string& text) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return false;
  std::ostringstream s;
  s << in.rdbuf();
  return s.str() != text;
}

// DIR/provenance.txt gains one line per invocation (rewritten atomically).
void record_provenance(const std::string& out_dir, std::uint64_t from_step, const RunOptions& options, bool fresh) {
  const std::string path = join_path(out_dir, kProvenanceFile);
  std::string text;
  if (!fresh) {
    std::ifstream in(path, std::ios::binary);
    std::ostringstream old;
    old << in.rdbuf();
    text = old.str();
  }
  if (text.empty())
    text = "# Provenance of this run folder (scene.toml, diagnostics.csv, snap_*.h5): one line per invocation,\n"
           "# UTC start | first step | cairn version and commit | command line\n";
  text += utc_now_text() + " | step " + std::to_string(from_step) + " | " + version_line() + " | " +
          (options.command_line.empty() ? std::string("(library call)") : options.command_line) + "\n";
  write_text_file_atomically(path, text);
}

// Peak memory of a run per particle: measured peak RSS 150 MB for N = 1e5 with tree gravity,
// contacts and tides (1.5 kB per particle: particles, stepper arrays, tree, contact lists,
// snapshot copy and its in-memory HDF5 image); 2 kB leaves a margin.
constexpr double kRunBytesPerParticle = 2048.0;

void check_memory(std::uint64_t n, const std::string& origin) {
  const auto available = available_memory_bytes();
  const double need = estimated_run_memory_bytes(static_cast<double>(n));
  if (available && need > *available) {
    std::ostringstream msg;
    msg << std::setprecision(3) << origin << ": [cloud] n_particles = " << n << " needs about " << need / 1e9
        << " GB, more than the " << *available / 1e9 << " GB this machine has available (MemAvailable, /proc/meminfo)";
    throw SceneError(msg.str());
  }
}

std::string resolve_initial_path(const Scene& scene) {
  const fs::path initial(*scene.initial);
  if (initial.is_absolute() || scene.origin.empty()) return initial.string();
  const fs::path beside = fs::path(scene.origin).parent_path() / initial;
  if (fs::exists(beside)) return beside.string();
  return initial.string();
}

}  // namespace

std::uint64_t end_step_for(double t_end_s, double dt_s) {
  // Relative slack so that t_end = k dt up to round-off gives exactly k steps.
  const double steps = t_end_s / dt_s;
  // 2^53: beyond it step * dt no longer resolves one step (and a uint64 count overflows
  // further on): refused rather than "finishing" at a wrong time.
  if (!(steps <= 9007199254740992.0))
    throw SceneError("[run] t_end_s = " + std::to_string(t_end_s) + " with dt_s = " +
                     std::to_string(dt_s) + " needs " + std::to_string(steps) +
                     " steps, more than 2^53 = 9.0e15 (the step count would overflow or the time "
                     "stop advancing); raise dt_s or lower t_end_s");
  const double n = std::ceil(steps * (1.0 - 1e-12));
  return std::max<std::uint64_t>(1, static_cast<std::uint64_t>(n));
}

double time_at_step(std::uint64_t step, double t_end_s, double dt_s) {
  if (step >= end_step_for(t_end_s, dt_s)) return t_end_s;
  return static_cast<double>(step) * dt_s;
}

double estimated_run_memory_bytes(double n_particles) { return n_particles * kRunBytesPerParticle; }

std::uint64_t output_every_steps_for(double output_every_s, double dt_s) {
  if (!(output_every_s > 0.0)) return std::numeric_limits<std::uint64_t>::max();
  const double n = std::floor(output_every_s / dt_s + 0.5);
  return std::max<std::uint64_t>(1, static_cast<std::uint64_t>(n));
}

std::vector<std::pair<std::uint64_t, std::string>> list_run_snapshots(const std::string& dir) {
  std::vector<std::pair<std::uint64_t, std::string>> out;
  if (!fs::is_directory(dir)) return out;
  const std::regex pattern(R"(snap_([0-9]{6,})\.h5)");
  for (const auto& entry : fs::directory_iterator(dir)) {
    if (!entry.is_regular_file()) continue;
    const std::string name = entry.path().filename().string();
    std::smatch m;
    if (std::regex_match(name, m, pattern)) out.emplace_back(std::stoull(m[1].str()), entry.path().string());
  }
  std::sort(out.begin(), out.end());
  return out;
}

RunResult run_simulation(const Scene& scene, const std::string& out_dir, const RunOptions& options) {
  std::ostream& log = options.log ? *options.log : std::cerr;
  if (!scene.initial && scene.cloud) check_memory(scene.cloud->n_particles, scene.origin);
  std::error_code ec;
  fs::create_directories(out_dir, ec);
  if (ec || !fs::is_directory(out_dir)) throw FileError(out_dir, "", "cannot create the run folder: " + ec.message());
  const FolderLock lock(out_dir, "cairn run");
  // Refuse to mix two runs in one folder, or to replace an earlier run's files.
  const auto existing = list_run_snapshots(out_dir);
  const bool old_csv = holds_earlier_diagnostics(join_path(out_dir, kDiagnosticsFile));
  const bool old_scene = holds_other_scene(join_path(out_dir, kSceneFile), scene.source_text);
  if (!existing.empty() || old_csv || old_scene) {
    if (!options.force) {
      if (!existing.empty())
        throw Error(out_dir + ": already holds " + std::to_string(existing.size()) +
                    " snapshot(s) of a run; continue it with `cairn run --resume " + out_dir +
                    "` or start over with --force");
      throw Error(out_dir + ": already holds " +
                  (old_csv ? std::string(kDiagnosticsFile) + " of an earlier run"
                           : std::string(kSceneFile) + " with another scene") +
                  " (no snapshots); start over with --force (it replaces them)");
    }
    for (const auto& [step, path] : existing) fs::remove(path);
    fs::remove(join_path(out_dir, kDiagnosticsFile), ec);
    if (!existing.empty()) log << "--force: removed " << existing.size() << " old snapshot(s) from " << out_dir << "\n";
  }
  remove_stale_temporaries(out_dir, log);

  RunState state;
  state.scene = scene;
  std::optional<ContactHistory> initial_history;  // the initial snapshot's /contacts
  if (scene.initial) {
    const std::string path = resolve_initial_path(scene);
    LoadedSnapshot loaded = load_snapshot_any(path);
    for (const std::string& note : loaded.notes) log << "note: " << path << ": " << note << "\n";
    state.particles = std::move(loaded.snapshot.particles);
    initial_history = std::move(loaded.snapshot.contacts);
    check_particles(state.particles, path);
    if (loaded.snapshot.frame && !(scene.tides && scene.tides->enabled))
      log << "warning: " << path << " holds velocities in a rotating (Hill) frame but [tides] is off\n";
    if (loaded.snapshot.cloud) state.cloud = loaded.snapshot.cloud;
    else if (scene.cloud) {
      CloudInfo info;
      info.a_sun_m = scene.cloud->a_sun_au * units::AU_m;
      info.mass_kg = total_mass_kg(state.particles);
      info.radius_m = bounding_radius_m(state.particles);
      info.f_rotation = scene.cloud->f_rotation;
      info.angular_momentum_direction = angular_momentum_direction(state.particles);
      state.cloud = info;
    }
  } else if (scene.cloud) {
    CloudSetup setup = make_cloud(*scene.cloud, scene.run.seed, units::G_SI);
    state.particles = std::move(setup.particles);
    state.cloud = setup.info;
    log << std::setprecision(6) << "cloud: " << state.particles.size() << " particles of radius "
        << setup.particle_radius_m << " m in R_cloud = " << setup.info.radius_m
        << " m, rotation Omega = " << setup.rotation_rad_s << " rad/s\n";
  } else {
    throw SceneError(scene.origin + ": the scene needs a [cloud] section or initial = \"file\"");
  }
  // Initial overlaps: refused, or (initial_overlaps = "accept") a settled state whose
  // springs come from the snapshot's /contacts (SSDEM.md sec. 10).
  if (scene.contacts) {
    const std::string where = scene.initial ? resolve_initial_path(scene) : scene.origin;
    const InitialOverlaps overlaps = check_initial_overlaps(state.particles, *scene.contacts, where);
    if (overlaps.n_pairs > 0) {
      log << "note: " << where << ": " << overlaps.n_pairs << " overlapping pair(s) accepted as a settled "
          << "state (largest " << overlaps.max_overlap_fraction << " of the smaller radius, ids "
          << overlaps.max_overlap_id_a << " and " << overlaps.max_overlap_id_b << "); ";
      if (initial_history && initial_history->size() > 0) {
        log << "contact springs from its /contacts (" << initial_history->size() << " contacts)\n";
        state.contacts = std::move(initial_history);
      } else {
        log << "it has no /contacts history: the contact springs start from zero\n";
      }
    }
  }
  if (options.should_stop && options.should_stop(0)) {
    RunResult stopped;
    stopped.interrupted = true;
    log << "interrupted during set-up: nothing written to " << out_dir << "\n";
    return stopped;
  }
  if (options.on_setup_done) options.on_setup_done();
  const auto t0 = Clock::now();
  record_provenance(out_dir, 0, options, true);
  write_text_file_atomically(join_path(out_dir, kSceneFile), scene.source_text);
  const double scene_io_s = seconds_since(t0);
  RunResult result = run_loop(state, out_dir, options);
  result.times.io_s += scene_io_s;
  return result;
}

RunResult resume_simulation(const std::string& out_dir, const RunOptions& options) {
  std::ostream& log = options.log ? *options.log : std::cerr;
  const std::string scene_path = join_path(out_dir, kSceneFile);
  if (!fs::exists(scene_path))
    throw FileError(scene_path, "", "not found: is " + out_dir + " a run folder written by `cairn run`?");
  const FolderLock lock(out_dir, "cairn run --resume");
  remove_stale_temporaries(out_dir, log);
  RunState state;
  state.scene = parse_scene_file(scene_path);

  auto snaps = list_run_snapshots(out_dir);
  std::optional<Snapshot> snap;
  std::string snap_path;
  for (auto it = snaps.rbegin(); it != snaps.rend(); ++it) {
    try {
      snap = read_snapshot(it->second);
      snap_path = it->second;
      if (snap->step != it->first)
        log << "warning: " << it->second << " holds step " << snap->step << "\n";
      break;
    } catch (const Error& e) {
      log << "warning: skipping unreadable snapshot " << it->second << ": " << e.what() << "\n";
    }
  }
  if (!snap) throw Error(out_dir + ": no complete snapshot to resume from");
  if (snap->scene && snap->scene->toml != state.scene.source_text)
    log << "note: " << scene_path << " differs from the scene recorded in " << snap_path
        << "; continuing with " << scene_path << "\n";

  // Multi-rate: the outer steps are fixed by the step number and k, so a run continues with
  // the k it was stepping with (the snapshot's record; a snapshot written before the record
  // existed was stepped with its scene's k). A scene that leaves every_steps to its default
  // takes the recorded k; one that sets a different k is refused (leapfrog.hpp).
  if (state.scene.gravity && snap->integrator && snap->integrator->every_steps > 0) {
    GravityParams& g = *state.scene.gravity;
    const std::uint64_t recorded = snap->integrator->every_steps;
    if (recorded != g.every_steps) {
      if (g.every_steps_given)
        throw Error(scene_path + ": [gravity] every_steps = " + std::to_string(g.every_steps) + ", but " + snap_path +
                    " was stepped with every_steps = " + std::to_string(recorded) +
                    "; a run must continue with its k: set every_steps = " + std::to_string(recorded) +
                    " to resume, or start a new run from this snapshot with initial = \"" + snap_path + "\"");
      log << "note: continuing with [gravity] every_steps = " << recorded << ", the k " << snap_path
          << " was stepped with (" << scene_path << " leaves it to the default, " << g.every_steps << ")\n";
      g.every_steps = recorded;
    }
  }
  // ... and with its multirate scheme: a k > 1 snapshot holds /integrator/slow_acceleration
  // exactly when it was stepped with "spread" (before that scheme existed, only "impulse" was).
  if (state.scene.gravity && snap->integrator && state.scene.gravity->every_steps > 1) {
    GravityParams& g = *state.scene.gravity;
    const MultirateScheme recorded = snap->integrator->slow_acceleration_m_s2.empty() ? MultirateScheme::impulse
                                                                                      : MultirateScheme::spread;
    if (recorded != g.multirate) {
      const auto name = [](MultirateScheme m) { return m == MultirateScheme::spread ? "\"spread\"" : "\"impulse\""; };
      if (g.multirate_given)
        throw Error(scene_path + ": [gravity] multirate = " + name(g.multirate) + ", but " + snap_path +
                    " was stepped with multirate = " + name(recorded) + "; set multirate = " + name(recorded) +
                    " to resume, or start a new run from this snapshot with initial = \"" + snap_path + "\"");
      log << "note: continuing with [gravity] multirate = " << name(recorded) << ", the scheme " << snap_path
          << " was stepped with (" << scene_path << " leaves it to the default, " << name(g.multirate) << ")\n";
      g.multirate = recorded;
    }
  }
  state.particles = std::move(snap->particles);
  state.cloud = snap->cloud;
  state.step = snap->step;
  state.integrator = snap->integrator;
  state.contacts = snap->contacts;
  if (!state.integrator)
    log << "warning: " << snap_path << " has no /integrator accelerations; recomputing them (the "
           "continuation is not bitwise identical to an uninterrupted run)\n";
  if (state.scene.contacts && !state.contacts)
    log << "warning: " << snap_path << " has no /contacts history; contact springs restart from zero\n";

  // Time must stay continuous: the snapshot's time is step * dt with the dt of scene.toml.
  const double dt = run_timestep_s(state.scene, state.particles, nullptr);
  const std::uint64_t end_step = end_step_for(state.scene.run.t_end_s, dt);
  if (state.step < end_step && snap->time_s != time_at_step(state.step, state.scene.run.t_end_s, dt)) {
    std::ostringstream msg;
    msg << std::setprecision(17) << scene_path << ": the step dt = " << dt << " s gives t = "
        << time_at_step(state.step, state.scene.run.t_end_s, dt) << " s at step " << state.step << ", but " << snap_path
        << " is at t = " << snap->time_s
        << " s: dt_s (or what sets it) changed since the run started, and time would not be continuous; "
           "restore the scene or start a new run from this snapshot with initial = \"" << snap_path << "\"";
    throw Error(msg.str());
  }

  // Keep the diagnostics rows up to the snapshot (later ones are recomputed). A row that
  // does not parse is refused, naming its line: dropping it (and every row after it)
  // silently would lose history.
  const std::string csv_path = join_path(out_dir, kDiagnosticsFile);
  if (std::ifstream in{csv_path}) {
    std::string line;
    std::getline(in, line);  // header
    state.csv_text = diagnostics_csv_header() + "\n";
    std::size_t line_no = 1;
    while (std::getline(in, line)) {
      ++line_no;
      if (line.empty()) continue;
      Diagnostics d;
      try {
        d = parse_diagnostics_csv_row(line);
      } catch (const Error& e) {
        throw FileError(csv_path, "line " + std::to_string(line_no),
                        std::string(e.what()) + "; repair or delete that line (or the file) and resume again");
      }
      if (d.step > state.step) break;
      state.csv_text += line + "\n";
      if (!state.first_row) state.first_row = d;
      state.wall_offset_s = d.wall_s;
      if (d.step == state.step) state.have_row_at_start = true;
    }
  }

  // Finished already? (dt as run_loop derives it.)
  if (state.step >= end_step) {
    RunResult peek;
    peek.already_finished = true;
    peek.dt_s = dt;
    peek.start_step = peek.final_step = state.step;
    peek.end_step = end_step;
    peek.final_snapshot = snap_path;
    log << out_dir << ": the run is already finished (step " << state.step << ", t = " << snap->time_s
        << " s >= t_end = " << state.scene.run.t_end_s << " s); last snapshot " << snap_path << "\n";
    return peek;
  }
  if (options.on_setup_done) options.on_setup_done();
  record_provenance(out_dir, state.step, options, false);
  log << "resuming " << out_dir << " from " << snap_path << " (step " << state.step << ", t = "
      << snap->time_s << " s)\n";
  return run_loop(state, out_dir, options);
}

}  // namespace cairn
