// Accuracy against cost of the two contact integration schemes ([contacts] scheme =
// "trapezoid", the default, and "pkdgrav"): head-on restitution (at entry phase 0.5 and
// the worst over 16 entry phases), contact time and peak overlap (the cubic through four
// samples around the largest, sampled_peak), no-slip tangential restitution, and the
// kinetic energy left in a self-gravitating frictional 27-sphere pile after 40 collision
// times, against steps per
// collision (5, 10, 20, 50, and the paper's dt = 4.7 s with k_n = 1e11 kg/s^2,
// m = 4.19e13 kg, r = 2.15 km); then the cost per step of each scheme on a 1000-sphere
// frictional clump. Targets: damped-oscillator closed forms (integrator/SSDEM.md).
// Usage: bench_restitution [--cost-only] [--repeats N]
//   The cost: the two schemes interleaved (ABAB, N repeats, default 9), each repeat a fresh
//   clump stepped 150 times after 20 warm-up steps; process CPU time and wall time per step,
//   medians and the spread of the per-repeat ratios. Run with OMP_NUM_THREADS=1.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <string>
#include <vector>

#include "integrator/contacts.hpp"
#include "tests/integrator/contact_testing.hpp"

using namespace cairn;
using namespace cairn::testing;

namespace {

struct Result {
  double restitution = 0, contact_time = 0, max_overlap = 0, tangential = 0;
  int steps_taken = 0;
};

Vec3 contact_velocity(const Particles& p) {
  const Vec3 n = (p.position_m[1] - p.position_m[0]).normalized();
  return p.velocity_m_s[1] - p.velocity_m_s[0] + p.radius_m[1] * n.cross(p.spin_rad_s[1]) +
         p.radius_m[0] * n.cross(p.spin_rad_s[0]);
}

// One oblique collision (v_t = 0.2 v_n, no slip) of two paper particles; the contact
// starts `phase` of a step after the first drift.
Result collide(ContactScheme scheme, double m, double r, double k, double eps_n, double eps_t,
               double v_n, double h, double phase = 0.5) {
  ContactModel model = simple_model(k, eps_n, 1.0e6, eps_t, 0.0, 0.0, 0.5, scheme);
  Particles p = head_on_pair(m, m, r, r, v_n, Vec3(0, 0.2 * v_n, 0));
  p.position_m[1].x() += phase * v_n * h;
  KdkLoop loop(p, model, h);
  const double ut0 = contact_velocity(loop.p).y();
  loop.initial_forces();
  auto gap = [&] { return (loop.p.position_m[1] - loop.p.position_m[0]).norm() - 2.0 * r; };
  double t = 0, g_prev = gap(), t_in = -1, t_out = -1;
  std::vector<double> overlaps;  // the samples of the contact
  Result out;
  for (int s = 0; s < 100000; ++s) {
    loop.advance();
    ++out.steps_taken;
    t += h;
    const double g = gap(), x = -g;
    if (x > 0) overlaps.push_back(x);
    if (g_prev >= 0 && g < 0 && t_in < 0) t_in = t - h * g / (g - g_prev);
    if (g_prev < 0 && g >= 0 && t_in >= 0) {
      t_out = t - h * g / (g - g_prev);
      loop.advance();
      break;
    }
    g_prev = g;
  }
  out.max_overlap = sampled_peak(overlaps);  // the cubic through four samples (contact_testing.hpp)
  const Vec3 n = (loop.p.position_m[1] - loop.p.position_m[0]).normalized();
  out.restitution = (loop.p.velocity_m_s[1] - loop.p.velocity_m_s[0]).dot(n) / v_n;  // separating
  out.contact_time = t_out - t_in;
  out.tangential = contact_velocity(loop.p).y() / ut0;
  return out;
}

double tangential_target(double k_n, double mu, double eps_n, double eps_t) {
  const double k_t = 2.0 / 7.0 * k_n, c_t = 2.0 * zeta_of(eps_t) * std::sqrt(k_t * mu);
  const double t = contact_time(k_n, mu, eps_n);
  const double w0 = std::sqrt(3.5 * k_t / mu), g = 1.75 * c_t / mu, w1 = std::sqrt(w0 * w0 - g * g);
  return std::exp(-g * t) * (std::cos(w1 * t) - g / w1 * std::sin(w1 * t));
}

// Kinetic energy (fraction of its peak) of a self-gravitating 3x3x3 frictional pile of
// paper particles (mu_s = 0.5, eps_t = eps_n) after 40 collision times from rest.
double pile_ke(ContactScheme scheme, double m, double r, double k, double eps, double steps) {
  const double G = 6.67430e-11;
  Particles p;
  for (int i = 0; i < 27; ++i)
    p.push_back(i + 1, m, r, 2.05 * r * Vec3(i % 3, (i / 3) % 3, i / 9) + 0.02 * r * Vec3(i % 2, i % 5 * 0.2, 0),
                Vec3::Zero());
  ContactModel model = simple_model(k, eps, 0.5, eps, 0.1, 0.1, 0.5, scheme);
  const double tau = contact_time(k, 0.5 * m, std::max(eps, std::exp(-kPi)));
  auto gravity = [&](const Particles& q, std::span<Vec3> acc) {
    for (std::size_t i = 0; i < q.size(); ++i)
      for (std::size_t j = i + 1; j < q.size(); ++j) {
        const Vec3 d = q.position_m[j] - q.position_m[i];
        const Vec3 f = G * d / std::pow(d.norm(), 3);
        acc[i] += q.mass_kg[j] * f;
        acc[j] -= q.mass_kg[i] * f;
      }
  };
  KdkLoop loop(p, model, tau / steps, gravity);
  loop.initial_forces();
  double peak = 0, ke = 0;
  // The pile needs ~30 collision times to collapse from its gaps; then 40 more.
  const int n_steps = static_cast<int>(std::ceil(70 * steps));
  for (int s = 0; s < n_steps; ++s) {
    loop.advance();
    ke = kinetic_energy(loop.p);
    peak = std::max(peak, ke);
  }
  return ke / peak;
}

// CPU and wall time per step (search + forces + KDK) on a 1000-sphere frictional clump
// (touching lattice), from a fresh clump after 20 warm-up steps.
struct Cost {
  double cpu_us = 0, wall_us = 0;
  std::uint64_t contacts = 0;
};
double cpu_seconds() {
  timespec t{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}
Cost cost_per_step(ContactScheme scheme, int n_steps) {
  Particles p = lattice_clump(10, 1.0, 0.02, 0.01, 0.01, 3);
  ContactModel model = simple_model(1.0e5, 0.5, 0.5, 0.5, 0.1, 0.1, 0.5, scheme);
  KdkLoop loop(p, model, 1e-3);
  loop.initial_forces();
  for (int s = 0; s < 20; ++s) loop.advance();  // warm up
  Cost c;
  c.contacts = loop.stats.n_contacts;
  const double cpu0 = cpu_seconds();
  const auto t0 = std::chrono::steady_clock::now();
  for (int s = 0; s < n_steps; ++s) loop.advance();
  c.wall_us = 1e6 * std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() / n_steps;
  c.cpu_us = 1e6 * (cpu_seconds() - cpu0) / n_steps;
  return c;
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

// The two schemes interleaved, trapezoid then pkdgrav in every repeat.
void print_cost(int repeats) {
  std::vector<double> cpu_t, cpu_p, wall_t, wall_p, ratio_cpu, ratio_wall;
  std::uint64_t contacts = 0;
  for (int r = 0; r < repeats; ++r) {
    const Cost a = cost_per_step(ContactScheme::trapezoid, 150);
    const Cost b = cost_per_step(ContactScheme::pkdgrav, 150);
    contacts = a.contacts;
    cpu_t.push_back(a.cpu_us);
    cpu_p.push_back(b.cpu_us);
    wall_t.push_back(a.wall_us);
    wall_p.push_back(b.wall_us);
    ratio_cpu.push_back(a.cpu_us / b.cpu_us);
    ratio_wall.push_back(a.wall_us / b.wall_us);
    std::printf("  repeat %d: trapezoid %.1f us cpu (%.1f wall), pkdgrav %.1f us cpu (%.1f wall), cpu ratio %.3f\n",
                r, a.cpu_us, a.wall_us, b.cpu_us, b.wall_us, a.cpu_us / b.cpu_us);
  }
  std::printf("cost per step, 1000-sphere frictional clump (%llu contacts; search + forces + KDK), %d "
              "interleaved repeats: median cpu trapezoid %.1f us, pkdgrav %.1f us; cpu ratio median %.3f "
              "(min %.3f, max %.3f); wall ratio median %.3f (min %.3f, max %.3f)\n",
              static_cast<unsigned long long>(contacts), repeats, median(cpu_t), median(cpu_p),
              median(ratio_cpu), *std::min_element(ratio_cpu.begin(), ratio_cpu.end()),
              *std::max_element(ratio_cpu.begin(), ratio_cpu.end()), median(ratio_wall),
              *std::min_element(ratio_wall.begin(), ratio_wall.end()),
              *std::max_element(ratio_wall.begin(), ratio_wall.end()));
}

}  // namespace

int main(int argc, char** argv) {
  bool cost_only = false;
  int repeats = 9;
  for (int a = 1; a < argc; ++a) {
    const std::string arg = argv[a];
    if (arg == "--cost-only") {
      cost_only = true;
    } else if (arg == "--repeats" && a + 1 < argc) {
      repeats = std::max(1, std::atoi(argv[++a]));
    } else {
      std::fprintf(stderr, "usage: bench_restitution [--cost-only] [--repeats N]\n");
      return 2;
    }
  }
  if (cost_only) {
    print_cost(repeats);
    return 0;
  }
  const double m = 4.19e13, r = 2150.0, k = 1.0e11, paper_dt = 4.7, v_n = 1.0;
  const double mu = 0.5 * m;
  std::printf("paper particle: m = %.3g kg, r = %.4g m, k_n = %.3g kg/s^2, mu = m/2\n", m, r, k);
  for (ContactScheme scheme : {ContactScheme::trapezoid, ContactScheme::pkdgrav}) {
    std::printf("\nscheme = %s\n", scheme == ContactScheme::pkdgrav ? "pkdgrav" : "trapezoid");
    std::printf("%6s %6s %9s %9s | %10s %10s %10s %10s %10s | %10s | %9s\n", "eps_n", "eps_t",
                "steps/col", "dt_s", "err_eps_n", "worst|err|", "err_tau", "err_x_max",
                "err_eps_t", "pile_KE", "cpu_us");
    for (double eps : {0.2, 0.5, 0.8, 1.0}) {
      const double eps_t = eps < 1.0 ? 0.5 : 1.0;
      const double tau = contact_time(k, mu, eps);
      const double paper_steps = tau / paper_dt;
      for (double steps : {5.0, 10.0, 20.0, 50.0, paper_steps}) {
        const double h = tau / steps;
        const std::clock_t c0 = std::clock();
        const Result res = collide(scheme, m, r, k, eps, eps_t, v_n, h);
        const double cpu_us = 1e6 * static_cast<double>(std::clock() - c0) / CLOCKS_PER_SEC;
        double worst = 0.0;  // over 16 entry phases
        for (int q = 0; q < 16; ++q) {
          const Result rq = collide(scheme, m, r, k, eps, eps_t, v_n, h, q / 16.0);
          worst = std::max(worst, std::abs(rq.restitution / eps - 1.0));
        }
        const double ke = eps < 1.0 ? pile_ke(scheme, m, r, k, eps, steps) : NAN;
        std::printf("%6.2f %6.2f %9.2f %9.3f | %+10.4f %10.4f %+10.4f %+10.4f %+10.4f | %10.2e | %9.1f%s\n",
                    eps, eps_t, steps, h, res.restitution / eps - 1.0, worst,
                    res.contact_time / tau - 1.0,
                    res.max_overlap / peak_overlap(k, mu, eps, v_n) - 1.0,
                    res.tangential - tangential_target(k, mu, eps, eps_t), ke, cpu_us,
                    steps == paper_steps ? "  <- paper dt = 4.7 s" : "");
      }
    }
  }
  std::printf("\nerrors: relative for eps_n, tau, x_max (cubic through four samples around the largest); absolute "
              "for the tangential restitution (target Schwartz et al. 2012 eq. 35). Row: entry "
              "phase 0.5; worst|err|: largest |eps_n error| over 16 entry phases. pile_KE: kinetic "
              "energy / peak of a self-gravitating 27-sphere pile (mu_s = 0.5, eps_t = eps_n) after "
              "70 collision times. cpu_us: one collision.\n");
  print_cost(repeats);
  return 0;
}
