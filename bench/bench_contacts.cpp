// Contact search + SSDEM forces for ~1e5 particles in a settled aggregate
// (a jittered simple-cubic packing: six overlapping neighbours each), with all
// frictions on and frictionless.
// Usage: bench_contacts [n_side=46] [steps=30] [friction|frictionless]
// Prints seconds per step (search, forces, total) and nanoseconds per contact.
#include <chrono>
#include <ctime>
#include <cstdio>
#include <cstdlib>
#include <random>
#include <string>
#include <vector>

#ifdef _OPENMP
#include <omp.h>
#endif

#include "integrator/contacts.hpp"

using namespace cairn;

namespace {

Particles packing(int n_side, double r, double overlap, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Particles p;
  const double spacing = 2.0 * r * (1.0 - 0.5 * overlap);
  std::uint64_t id = 0;
  for (int i = 0; i < n_side; ++i)
    for (int j = 0; j < n_side; ++j)
      for (int k = 0; k < n_side; ++k) {
        const Vec3 x = spacing * Vec3(i, j, k) + 0.002 * r * Vec3(u(rng), u(rng), u(rng));
        p.push_back(id++, 4.19e13, r, x, 1e-3 * Vec3(u(rng), u(rng), u(rng)),
                    1e-7 * Vec3(u(rng), u(rng), u(rng)));
      }
  return p;
}

struct Timing {
  double search_s = 0, forces_s = 0, total_s = 0, cpu_s = 0;  // wall per step; CPU (all threads)
  std::uint64_t contacts = 0;
};

Timing run(const Particles& p, const ContactParams& params, int steps) {
  const ContactModel model = make_contact_model(params, p);
  ContactSolver solver(model);
  const std::size_t n = p.size();
  std::vector<Vec3> acc(n, Vec3::Zero()), ang(n, Vec3::Zero());
  ContactStepStats stats;
  Timing t;
  const double dt = 4.7;
  // Two warm-up steps (allocations and first touch of the history buffers), then timed steps.
  for (int s = 0; s < 2; ++s)
    solver.add_forces(p, p.velocity_m_s, p.spin_rad_s, p.spin_rad_s, dt, s, acc, ang, stats);
  for (int s = 2; s < steps + 2; ++s) {
    const auto t0 = std::chrono::steady_clock::now();
    const std::clock_t c0 = std::clock();
    solver.add_forces(p, p.velocity_m_s, p.spin_rad_s, p.spin_rad_s, dt, s, acc, ang, stats);
    const std::clock_t c1 = std::clock();
    const auto t1 = std::chrono::steady_clock::now();
    t.cpu_s += static_cast<double>(c1 - c0) / CLOCKS_PER_SEC;
    t.total_s += std::chrono::duration<double>(t1 - t0).count();
    t.search_s += stats.search_s;
    t.forces_s += stats.forces_s;
    t.contacts = stats.n_contacts;
  }
  t.total_s /= steps;
  t.cpu_s /= steps;
  t.search_s /= steps;
  t.forces_s /= steps;
  return t;
}

}  // namespace

int main(int argc, char** argv) {
  const int n_side = argc > 1 ? std::atoi(argv[1]) : 46;
  const int steps = argc > 2 ? std::atoi(argv[2]) : 30;
  const std::string only = argc > 3 ? argv[3] : "";  // "friction" or "frictionless" to run one
  const Particles p = packing(n_side, 2150.0, 0.02, 1);
  int threads = 1;
#ifdef _OPENMP
  threads = omp_get_max_threads();
#endif
  double load = 0.0;
  if (std::FILE* f = std::fopen("/proc/loadavg", "r")) {
    if (std::fscanf(f, "%lf", &load) != 1) load = -1.0;
    std::fclose(f);
  }
  std::printf("particles %zu, threads %d, steps %d, load average %.2f\n", p.size(), threads, steps,
              load);
  ContactParams frictionless;
  frictionless.k_n = 1.0e11;
  frictionless.eps_n = 0.5;
  ContactParams friction = frictionless;
  friction.mu_s = 0.5;
  friction.mu_r = 0.2;
  friction.mu_t = 0.3;
  friction.eps_t = 0.5;
  for (auto [name, params] : {std::pair{"frictionless (mu = 0)", frictionless},
                              std::pair{"all frictions on     ", friction}}) {
    const bool is_friction = params.mu_s > 0.0;
    if ((only == "friction" && !is_friction) || (only == "frictionless" && is_friction)) continue;
    const Timing t = run(p, params, steps);
    std::printf("%s: contacts %lu (%.2f per particle), search %.4f s, forces %.4f s, "
                "total %.4f s per step (wall), %.1f ns per contact; CPU %.4f s per step\n",
                name, static_cast<unsigned long>(t.contacts),
                2.0 * static_cast<double>(t.contacts) / static_cast<double>(p.size()), t.search_s,
                t.forces_s, t.total_s, 1e9 * t.total_s / static_cast<double>(t.contacts), t.cpu_s);
  }
  return 0;
}
