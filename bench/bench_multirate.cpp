// What multi-rate stepping ([gravity] every_steps = k, integrator/GRAVITY.md sec. 8)
// costs in accuracy, at k = 1, 2, 5, 10, 20, 50, each against k = 1 in the same run:
//   kepler     two point masses, e = 0.3, h = P / 2000, 10 orbits: largest |dE/E| and the
//              position error after 10 orbits (/ a)
//   collapse   a cold uniform sphere of 1000 fluffy spheres (gravity only, direct sum,
//              h = t_ff / 2000): median radius at t = 0.8 t_ff against the homologous
//              solution (Binney & Tremaine 2.38-2.39)
//   bounce     two paper spheres (4.19e13 kg, 2.15 km, k_n = 1e11, eps_n = 0.5, h = 4.7 s)
//              approaching at v0 from 4.6 r under their own gravity: relative speed out / in
//              crossing 2 r (contact), compared with the gravity-free contact value
//   pile       200 paper spheres touching on an fcc lattice, frictionless, eps_n = 0.5,
//              3000 steps of 4.7 s: kinetic energy left / peak, largest overlap / r
// Usage: bench_multirate [--k K]... [--multirate spread|impulse]   Results: bench/RESULTS.md ("Multi-rate stepping").
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#ifdef _OPENMP
#include <omp.h>
#endif

#include "bench/timing.hpp"
#include "core/particles.hpp"
#include "core/scene.hpp"
#include "core/units.hpp"
#include "integrator/contacts.hpp"
#include "integrator/initial_conditions.hpp"
#include "integrator/leapfrog.hpp"

namespace {

using cairn::Vec3;
constexpr double G = cairn::units::G_SI;
constexpr double pi = cairn::units::pi;

using cairn::bench::now_s;

cairn::MultirateScheme g_scheme = cairn::GravityParams{}.multirate;  // --multirate

cairn::GravityOptions direct(int k) {
  cairn::GravityOptions g;
  g.direct = true;
  g.every_steps = k;
  g.multirate = g_scheme;
  return g;
}

struct Kepler {
  double energy_err, position_err, cpu;
};

Kepler kepler(int k) {
  const double m1 = 1.0e20, m2 = 3.0e19, a = 1.0e6, e = 0.3, mu = G * (m1 + m2);
  const double rp = a * (1 - e), vp = std::sqrt(mu * (1 + e) / rp), mt = m1 + m2;
  const double period = 2 * pi * std::sqrt(a * a * a / mu);
  cairn::Particles p;
  p.push_back(0, m1, 1.0, Vec3(-m2 / mt * rp, 0, 0), Vec3(0, -m2 / mt * vp, 0));
  p.push_back(1, m2, 1.0, Vec3(m1 / mt * rp, 0, 0), Vec3(0, m1 / mt * vp, 0));
  const cairn::Particles start = p;
  auto energy = [&] {
    const double r = (p.position_m[1] - p.position_m[0]).norm();
    return 0.5 * m1 * p.velocity_m_s[0].squaredNorm() + 0.5 * m2 * p.velocity_m_s[1].squaredNorm() - G * m1 * m2 / r;
  };
  cairn::StepperOptions so;
  const int per_orbit = 2000, orbits = 10;
  so.dt_s = period / per_orbit;
  so.gravity = direct(k);
  cairn::Stepper s(so);
  s.compute_initial_accelerations(p, 0, false);
  const double e0 = energy();
  double worst = 0;
  const double t0 = now_s();
  for (int n = 0; n < per_orbit * orbits; ++n) {
    s.advance(p, static_cast<std::uint64_t>(n), false);
    if ((n + 1) % k == 0) worst = std::max(worst, std::abs(energy() / e0 - 1));  // outer boundaries
  }
  const Vec3 rel = p.position_m[1] - p.position_m[0], rel0 = start.position_m[1] - start.position_m[0];
  return {worst, (rel - rel0).norm() / a, now_s() - t0};
}

double collapse(int k, double* cpu) {
  cairn::CloudParams c;
  c.n_particles = 1000;
  c.f_rotation = 0.0;
  c.particle_density_kg_m3 = 10.0;  // fluffy: resolved close encounters (test_collapse.cpp)
  const cairn::CloudSetup cloud = cairn::make_cloud(c, 5, G);
  cairn::Particles p = cloud.particles;
  const double rho = c.mass_kg / (4.0 / 3.0 * pi * std::pow(cloud.info.radius_m, 3));
  const double t_ff = std::sqrt(3 * pi / (32 * G * rho));
  auto median_r = [&] {
    std::vector<double> r;
    for (const Vec3& x : p.position_m) r.push_back(x.norm());
    std::nth_element(r.begin(), r.begin() + static_cast<std::ptrdiff_t>(r.size() / 2), r.end());
    return r[r.size() / 2];
  };
  const double r0 = median_r();
  cairn::StepperOptions so;
  const int steps = 1600;  // to 0.8 t_ff
  so.dt_s = t_ff / 2000;
  so.gravity = direct(k);
  cairn::Stepper s(so);
  s.compute_initial_accelerations(p, 0, false);
  const double t0 = now_s();
  for (int n = 0; n < steps; ++n) s.advance(p, static_cast<std::uint64_t>(n), false);
  *cpu = now_s() - t0;
  // Homologous scale at t = 0.8 t_ff: solve t/t_ff = (2/pi)(eta + sin eta cos eta), scale = cos^2 eta.
  double lo = 0, hi = pi / 2;
  for (int it = 0; it < 200; ++it) {
    const double mid = 0.5 * (lo + hi);
    ((2 / pi) * (mid + std::sin(mid) * std::cos(mid)) < 0.8 ? lo : hi) = mid;
  }
  const double scale = std::cos(lo) * std::cos(lo);
  return median_r() / r0 / scale - 1;
}

cairn::ContactModel paper_contacts(const cairn::Particles& p) {
  cairn::ContactParams cp;
  cp.k_n = 1.0e11;
  cp.eps_n = 0.5;
  cp.eps_t = 1.0;
  cp.min_steps_per_collision = 9.0;
  return cairn::make_contact_model(cp, p);
}

// Relative speed out / in crossing 2 r (gravity on); the same with G = 0.
double bounce(int k, double v0, bool gravity) {
  const double m = 4.19e13, r = 2150.0, d0 = 4.6 * r;
  cairn::Particles p;
  p.push_back(1, m, r, Vec3(-d0 / 2, 0, 0), Vec3(v0 / 2, 0, 0));
  p.push_back(2, m, r, Vec3(d0 / 2, 0, 0), Vec3(-v0 / 2, 0, 0));
  cairn::StepperOptions so;
  so.dt_s = 4.7;
  cairn::GravityOptions g = direct(k);
  if (!gravity) g.G = 1e-300;
  so.gravity = g;
  so.contacts = paper_contacts(p);
  cairn::Stepper s(so);
  s.compute_initial_accelerations(p, 0, false);
  double v_in = -1;
  bool touched = false;
  for (std::uint64_t n = 0; n < 200000; ++n) {
    const double before = p.position_m[1].x() - p.position_m[0].x();
    const double vrel_before = p.velocity_m_s[1].x() - p.velocity_m_s[0].x();
    s.advance(p, n, false);
    const double after = p.position_m[1].x() - p.position_m[0].x();
    const double vrel = p.velocity_m_s[1].x() - p.velocity_m_s[0].x();
    // Restitution at the contact's boundary: relative speed crossing 2 r, in and out.
    const double probe = 2.0 * r;
    if (!touched && before >= probe && after < probe) {
      const double f = (before - probe) / (before - after);
      v_in = -(vrel_before + f * (vrel - vrel_before));
      touched = true;
    }
    if (touched && before <= probe && after > probe) {
      const double f = (probe - before) / (after - before);
      return (vrel_before + f * (vrel - vrel_before)) / v_in;
    }
  }
  return std::nan("");  // stayed bound (no exit within the run)
}

struct Pile {
  double ke_ratio, max_overlap, cpu;
};

Pile pile(int k) {
  const double m = 4.19e13, r = 2150.0, d = 2.0 * r * (1.0 + 1e-6);
  std::vector<Vec3> sites;
  for (int i = -6; i <= 6; ++i)
    for (int j = -6; j <= 6; ++j)
      for (int l = -6; l <= 6; ++l)
        if ((i + j + l) % 2 == 0) sites.push_back(d / std::sqrt(2.0) * Vec3(i, j, l));
  const Vec3 off(0.31 * r, 0.17 * r, 0.05 * r);
  std::sort(sites.begin(), sites.end(),
            [&](const Vec3& a, const Vec3& b) { return (a - off).squaredNorm() < (b - off).squaredNorm(); });
  cairn::Particles p;
  for (std::size_t i = 0; i < 200; ++i) p.push_back(i + 1, m, r, sites[i], Vec3::Zero());
  cairn::StepperOptions so;
  so.dt_s = 4.7;
  so.gravity = direct(k);
  so.contacts = paper_contacts(p);
  cairn::Stepper s(so);
  s.compute_initial_accelerations(p, 0, false);
  auto ke = [&] {
    double e = 0;
    for (std::size_t i = 0; i < p.size(); ++i) e += 0.5 * m * p.velocity_m_s[i].squaredNorm();
    return e;
  };
  double peak = 0, max_ov = 0;
  const double t0 = now_s();
  const int steps = 3000;
  double last = 0;
  for (int n = 0; n < steps; ++n) {
    s.advance(p, static_cast<std::uint64_t>(n), false);
    peak = std::max(peak, ke());
    max_ov = std::max(max_ov, s.last_contact_stats().max_overlap_fraction);
    if (n >= steps - 100) last = std::max(last, ke());  // the last 100 steps, whole outer steps
  }
  return {last / peak, max_ov, now_s() - t0};
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<int> ks;
  for (int a = 1; a < argc; ++a) {
    const std::string arg = argv[a];
    if (arg == "--k" && a + 1 < argc) ks.push_back(std::atoi(argv[++a]));
    else if (arg == "--multirate" && a + 1 < argc && (std::string(argv[a + 1]) == "spread" ||
                                                       std::string(argv[a + 1]) == "impulse"))
      g_scheme = std::string(argv[++a]) == "spread" ? cairn::MultirateScheme::spread : cairn::MultirateScheme::impulse;
    else {
      std::fprintf(stderr, "bench_multirate: unknown argument %s\n", arg.c_str());
      return 2;
    }
  }
  if (ks.empty()) ks = {1, 2, 5, 10, 20, 50};
#ifdef _OPENMP
  omp_set_num_threads(1);
#endif
  const double b_free_slow = bounce(1, 0.1, false), b_free_fast = bounce(1, 3.0, false);
  std::printf("# bench_multirate, multirate = %s\n", g_scheme == cairn::MultirateScheme::spread ? "spread" : "impulse");
  std::printf("# bench_multirate; bounce without gravity (contact alone): eps(v0 = 0.1 m/s) = %.4f, eps(v0 = 3 m/s) = %.4f\n",
              b_free_slow, b_free_fast);
  std::printf("%4s | %10s %10s %8s | %10s %8s | %10s %10s | %10s %8s %8s\n", "k", "kep_dE/E", "kep_dx/a",
              "kep_s", "coll_err", "coll_s", "eps_v0.1", "eps_v3", "pile_KE", "pile_ov", "pile_s");
  for (int k : ks) {
    const Kepler kp = kepler(k);
    double coll_s = 0;
    const double coll = collapse(k, &coll_s);
    const double b1 = bounce(k, 0.1, true), b2 = bounce(k, 3.0, true);
    const Pile pl = pile(k);
    std::printf("%4d | %10.3e %10.3e %8.3f | %+10.3e %8.3f | %10.4f %10.4f | %10.3e %8.4f %8.3f\n", k,
                kp.energy_err, kp.position_err, kp.cpu, coll, coll_s, b1, b2, pl.ke_ratio, pl.max_overlap, pl.cpu);
    std::fflush(stdout);
  }
  return 0;
}
