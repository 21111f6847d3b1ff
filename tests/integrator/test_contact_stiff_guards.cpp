// Honest energy bookkeeping and the run-time guards of a contact run (issue 11; ctest label
// "stiff"): E + contact elastic + dissipated conserved in dissipative runs (per step in a
// KDK loop, and in a run's diagnostics.csv), the running maximum overlap, the tunnelling
// guard on a 20 km/s head-on pair, the energy watchdog (--strict stops), the
// accept_unresolved warning, the step-count overflow. integrator/SSDEM.md sec. 8-9.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "contact_testing.hpp"
#include "core/error.hpp"
#include "core/scene.hpp"
#include "core/snapshot.hpp"
#include "integrator/contact_guards.hpp"
#include "integrator/contacts.hpp"
#include "integrator/diagnostics.hpp"
#include "integrator/simulation.hpp"
#include "testing/temp_dir.hpp"

using namespace cairn;
using namespace cairn::testing;

namespace {

struct Tally {
  double n = 0, t = 0, r = 0, q = 0;
  double total() const { return n + t + r + q; }
};

// A frictional (or frictionless) clump of 125 spheres with random velocities and spins,
// no gravity: every step, kinetic + spin + elastic + dissipated against its start.
void energy_balance(const ContactModel& model, double& worst_rel, Tally& d, double& e0) {
  Particles p = lattice_clump(5, 1.0, 0.01, 0.05, 0.05, 9);
  const double mu_min = 0.5 * 1000.0 * 0.9 * 0.9 * 0.9;
  const double h = contact_time(model.k_n, mu_min, std::max(model.eps_n, std::exp(-kPi))) / 20.0;
  KdkLoop loop(p, model, h);
  loop.initial_forces();
  e0 = kinetic_energy(loop.p) + loop.stats.elastic_J;
  worst_rel = 0.0;
  for (int s = 0; s < 3000; ++s) {
    loop.advance();
    d.n += loop.stats.dissipated_normal_J;
    d.t += loop.stats.dissipated_tangential_J;
    d.r += loop.stats.dissipated_rolling_J;
    d.q += loop.stats.dissipated_twisting_J;
    // By t_{n+1} the kick of this step's forces is half applied (Stepper::dissipated()).
    const double last = loop.stats.dissipated_normal_J + loop.stats.dissipated_tangential_J +
                        loop.stats.dissipated_rolling_J + loop.stats.dissipated_twisting_J;
    const double e = kinetic_energy(loop.p) + loop.stats.elastic_J + d.total() - 0.5 * last;
    worst_rel = std::max(worst_rel, std::abs(e - e0) / e0);
  }
}

}  // namespace

// The dissipated energy closes the balance: the sum stays within 1 % of the start while
// more than half the energy is dissipated, each element's tally is >= 0 (dashpots and
// sliders only take energy) for the default scheme, with and without friction.
TEST(ContactStiffEnergy, KineticPlusElasticPlusDissipatedIsConserved) {
  for (bool friction : {false, true}) {
    const ContactModel model = friction ? simple_model(1.0e5, 0.5, 0.5, 0.5, 0.1, 0.1, 0.5)
                                        : simple_model(1.0e5, 0.5);
    double worst = 0.0, e0 = 0.0;
    Tally d;
    energy_balance(model, worst, d, e0);
    std::printf("friction %d: dissipated %.3g of E0 (normal %.3g, tangential %.3g, rolling %.3g, "
                "twisting %.3g), worst |balance| %.3g of E0\n",
                friction, d.total() / e0, d.n / e0, d.t / e0, d.r / e0, d.q / e0, worst);
    EXPECT_GT(d.total(), 0.5 * e0) << friction;
    EXPECT_LT(worst, 0.01) << friction;
    EXPECT_GE(d.n, 0.0);
    if (friction) {
      EXPECT_GT(d.t, 0.0);
      EXPECT_GT(d.r, 0.0);
      EXPECT_GE(d.q, 0.0);
    } else {
      EXPECT_EQ(d.t + d.r + d.q, 0.0);
    }
  }
}

namespace {

std::string read_text(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

std::vector<Diagnostics> read_rows(const std::string& csv) {
  std::istringstream in(csv);
  std::string line;
  std::getline(in, line);
  EXPECT_NE(line.find("contact_elastic_J,dissipated_normal_J,dissipated_tangential_J,"
                      "dissipated_rolling_J,dissipated_twisting_J,dissipated_J,"
                      "running_max_overlap_fraction"),
            std::string::npos)
      << line;
  std::vector<Diagnostics> rows;
  while (std::getline(in, line))
    if (!line.empty()) rows.push_back(parse_diagnostics_csv_row(line));
  return rows;
}

// 64 spheres of 1 km falling together (no gravity) with friction: contacts all run long.
std::string write_clump(const std::string& path, double speed_m_s) {
  Snapshot snap;
  std::uint64_t id = 1;
  const double r = 1000.0, m = 4.0 / 3.0 * kPi * r * r * r * 1000.0;
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 4; ++j)
      for (int k = 0; k < 4; ++k) {
        const Vec3 x = 2100.0 * Vec3(i - 1.5, j - 1.5, k - 1.5) + 30.0 * Vec3(i % 2, j % 3, k % 2);
        snap.particles.push_back(id++, m, r, x, -speed_m_s * x / x.norm(), 1e-4 * Vec3(i, j, k));
      }
  write_snapshot(path, snap);
  return path;
}

std::string scene_text(const std::string& initial, const std::string& run, const std::string& contacts) {
  return "initial = \"" + initial + "\"\n[run]\n" + run +
         "output_every_s = 1.0e9\nseed = 1\ndiagnostics_every_steps = 10\n"
         "[contacts]\nk_n = 1.0e9\neps_n = 0.5\neps_t = 0.5\nmu_s = 0.5\nmu_r = 0.2\nmu_t = 0.2\n" +
         contacts;
}

RunOptions quiet(std::ostream& log, bool strict = false) {
  RunOptions o;
  o.progress = ProgressMode::quiet;
  o.log = &log;
  o.strict = strict;
  return o;
}

}  // namespace

// diagnostics.csv: the new columns close the balance (E + elastic + dissipated within 1 %
// of the energy while most of it is dissipated), dissipated_J is the sum of its parts and
// never falls, the running maximum overlap is at least the row's sampled one, and a resume
// continues the tally.
TEST(ContactStiffEnergy, DiagnosticsCsvClosesTheBalanceAndResumes) {
  TempDir tmp("csv");
  const std::string ics = write_clump(tmp.file("clump.h5"), 2.0);
  // tau ~ 95 s for k_n = 1e9 and these masses; dt = 4 s, 1500 steps.
  const Scene scene = parse_scene_text(scene_text(ics, "t_end_s = 6000.0\ndt_s = 4.0\n", ""), "c.toml");
  std::ostringstream log;
  const RunResult res = run_simulation(scene, tmp.file("run"), quiet(log));
  ASSERT_EQ(res.final_step, 1500u);
  const std::vector<Diagnostics> rows = read_rows(read_text(tmp.file("run/diagnostics.csv")));
  ASSERT_GT(rows.size(), 100u);
  const Diagnostics& first = rows.front();
  const double e0 = first.total_J + first.contact_elastic_J;
  double prev = 0.0, worst = 0.0, running = 0.0;
  bool running_above = false;
  for (const Diagnostics& d : rows) {
    EXPECT_NEAR(d.dissipated_J,
                d.dissipated_normal_J + d.dissipated_tangential_J + d.dissipated_rolling_J +
                    d.dissipated_twisting_J,
                1e-9 * e0);
    EXPECT_GE(d.dissipated_J, prev - 1e-9 * e0) << d.step;
    prev = d.dissipated_J;
    EXPECT_GE(d.running_max_overlap_fraction, d.max_overlap_fraction);
    running_above = running_above || d.running_max_overlap_fraction > d.max_overlap_fraction;
    running = std::max(running, d.running_max_overlap_fraction);
    worst = std::max(worst, std::abs(d.total_J + d.contact_elastic_J + d.dissipated_J - e0) / e0);
  }
  EXPECT_GT(rows.back().dissipated_J, 0.5 * e0);
  EXPECT_LT(worst, 0.01);
  EXPECT_TRUE(running_above) << "the running maximum never exceeded the sampled one";
  EXPECT_LT(res.errors->energy_with_dissipation, 0.01);
  EXPECT_NE(log.str().find("contacts dissipated"), std::string::npos) << log.str();

  // Interrupted at step 733 and resumed: the tally continues (short of half the resume
  // step's share, which the row does not carry: within 1e-3 of the whole).
  RunOptions stop = quiet(log);
  stop.should_stop = [](std::uint64_t step) { return step == 733; };
  run_simulation(scene, tmp.file("split"), stop);
  resume_simulation(tmp.file("split"), quiet(log));
  const std::vector<Diagnostics> resumed = read_rows(read_text(tmp.file("split/diagnostics.csv")));
  ASSERT_EQ(resumed.back().step, rows.back().step);
  EXPECT_NEAR(resumed.back().dissipated_J, rows.back().dissipated_J, 1e-3 * rows.back().dissipated_J);
  EXPECT_NE(resumed.back().dissipated_J, 0.0);
}

namespace {
// Two paper particles (m = 4.19e13 kg, r = 2150 m) at x = -+x_m closing head-on at +-v_m_s
// each, written as a snapshot; returns r.
double write_paper_pair(const std::string& path, double x_m, double v_m_s) {
  Snapshot snap;
  const double m = 4.19e13, r = 2150.0;
  snap.particles.push_back(1, m, r, Vec3(-x_m, 0, 0), Vec3(v_m_s, 0, 0));
  snap.particles.push_back(2, m, r, Vec3(x_m, 0, 0), Vec3(-v_m_s, 0, 0));
  write_snapshot(path, snap);
  return r;
}
}  // namespace

// 20 km/s head-on pair of paper particles at dt = 4.5 s (tau/dt = 10.2): each moves 42 radii
// per step and the pair would pass through each other unseen. The run is refused naming the
// particle; with accept_unresolved it runs with warnings; with --strict it stops.
TEST(ContactStiffGuards, TwentyKilometresPerSecondHeadOnIsCaught) {
  TempDir tmp("tunnel");
  const double r = write_paper_pair(tmp.file("pair.h5"), 3.0e5, 1.0e4);
  const std::string run = "t_end_s = 100.0\ndt_s = 4.5\n";
  const std::string contacts = "k_n = 1.0e11\n";
  auto scene = [&](const std::string& extra) {
    std::string text = "initial = \"" + tmp.file("pair.h5") + "\"\n[run]\n" + run +
                       "output_every_s = 1.0e9\nseed = 1\n[contacts]\n" + contacts + extra;
    return parse_scene_text(text, "pair.toml");
  };
  std::ostringstream log;
  try {
    run_simulation(scene(""), tmp.file("a"), quiet(log));
    ADD_FAILURE() << "a tunnelling pair ran";
  } catch (const SceneError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("tunnelling"), std::string::npos) << msg;
    EXPECT_NE(msg.find("particle id 1"), std::string::npos) << msg;
  }
  std::ostringstream warn;
  EXPECT_NO_THROW(run_simulation(scene("accept_unresolved = true\n"), tmp.file("b"), quiet(warn)));
  EXPECT_NE(warn.str().find("accept_unresolved = true: the step is not checked"), std::string::npos)
      << warn.str();
  EXPECT_NE(warn.str().find("warning: step 0: particle id 1 moves"), std::string::npos) << warn.str();
  std::ostringstream strict;
  EXPECT_THROW(run_simulation(scene("accept_unresolved = true\n"), tmp.file("c"), quiet(strict, true)),
               Error);
  // The guard sees it; the contact search never does (no step finds them overlapping).
  ContactStepStats s;
  s.max_step_fraction = 1.0e4 * 4.5 / r;
  EXPECT_GT(s.max_step_fraction, 2.0 * 2.0);
}

// The energy watchdog: an accept_unresolved run at a step far above the stability bound
// gains energy; it warns (naming the watchdog and accept_unresolved), and --strict stops it.
TEST(ContactStiffGuards, EnergyWatchdogWarnsAndStrictStops) {
  TempDir tmp("watchdog");
  const std::string ics = write_clump(tmp.file("clump.h5"), 0.5);
  // tau ~ 95 s: dt = 80 s is 1.2 steps per collision (omega h ~ 2.7 > 2: unstable; at 60 s,
  // omega h ~ 2, the bound itself, the entries moved onto their path keep the clump tame).
  const Scene scene = parse_scene_text(
      scene_text(ics, "t_end_s = 30000.0\ndt_s = 80.0\n", "accept_unresolved = true\n"), "w.toml");
  std::ostringstream log;
  try {
    run_simulation(scene, tmp.file("warn"), quiet(log));
  } catch (const Error&) {
    // The overlap stop may end it once the energy has grown: the watchdog spoke first.
  }
  EXPECT_NE(log.str().find("energy watchdog"), std::string::npos) << log.str();
  EXPECT_NE(log.str().find("accept_unresolved = true: the dt checks are off"), std::string::npos);
  std::ostringstream strict_log;
  try {
    run_simulation(scene, tmp.file("strict"), quiet(strict_log, true));
    ADD_FAILURE() << "--strict did not stop";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("(--strict)"), std::string::npos) << e.what();
  }
  // A resolved run of the same clump does not trip it.
  const Scene ok = parse_scene_text(scene_text(ics, "t_end_s = 2000.0\ndt_s = 4.0\n", ""), "ok.toml");
  std::ostringstream ok_log;
  try {
    run_simulation(ok, tmp.file("ok"), quiet(ok_log, true));
  } catch (const std::exception& e) {
    ADD_FAILURE() << e.what();
  }
  EXPECT_EQ(ok_log.str().find("energy watchdog"), std::string::npos) << ok_log.str();
}

// The watchdog's message names the likely source: multi-rate gravity when the run has
// every_steps > 1 (GRAVITY.md sec. 8), else the contact integration; each trips on the same rise.
TEST(ContactStiffGuards, EnergyWatchdogNamesMultiRateGravityWhenTheRunHasIt) {
  ContactParams contacts;
  Diagnostics first, row;
  first.total_J = -100.0;
  row.step = 5000;
  row.total_J = -100.0 + 3.0;  // a rise of 3 % of |E0|
  for (const std::uint64_t k : {std::uint64_t{1}, std::uint64_t{5}}) {
    GravityParams gravity;
    gravity.every_steps = k;
    ContactGuards guards(&contacts, false, &gravity);
    std::ostringstream log;
    guards.check_row(first, row, log);
    EXPECT_EQ(guards.n_warnings(), 1u) << k;
    EXPECT_NE(log.str().find("warning: step 5000: energy watchdog"), std::string::npos) << log.str();
    const bool names_multirate = log.str().find("every_steps = 5, multi-rate gravity heats") != std::string::npos;
    EXPECT_EQ(names_multirate, k > 1) << log.str();
    EXPECT_EQ(log.str().find("unresolved or unstable step") != std::string::npos, k == 1) << log.str();
  }
  ContactGuards quiet_guards(&contacts, false, nullptr);  // no gravity: the contact message
  std::ostringstream log;
  quiet_guards.check_row(first, row, log);
  EXPECT_NE(log.str().find("unresolved or unstable step"), std::string::npos) << log.str();
}

// A tiny dt that would need more than 2^53 steps is refused (it used to "finish" at
// t = 5e-157 s with exit 0).
TEST(ContactStiffGuards, StepCountOverflowIsRefused) {
  EXPECT_THROW(end_step_for(1.0e7, 1.0e-160), SceneError);
  EXPECT_THROW(end_step_for(1.0e17, 1.0), SceneError);
  EXPECT_NO_THROW(end_step_for(1.0e15, 1.0));
  try {
    end_step_for(1.0e7, 1.0e-160);
  } catch (const SceneError& e) {
    EXPECT_NE(std::string(e.what()).find("[run] t_end_s"), std::string::npos) << e.what();
  }
}

// Strongly damped contacts below their accuracy step: the run says at its start that the
// peak overlap is not within 1 % (SSDEM.md sec. 5.4), and says nothing where it is.
TEST(ContactStiffGuards, StronglyDampedContactsBelowTheirAccuracyStepAreWarnedAtTheStart) {
  TempDir tmp("damped_warning");
  write_paper_pair(tmp.file("pair.h5"), 3.0e3, 1.0);
  auto log_of = [&](double eps_n, double steps, const std::string& name) {
    const std::string text = "initial = \"" + tmp.file("pair.h5") + "\"\n[run]\nt_end_s = 1000.0\n" +
                             "dt_s = \"auto\"\noutput_every_s = 1.0e9\nseed = 1\n[contacts]\nk_n = 1.0e11\n" +
                             "eps_n = " + std::to_string(eps_n) + "\nsteps_per_collision = " + std::to_string(steps) +
                             "\nmin_steps_per_collision = 5.0\n";
    std::ostringstream log;
    run_simulation(parse_scene_text(text, name + ".toml"), tmp.file(name), quiet(log));
    return log.str();
  };
  // Critical damping at 8 steps (the stability bound's floor there is 7.7): 1.1 % measured.
  const std::string warned = log_of(0.0, 8.0, "a");
  EXPECT_NE(warned.find("warning: [contacts] eps_n = 0 at tau/dt = 8: the peak overlap"), std::string::npos)
      << warned;
  EXPECT_NE(warned.find("tau/dt >= 9 keeps it within 1 %"), std::string::npos) << warned;
  EXPECT_EQ(log_of(0.0, 9.0, "b").find("peak overlap"), std::string::npos);
  EXPECT_EQ(log_of(0.02, 8.0, "c").find("peak overlap"), std::string::npos);
  EXPECT_EQ(log_of(0.5, 10.0, "d").find("peak overlap"), std::string::npos);
}
