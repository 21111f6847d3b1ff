// Starting a run from a settled state (issue 11 item 4; integrator/SSDEM.md sec. 10): a
// frictional pile settled in one run, its last snapshot the `initial` of a new scene with
// [contacts] initial_overlaps = "accept", restarts at rest with the springs of the
// snapshot's /contacts; without them the springs start from zero and the pile moves; the
// overlaps are refused unless the scene accepts them, and the overlap stop still applies.
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <memory>
#include <random>
#include <sstream>
#include <string>

#include <gtest/gtest.h>

#include "core/error.hpp"
#include "core/scene.hpp"
#include "core/snapshot.hpp"
#include "core/units.hpp"
#include "integrator/contacts.hpp"
#include "integrator/diagnostics.hpp"
#include "integrator/leapfrog.hpp"
#include "integrator/simulation.hpp"
#include "tests/integrator/contact_testing.hpp"
#include "testing/temp_dir.hpp"
#include "testing/text_file.hpp"

namespace cairn {
namespace {

namespace fs = std::filesystem;
using ::cairn::testing::read_text;
using ::cairn::testing::TempDir;

RunOptions quiet(std::ostringstream* log = nullptr) {
  static std::ostringstream sink;
  RunOptions o;
  o.progress = ProgressMode::quiet;
  o.log = log ? log : &sink;
  return o;
}

// 27 spheres (1 km, 1000 kg/m^3) on a jittered 3x3x3 lattice with 5 % gaps, at rest:
// their gravity packs them into a pile within a few hundred seconds.
std::string write_loose_pile(const std::string& path) {
  Snapshot snap;
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const double r = 1000.0, m = 4.0 / 3.0 * units::pi * r * r * r * 1000.0;
  std::uint64_t id = 1;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      for (int k = 0; k < 3; ++k) {
        const Vec3 x = 2.1 * r * Vec3(i - 1.0, j - 1.0, k - 1.0) + 0.02 * r * Vec3(u(rng), u(rng), u(rng));
        snap.particles.push_back(id++, m, r, x, Vec3::Zero(), Vec3::Zero());
      }
  write_snapshot(path, snap);
  return path;
}

// Direct gravity, frictional contacts (mu_s = 0.5, mu_r = mu_t = 0.1, eps 0.2: a pile that
// settles fast and holds tangential springs), dt = tau / 20, one snapshot at the end.
std::string pile_scene(const std::string& initial, double t_end_s, const std::string& extra = "") {
  return "initial = \"" + initial + "\"\n[run]\nt_end_s = " + std::to_string(t_end_s) +
         "\ndiagnostics_every_steps = 10\n[gravity]\nmethod = \"direct\"\n"
         "[contacts]\nk_n = 2.0e9\neps_n = 0.2\neps_t = 0.2\nmu_s = 0.5\nmu_r = 0.1\nmu_t = 0.1\n" + extra;
}

std::vector<Diagnostics> rows(const std::string& dir) {
  std::istringstream in(read_text(dir + "/diagnostics.csv"));
  std::string line;
  std::getline(in, line);
  std::vector<Diagnostics> out;
  while (std::getline(in, line))
    if (!line.empty()) out.push_back(parse_diagnostics_csv_row(line));
  return out;
}

double max_kinetic(const std::vector<Diagnostics>& r) {
  double ke = 0.0;
  for (const Diagnostics& d : r) ke = std::max(ke, d.kinetic_J + d.spin_J);
  return ke;
}

// The settled pile, made once: its last snapshot and the peak kinetic energy of the run.
struct Settled {
  TempDir tmp{"settled"};
  std::string snapshot;
  double peak_J = 0.0, final_J = 0.0;
};
const Settled& settled() {
  // Owned by a static so that its folder is removed at exit (a leaked pointer left it in /tmp).
  static const std::unique_ptr<Settled> s = [] {
    auto out = std::make_unique<Settled>();
    const std::string loose = write_loose_pile(out->tmp.file("loose.h5"));
    const RunResult run =
        run_simulation(parse_scene_text(pile_scene(loose, 3.0e4), "settle.toml"), out->tmp.file("a"), quiet());
    out->snapshot = run.final_snapshot;
    const auto r = rows(out->tmp.file("a"));
    out->peak_J = max_kinetic(r);
    out->final_J = r.back().kinetic_J + r.back().spin_J;
    return out;
  }();
  return *s;
}

double max_shear_m(const ContactHistory& h) {
  double s = 0.0;
  for (const Vec3& v : h.shear_m) s = std::max(s, v.norm());
  return s;
}

TEST(ContactSettledStart, RestartsAtRestWithTheSnapshotsSprings) {
  const Settled& a = settled();
  const Snapshot src = read_snapshot(a.snapshot);
  ASSERT_TRUE(src.contacts.has_value());
  ASSERT_GT(src.contacts->size(), 40u) << "the pile is not packed";
  ASSERT_GT(max_shear_m(*src.contacts), 0.0) << "no tangential springs to carry over";
  std::printf("settled pile: %zu contacts, KE %.3g J at the end, peak %.3g J\n", src.contacts->size(),
              a.final_J, a.peak_J);
  ASSERT_LT(a.final_J, 1e-6 * a.peak_J) << "the first run did not settle";

  TempDir tmp("settled_b");
  std::ostringstream log;
  const RunResult run = run_simulation(
      parse_scene_text(pile_scene(a.snapshot, 1.0e4, "initial_overlaps = \"accept\"\n"), "b.toml"),
      tmp.file("b"), quiet(&log));
  EXPECT_NE(log.str().find("accepted as a settled state"), std::string::npos) << log.str();
  EXPECT_NE(log.str().find("contact springs from its /contacts"), std::string::npos) << log.str();
  // The springs at the start are the snapshot's, exactly (the first snapshot of the run).
  const Snapshot start = read_snapshot(tmp.file("b/" + snapshot_file_name(0)));
  ASSERT_TRUE(start.contacts.has_value());
  EXPECT_EQ(start.contacts->id_a, src.contacts->id_a);
  EXPECT_EQ(start.contacts->id_b, src.contacts->id_b);
  for (std::size_t k = 0; k < src.contacts->size(); ++k) {
    EXPECT_EQ(start.contacts->shear_m[k], src.contacts->shear_m[k]) << k;
    EXPECT_EQ(start.contacts->roll_rad[k], src.contacts->roll_rad[k]) << k;
    EXPECT_EQ(start.contacts->twist_rad[k], src.contacts->twist_rad[k]) << k;
  }
  // At rest: the kinetic energy stays at the settled level (far below the first run's peak).
  const double ke_b = max_kinetic(rows(tmp.file("b")));
  std::printf("restart with history: max KE %.3g J (%.3g of the first run's peak)\n", ke_b, ke_b / a.peak_J);
  EXPECT_LT(ke_b, 1e-6 * a.peak_J);
  EXPECT_LT(ke_b, 100.0 * a.final_J + 1e-9 * a.peak_J);
  const Snapshot end = read_snapshot(run.final_snapshot);
  for (std::size_t i = 0; i < end.particles.size(); ++i)  // nothing moved by more than 0.1 % of r
    EXPECT_LT((end.particles.position_m[i] - src.particles.position_m[i]).norm(), 1.0) << i;

  // Without the history (the same state, /contacts removed): the springs start from zero,
  // the pile is out of balance and moves.
  Snapshot bare = src;
  bare.contacts.reset();
  write_snapshot(tmp.file("bare.h5"), bare);
  std::ostringstream log_c;
  run_simulation(parse_scene_text(pile_scene(tmp.file("bare.h5"), 1.0e4, "initial_overlaps = \"accept\"\n"),
                                  "c.toml"),
                 tmp.file("c"), quiet(&log_c));
  EXPECT_NE(log_c.str().find("springs start from zero"), std::string::npos) << log_c.str();
  const Snapshot start_c = read_snapshot(tmp.file("c/" + snapshot_file_name(0)));
  ASSERT_TRUE(start_c.contacts.has_value());
  EXPECT_LT(max_shear_m(*start_c.contacts), 0.01 * max_shear_m(*src.contacts));
  const double ke_c = max_kinetic(rows(tmp.file("c")));
  std::printf("restart without history: max KE %.3g J\n", ke_c);
  EXPECT_GT(ke_c, 10.0 * ke_b);
}

TEST(ContactSettledStart, OverlapsAreRefusedUnlessTheSceneAcceptsThem) {
  const Settled& a = settled();
  TempDir tmp("settled_refuse");
  try {
    run_simulation(parse_scene_text(pile_scene(a.snapshot, 1.0e3), "r.toml"), tmp.file("r"), quiet());
    FAIL() << "expected an Error";
  } catch (const Error& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find(a.snapshot), std::string::npos) << msg;
    EXPECT_NE(msg.find("particles id "), std::string::npos) << msg;
    EXPECT_NE(msg.find("initial_overlaps = \"accept\""), std::string::npos) << msg;
    EXPECT_FALSE(fs::exists(tmp.file("r/scene.toml")));
  }
  // A bad value names the key.
  try {
    parse_scene_text(pile_scene(a.snapshot, 1.0e3, "initial_overlaps = \"yes\"\n"), "v.toml");
    FAIL() << "expected a SceneError";
  } catch (const SceneError& e) {
    EXPECT_NE(std::string(e.what()).find("initial_overlaps"), std::string::npos) << e.what();
  }
}

TEST(ContactSettledStart, TheOverlapStopStillApplies) {
  // Two spheres overlapping by 60 % of the radius, past overlap_stop_fraction = 0.5.
  TempDir tmp("settled_stop");
  Snapshot snap;
  const double r = 1000.0, m = 4.0 / 3.0 * units::pi * r * r * r * 1000.0;
  snap.particles.push_back(4, m, r, Vec3(0, 0, 0), Vec3::Zero());
  snap.particles.push_back(8, m, r, Vec3(1400.0, 0, 0), Vec3::Zero());
  write_snapshot(tmp.file("deep.h5"), snap);
  try {
    run_simulation(parse_scene_text(pile_scene(tmp.file("deep.h5"), 1.0e3, "initial_overlaps = \"accept\"\n"),
                                    "s.toml"),
                   tmp.file("s"), quiet());
    FAIL() << "expected an Error";
  } catch (const Error& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("id 4 and id 8"), std::string::npos) << msg;
    EXPECT_NE(msg.find("overlap_stop_fraction"), std::string::npos) << msg;
  }
  // Check the checker itself: at 0.3 of the radius the pair is accepted and reported.
  ContactParams c;
  c.accept_initial_overlaps = true;
  snap.particles.position_m[1].x() = 1700.0;
  const InitialOverlaps o = check_initial_overlaps(snap.particles, c, "x.h5");
  EXPECT_EQ(o.n_pairs, 1u);
  EXPECT_NEAR(o.max_overlap_fraction, 0.3, 1e-12);
  EXPECT_EQ(o.max_overlap_id_a, 4u);
  EXPECT_EQ(o.max_overlap_id_b, 8u);
}

}  // namespace
}  // namespace cairn

namespace cairn {
namespace {

// A restart at any step of a collision continues bit for bit: a second stepper from the
// first's accelerations and contact history (as `cairn run --resume` and the shortened last
// step build it), over 64 entry phases, three eps_n, with and without friction. The
// contacts a step ends ahead of their exit (SSDEM.md sec. 5.4) add no force at the next
// step; they travel in the history (ended_ahead_a/b), also through a snapshot file. Before
// 2026-12-25 they did not, and a restart right after such a step came out different.
TEST(ContactRestart, EveryStepOfACollisionRestartsBitForBit) {
  using namespace cairn::testing;
  TempDir tmp("contact_restart");
  int checks = 0, through_file = 0;
  for (const double mu : {0.0, 0.5}) {
    for (const double eps : {0.2, 0.5, 0.9}) {
      for (int q = 0; q < 64; ++q) {
        const ContactModel m = simple_model(1.0e9, eps, mu);
        const double m_kg = 4.19e12, tau = contact_time(m.k_n, 0.5 * m_kg, eps);
        StepperOptions o;
        o.dt_s = tau / 10.0;
        o.contacts = m;
        Particles p = head_on_pair(m_kg, m_kg, 1000.0, 1000.0, 1.0, Vec3(0.0, 0.3, 0.0));
        p.position_m[1].x() += (q / 64.0) * o.dt_s;
        Stepper run(o);
        run.compute_initial_accelerations(p, 0, false);
        for (std::uint64_t s = 0; s < 30; ++s) {
          ContactHistory h = run.contacts()->history();
          if (!h.ended_ahead_a.empty()) {  // through a file, as a resume reads it
            Snapshot snap;
            snap.particles = p;
            snap.contacts = h;
            const std::string path = tmp.file("restart.h5");
            write_snapshot(path, snap);
            h = *read_snapshot(path).contacts;
            ASSERT_EQ(h.ended_ahead_a, run.contacts()->history().ended_ahead_a);
            ++through_file;
          }
          Particles copy = p;
          Stepper resumed(o);
          resumed.set_accelerations(run.integrator_state(), p.size());
          resumed.contacts()->set_history(h);
          run.advance(p, s, false);
          resumed.advance(copy, s, false);
          ++checks;
          ASSERT_TRUE(p.position_m == copy.position_m && p.velocity_m_s == copy.velocity_m_s &&
                      p.spin_rad_s == copy.spin_rad_s)
              << "mu " << mu << " eps_n " << eps << " phase " << q << "/64, restart at step " << s;
        }
      }
    }
  }
  std::printf("%d restarts, %d with contacts ended ahead (through a snapshot file)\n", checks, through_file);
  EXPECT_GT(through_file, 0) << "no contact ended ahead of its exit: the test does not reach the case";
}

}  // namespace
}  // namespace cairn
