// A whole step of the paper's scene (data/scenes/paper.toml, N = 1e5) from two states,
// per phase, wall and CPU time, for the tree and the fmm gravity at 1 and 2 threads:
//   sparse     the paper's starting cloud (make_cloud, as `cairn run` builds it)
//   collapsed  90 % of the particles packed into 20 simple-cubic balls at spacing
//              1.98 r (1 % overlaps: ~6 contacts each inside, ~5.4 on average), at the
//              sparse particles' places, the other 10 % left as they were
// The pieces are the integrator's public ones (Stepper.advance: kicks, drift, gravity,
// contacts; Stepper times and GravityCounters per phase). Output is timed as one
// snapshot write and one diagnostics row, spread over the scene's output and
// diagnostics intervals (steps).
// Usage: bench_step [--scene FILE] [--n N] [--steps S] [--state sparse|collapsed]...
//                   [--method tree|fmm]... [--theta T] [--fmm-theta T] [--threads T]...
//                   [--every K]...   (multi-rate: gravity every K steps, [gravity] every_steps)
//                   [--near R]   (k > 1: [gravity] near_reach, default the scene's; 0 = no near part.
//                   The gravity column includes the near part)
//                   [--scheme trapezoid|pkdgrav]...  (contact scheme, default the scene's;
//                   both: the same states, step and particles, for the cost per step of each)
//                   [--mu MU]   (mu_s = mu_r = mu_t = MU: the paper's Suite 2 has 0.5 on all three;
//                   default the scene's, frictionless in data/scenes/paper.toml)
//                   [--shuffle]  (the collapsed state with the particles in a random index
//                   order, as a real run has them: its aggregates gather particles from all
//                   over the starting cloud; without it a ball's particles are consecutive
//                   and in shells, so a contact's two particles are near in memory)
// The contact search is the Verlet list (integrator/contact_search.hpp), amortised over
// the timed steps; "fresh" is one fresh cell-grid search at the final positions, timed
// in the same run (the search of every step before the list, the baseline).
// Each row is followed by a comment line with the final state's digest (positions,
// velocities and spins, FNV-1a) and the energy each contact element dissipated: a change
// meant to move no bit is checked by running the binaries before and after it.
// Results: bench/RESULTS.md ("Whole step").
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <filesystem>
#include <random>
#include <string>
#include <vector>

#ifdef _OPENMP
#include <omp.h>
#endif

#include "bench/timing.hpp"
#include "core/scene.hpp"
#include "core/snapshot.hpp"
#include "core/units.hpp"
#include "core/neighbours.hpp"
#include "integrator/contact_search.hpp"
#include "integrator/contacts.hpp"
#include "integrator/diagnostics.hpp"
#include "integrator/initial_conditions.hpp"
#include "integrator/leapfrog.hpp"
#include "integrator/simulation.hpp"
#include "tests/integrator/contact_testing.hpp"

namespace {

using cairn::Vec3;

using cairn::bench::cpu_s;
using cairn::bench::now_s;

// 90 % of the particles into 20 dense balls (simple cubic, spacing 1.98 r), centred on
// 20 of the sparse cloud's particles spread over the cloud; velocities and spins zero.
void collapse(cairn::Particles& p, double r) {
  const std::size_t n = p.size(), n_clumps = 20, in_clumps = n * 9 / 10, per = in_clumps / n_clumps;
  const double a = 1.98 * r;
  // Lattice sites of a ball, nearest to the centre first.
  std::vector<Vec3> sites;
  const int side = static_cast<int>(std::ceil(std::cbrt(static_cast<double>(per)) * 0.7)) + 2;
  for (int i = -side; i <= side; ++i)
    for (int j = -side; j <= side; ++j)
      for (int k = -side; k <= side; ++k) sites.push_back(a * Vec3(i, j, k));
  std::sort(sites.begin(), sites.end(),
            [](const Vec3& x, const Vec3& y) { return x.squaredNorm() < y.squaredNorm(); });
  if (sites.size() < per) {
    std::fprintf(stderr, "bench_step: lattice too small\n");
    std::exit(1);
  }
  std::mt19937_64 rng(99);
  std::uniform_real_distribution<double> jitter(-1e-4, 1e-4);
  std::vector<Vec3> centres;
  for (std::size_t c = 0; c < n_clumps; ++c) centres.push_back(p.position_m[c * per]);
  const double clump_radius = sites[per - 1].norm() + 3.0 * r;
  for (std::size_t c = 0; c < n_clumps; ++c) {
    const Vec3 centre = centres[c];
    for (std::size_t s = 0; s < per; ++s) {
      const std::size_t i = c * per + s;
      p.position_m[i] = centre + sites[s] + r * Vec3(jitter(rng), jitter(rng), jitter(rng));
      p.velocity_m_s[i].setZero();
      p.spin_rad_s[i].setZero();
    }
  }
  // Sparse particles that the balls would swallow are moved just outside them.
  for (std::size_t i = n_clumps * per; i < n; ++i)
    for (const Vec3& centre : centres) {
      const Vec3 d = p.position_m[i] - centre;
      if (d.norm() < clump_radius) p.position_m[i] = centre + (clump_radius + 3.0 * r) * d.normalized();
    }
}

// The particles in a random index order (a fixed seed): ids, masses, radii and states move
// together, so the physics is the same and only the memory order changes.
void shuffle_order(cairn::Particles& p) {
  std::vector<std::size_t> order(p.size());
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::mt19937_64 rng(7);
  std::shuffle(order.begin(), order.end(), rng);
  const cairn::Particles q = p;
  for (std::size_t i = 0; i < order.size(); ++i) {
    const std::size_t k = order[i];
    p.id[i] = q.id[k];
    p.mass_kg[i] = q.mass_kg[k];
    p.radius_m[i] = q.radius_m[k];
    p.position_m[i] = q.position_m[k];
    p.velocity_m_s[i] = q.velocity_m_s[k];
    p.spin_rad_s[i] = q.spin_rad_s[k];
  }
}

struct Row {
  double wall = 0, cpu = 0, gravity = 0, build = 0, search = 0, forces = 0, kick = 0, output = 0;
  double contacts_per_particle = 0;
};

struct Options {
  std::string scene_path = "data/scenes/paper.toml";
  long long n_override = -1;
  int steps = 5;
  double theta = -1.0, fmm_theta = -1.0, mu = -1.0, near_reach = -1.0;
  bool shuffle = false;
  std::vector<std::string> states, methods, schemes;
  std::vector<int> threads, everys;
};

// The options of the usage line above, with their defaults; exits 2 on a bad argument.
Options parse_options(int argc, char** argv) {
  Options o;
  for (int a = 1; a < argc; ++a) {
    const std::string arg = argv[a];
    auto next = [&] { return cairn::bench::option_value(argc, argv, a, "bench_step"); };
    if (arg == "--scene") o.scene_path = next();
    else if (arg == "--n") o.n_override = static_cast<long long>(std::atof(next()));
    else if (arg == "--steps") o.steps = std::atoi(next());
    else if (arg == "--state") o.states.push_back(next());
    else if (arg == "--method") o.methods.push_back(next());
    else if (arg == "--theta") o.theta = std::atof(next());
    else if (arg == "--fmm-theta") o.fmm_theta = std::atof(next());
    else if (arg == "--threads") o.threads.push_back(std::atoi(next()));
    else if (arg == "--every") o.everys.push_back(std::atoi(next()));
    else if (arg == "--scheme") o.schemes.push_back(next());
    else if (arg == "--mu") o.mu = std::atof(next());
    else if (arg == "--near") o.near_reach = std::atof(next());
    else if (arg == "--shuffle") o.shuffle = true;
    else {
      std::fprintf(stderr, "bench_step: unknown argument %s\n", arg.c_str());
      std::exit(2);
    }
  }
  if (o.states.empty()) o.states = {"sparse", "collapsed"};
  if (o.methods.empty()) o.methods = {"tree", "fmm"};
  if (o.threads.empty()) o.threads = {1, 2};
  if (o.everys.empty()) o.everys = {1};
  return o;
}

// What one table row measures: the gravity method and its theta, k, the thread count and
// the contact scheme.
struct Config {
  std::string state, method, scheme;
  double theta = 0.5;
  int every = 1, threads = 1;
};

// One table row: `steps` timed steps from `start` after a warm-up step, the output cost
// spread over its intervals, and a fresh search at the final positions.
void bench_one(const Config& config, const cairn::Particles& start, const cairn::Scene& scene,
               const cairn::ContactModel& model, double dt, int steps, const std::string& tmp_dir) {
  const std::uint64_t output_every = cairn::output_every_steps_for(scene.run.output_every_s, dt);
#ifdef _OPENMP
  omp_set_num_threads(config.threads);
#endif
  cairn::StepperOptions so;
  so.dt_s = dt;
  cairn::GravityOptions g;
  g.theta = config.theta;
  g.fmm = config.method == "fmm";
  g.every_steps = config.every;
  g.multirate = scene.gravity->multirate;
  g.near_reach = scene.gravity->near_reach;
  g.near_taper = scene.gravity->near_taper;
  so.gravity = g;
  so.contacts = model;
  cairn::Stepper stepper(so);
  cairn::Particles p = start;
  stepper.compute_initial_accelerations(p, 0, false);
  stepper.advance(p, 0, false);  // warm-up: buffers sized
  const cairn::PhaseTimes t0 = stepper.times();
  const cairn::GravityCounters g0 = stepper.gravity()->counters();
  const double w0 = now_s(), c0 = cpu_s();
  std::uint64_t contacts = 0;
  for (int s = 1; s <= steps; ++s) {
    stepper.advance(p, static_cast<std::uint64_t>(s), false);
    contacts += stepper.last_contact_stats().n_contacts;
  }
  Row row;
  row.wall = (now_s() - w0) / steps;
  row.cpu = (cpu_s() - c0) / steps;
  const cairn::PhaseTimes& t1 = stepper.times();
  const cairn::GravityCounters& g1 = stepper.gravity()->counters();
  row.gravity = (g1.walk_s - g0.walk_s + t1.near_gravity_s - t0.near_gravity_s) / steps;
  row.build = (g1.build_s - g0.build_s) / steps;
  row.search = (t1.contact_search_s - t0.contact_search_s) / steps;
  row.forces = (t1.contact_forces_s - t0.contact_forces_s) / steps;
  row.kick = (t1.kick_drift_s - t0.kick_drift_s) / steps;
  row.contacts_per_particle = 2.0 * static_cast<double>(contacts) / steps / static_cast<double>(p.size());
  // Output: one diagnostics row (with the potential, as the run loop asks for it on
  // those steps) and one snapshot, spread over their intervals.
  const double d0 = now_s();
  stepper.advance(p, static_cast<std::uint64_t>(steps + 1), true);
  const double with_potential = now_s() - d0;
  const double d1 = now_s();
  const cairn::Diagnostics diag = cairn::compute_diagnostics(p, stepper.potential_J_kg(), std::nullopt);
  const double diag_s = now_s() - d1 + std::max(0.0, with_potential - row.wall);
  (void)diag;
  cairn::Snapshot snap;
  snap.particles = p;
  snap.integrator = stepper.integrator_state();
  snap.contacts = stepper.contacts()->history();
  const double s0 = now_s();
  cairn::write_snapshot(tmp_dir + "/snap.h5", snap);
  const double snap_s = now_s() - s0;
  row.output = diag_s / static_cast<double>(std::max<std::uint64_t>(1, scene.run.diagnostics_every_steps)) +
               snap_s / static_cast<double>(output_every);
  const double rest = row.wall - row.gravity - row.build - row.search - row.forces - row.kick;
  // Baseline in the same run: a fresh search (no list) at the final positions, best of 3.
  double fresh = 1e30;
  {
    cairn::NeighbourSearchBuffers nb;
    std::vector<cairn::IndexPair> pairs;
    for (int rep = 0; rep < 3; ++rep) {
      const double f0 = now_s();
      cairn::find_pairs_within(p.position_m, p.radius_m, cairn::PairReach::overlap, 0.0, nb, pairs);
      fresh = std::min(fresh, now_s() - f0);
    }
  }
  std::printf("%-9s %-5s %-9s %3d %3d %9.4f %9.4f %8.4f %8.4f %8.4f %8.4f %8.4f %8.5f %9.2f %8.4f %8.4f\n",
              config.state.c_str(), config.method.c_str(), config.scheme.c_str(), config.every, config.threads,
              row.wall + row.output,
              row.cpu, row.gravity, row.build, row.search, row.forces, row.kick, row.output,
              row.contacts_per_particle, rest, fresh);
  std::printf("# %s %s %d threads: snapshot write %.3f s every %llu steps, diagnostics row %.4f s every %llu steps\n",
              config.state.c_str(), config.method.c_str(), config.threads, snap_s,
              static_cast<unsigned long long>(output_every), diag_s,
              static_cast<unsigned long long>(scene.run.diagnostics_every_steps));
  // What a change that should not move a bit can be checked by, against the binary before it.
  const cairn::DissipatedEnergy lost = stepper.dissipated();
  std::printf("# %s %s %s %d threads: state digest %016llx, dissipated %.17g %.17g %.17g %.17g J\n",
              config.state.c_str(), config.method.c_str(), config.scheme.c_str(), config.threads,
              static_cast<unsigned long long>(cairn::testing::state_hash(p)), lost.normal_J,
              lost.tangential_J, lost.rolling_J, lost.twisting_J);
  std::fflush(stdout);
}

}  // namespace

int main(int argc, char** argv) {
  const Options o = parse_options(argc, argv);
  cairn::Scene scene;
  try {
    scene = cairn::parse_scene_file(o.scene_path);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "bench_step: %s\n", e.what());
    return 1;
  }
  if (!scene.cloud || !scene.contacts || !scene.gravity) {
    std::fprintf(stderr, "bench_step: %s needs [cloud], [gravity] and [contacts]\n", o.scene_path.c_str());
    return 1;
  }
  if (o.near_reach >= 0.0) scene.gravity->near_reach = o.near_reach;
  if (o.mu >= 0.0) scene.contacts->mu_s = scene.contacts->mu_r = scene.contacts->mu_t = o.mu;
  cairn::CloudParams cloud = *scene.cloud;
  if (o.n_override > 0) cloud.n_particles = static_cast<std::uint64_t>(o.n_override);
  const cairn::CloudSetup setup = cairn::make_cloud(cloud, scene.run.seed, cairn::units::G_SI);
  const double r = setup.particle_radius_m;
  const double tree_theta = o.theta >= 0 ? o.theta : scene.gravity->theta;
  const double fmm_th = o.fmm_theta >= 0 ? o.fmm_theta : tree_theta;
  const std::string tmp_dir = (std::filesystem::temp_directory_path() / "cairn_bench_step").string();
  std::filesystem::create_directories(tmp_dir);

  std::printf("# bench_step: scene=%s N=%zu steps=%d (after one warm-up step) tree theta=%.2f fmm theta=%.2f "
              "mu_s=%g mu_r=%g mu_t=%g\n",
              o.scene_path.c_str(), setup.particles.size(), o.steps, tree_theta, fmm_th, scene.contacts->mu_s,
              scene.contacts->mu_r, scene.contacts->mu_t);
  std::printf("# seconds per step; output = one snapshot / output interval + one diagnostics row / "
              "diagnostics interval; cpu = process CPU time (all threads)\n");
  std::printf("%-9s %-5s %-9s %3s %3s %9s %9s %8s %8s %8s %8s %8s %8s %9s %8s %8s\n", "state", "grav", "scheme", "k", "thr", "wall_s",
              "cpu_s", "gravity", "tree", "search", "c_force", "kick", "output", "contacts", "rest", "fresh");

  for (const std::string& state : o.states) {
    cairn::Particles start = setup.particles;
    if (state == "collapsed") {
      collapse(start, r);
      if (o.shuffle) shuffle_order(start);
    }
    else if (state != "sparse") {
      std::fprintf(stderr, "bench_step: unknown state %s\n", state.c_str());
      return 2;
    }
    const cairn::ContactModel model = cairn::make_contact_model(*scene.contacts, start);
    // One step for every scheme: the scene's (its dt check), so the rows compare cost per step.
    const double dt = cairn::choose_timestep_s(*scene.contacts, model, scene.run.dt_s);
    std::vector<std::string> schemes = o.schemes;
    if (schemes.empty()) schemes = {model.scheme == cairn::ContactScheme::pkdgrav ? "pkdgrav" : "trapezoid"};
    for (const std::string& scheme : schemes) {
      if (scheme != "trapezoid" && scheme != "pkdgrav") {
        std::fprintf(stderr, "bench_step: unknown scheme %s (trapezoid or pkdgrav)\n", scheme.c_str());
        return 2;
      }
      cairn::ContactModel m = model;
      m.scheme = scheme == "pkdgrav" ? cairn::ContactScheme::pkdgrav : cairn::ContactScheme::trapezoid;
      for (const std::string& method : o.methods)
        for (int every : o.everys)
          for (int t : o.threads)
            bench_one({state, method, scheme, method == "fmm" ? fmm_th : tree_theta, every, t}, start, scene, m,
                      dt, o.steps, tmp_dir);
    }
  }
  std::filesystem::remove_all(tmp_dir);
  return 0;
}
