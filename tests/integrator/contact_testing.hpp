#pragma once
// Test helpers for the contact solver: a minimal KDK loop following the shared
// step sequence (spec ssdem.md B1) and closed forms of the damped oscillator,
// written here independently of integrator/contact_model.cpp.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <functional>
#include <random>
#include <span>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "core/particles.hpp"
#include "integrator/contacts.hpp"

namespace cairn::testing {

inline constexpr double kPi = 3.14159265358979323846;

// Adds an analytic external acceleration (e.g. a huge sphere's pull) to acc.
using ExternalField = std::function<void(const Particles&, std::span<Vec3>)>;

struct KdkLoop {
  Particles p;
  ContactSolver solver;
  ExternalField external;
  double h = 0.0;
  std::uint64_t step = 0;
  std::vector<Vec3> acc, ang_acc;
  ContactStepStats stats;
  std::vector<std::uint8_t> fixed;  // 1 = held in place (velocity and spin kept at zero)

  KdkLoop(Particles particles, const ContactModel& model, double dt, ExternalField ext = {})
      : p(std::move(particles)), solver(model), external(std::move(ext)), h(dt) {
    fixed.assign(p.size(), 0);
  }

  // Forces at the current positions with v_pred = v, w_pred = w_half = w.
  void initial_forces() {
    compute(p.velocity_m_s, p.spin_rad_s, p.spin_rad_s);
  }

  void compute(const std::vector<Vec3>& v_pred, const std::vector<Vec3>& w_pred,
               const std::vector<Vec3>& w_half) {
    acc.assign(p.size(), Vec3::Zero());
    ang_acc.assign(p.size(), Vec3::Zero());
    if (external) external(p, acc);
    solver.add_forces(p, v_pred, w_pred, w_half, h, step, acc, ang_acc, stats);
    for (std::size_t i = 0; i < p.size(); ++i)
      if (fixed[i]) {
        acc[i].setZero();
        ang_acc[i].setZero();
      }
  }

  // One step: opening kick, drift, predicted v and w, forces, closing kick.
  void advance() {
    const std::size_t n = p.size();
    std::vector<Vec3> v_pred(n), w_pred(n);
    for (std::size_t i = 0; i < n; ++i) {
      v_pred[i] = p.velocity_m_s[i] + h * acc[i];
      w_pred[i] = p.spin_rad_s[i] + h * ang_acc[i];
      p.velocity_m_s[i] += 0.5 * h * acc[i];
      p.spin_rad_s[i] += 0.5 * h * ang_acc[i];
    }
    const std::vector<Vec3> w_half = p.spin_rad_s;
    for (std::size_t i = 0; i < n; ++i) p.position_m[i] += h * p.velocity_m_s[i];
    solver.prepare_step(p, h);  // the trapezoid scheme's entries (SSDEM.md sec. 5.4)
    ++step;
    // The trapezoid scheme takes the half-step velocities and spins (SSDEM.md sec. 5).
    if (solver.model().scheme == ContactScheme::trapezoid)
      compute(p.velocity_m_s, w_half, w_half);
    else
      compute(v_pred, w_pred, w_half);
    for (std::size_t i = 0; i < n; ++i) {
      p.velocity_m_s[i] += 0.5 * h * acc[i];
      p.spin_rad_s[i] += 0.5 * h * ang_acc[i];
    }
  }
};

// A restart of `a`: a fresh solver given a's contact history, at a's step and state.
inline KdkLoop restarted(const KdkLoop& a) {
  KdkLoop b(a.p, a.solver.model(), a.h, a.external);
  b.step = a.step;
  b.acc = a.acc;
  b.ang_acc = a.ang_acc;
  b.solver.set_history(a.solver.history());
  return b;
}

// What differs, to the bit, between two loops' states: positions, velocities, spins and
// every stored spring; empty when nothing does (for the restart tests).
inline std::string bit_differences(const KdkLoop& a, const KdkLoop& b) {
  std::string out;
  auto check = [&](bool same, const char* what) {
    if (!same) out += std::string(out.empty() ? "" : ", ") + what;
  };
  check(a.p.position_m == b.p.position_m, "positions");
  check(a.p.velocity_m_s == b.p.velocity_m_s, "velocities");
  check(a.p.spin_rad_s == b.p.spin_rad_s, "spins");
  const ContactHistory ha = a.solver.history(), hb = b.solver.history();
  check(ha.id_a == hb.id_a && ha.id_b == hb.id_b, "contact pairs");
  check(ha.shear_m == hb.shear_m, "tangential springs");
  check(ha.roll_rad == hb.roll_rad, "rolling springs");
  check(ha.twist_rad == hb.twist_rad, "twisting springs");
  check(ha.normal_prev == hb.normal_prev, "normals");
  return out;
}

// Damped linear oscillator (mass mu, spring k, restitution eps), independent forms.
// FNV-1a over the bytes of positions, velocities and spins: equal states, equal digests.
inline std::uint64_t state_hash(const Particles& p) {
  std::uint64_t h = 1469598103934665603ULL;
  const auto eat = [&](const std::vector<Vec3>& v) {
    for (const Vec3& x : v)
      for (int c = 0; c < 3; ++c) {
        unsigned char b[8];
        const double d = x[c];
        std::memcpy(b, &d, 8);
        for (unsigned char byte : b) h = (h ^ byte) * 1099511628211ULL;
      }
  };
  eat(p.position_m);
  eat(p.velocity_m_s);
  eat(p.spin_rad_s);
  return h;
}

inline double zeta_of(double eps) {
  if (eps <= 0.0) return 1.0;
  const double l = std::log(eps);
  return -l / std::sqrt(kPi * kPi + l * l);
}
inline double contact_time(double k, double mu, double eps) {
  const double omega0 = std::sqrt(k / mu);
  return kPi / (omega0 * std::sqrt(1.0 - zeta_of(eps) * zeta_of(eps)));
}
inline double peak_overlap(double k, double mu, double eps, double v0) {
  const double omega0 = std::sqrt(k / mu);
  const double z = zeta_of(eps);
  if (z == 0.0) return v0 / omega0;
  const double w1 = omega0 * std::sqrt(1.0 - z * z), gamma = z * omega0;
  const double t_peak = std::atan2(w1, gamma) / w1;  // x' = 0
  return v0 / w1 * std::exp(-gamma * t_peak) * std::sin(w1 * t_peak);
}

// Two spheres on the x axis approaching head-on at relative speed v0, touching at t = 0.
inline Particles head_on_pair(double m1, double m2, double r1, double r2, double v0,
                              const Vec3& tangential = Vec3::Zero()) {
  Particles p;
  const double gap = 1e-9 * (r1 + r2);
  const double total = m1 + m2;
  const Vec3 v_rel = Vec3(-v0, 0.0, 0.0) + tangential;  // v2 - v1
  p.push_back(1, m1, r1, Vec3(0, 0, 0), -v_rel * (m2 / total));
  p.push_back(2, m2, r2, Vec3(r1 + r2 + gap, 0, 0), v_rel * (m1 / total));
  return p;
}

inline ContactModel simple_model(double k_n, double eps_n, double mu_s = 0.0, double eps_t = 1.0,
                                 double mu_r = 0.0, double mu_t = 0.0, double beta = 0.5,
                                 ContactScheme scheme = ContactScheme::trapezoid) {
  ContactModel m;
  m.scheme = scheme;
  m.k_n = k_n;
  m.k_t = 2.0 / 7.0 * k_n;
  m.eps_n = eps_n;
  m.eps_t = eps_t;
  m.mu_s = mu_s;
  m.mu_r = mu_r;
  m.mu_t = mu_t;
  m.beta = beta;
  // C = 2 zeta sqrt(k mu) (Schwartz et al. 2012 eq. 15 rewritten).
  m.damping_n_per_sqrt_kg = 2.0 * zeta_of(eps_n) * std::sqrt(m.k_n);
  m.damping_t_per_sqrt_kg = 2.0 * zeta_of(eps_t) * std::sqrt(m.k_t);
  return m;
}

inline Vec3 total_momentum(const Particles& p) {
  Vec3 s = Vec3::Zero();
  for (std::size_t i = 0; i < p.size(); ++i) s += p.mass_kg[i] * p.velocity_m_s[i];
  return s;
}
// Orbital plus spin angular momentum about the origin, I = (2/5) m r^2.
inline Vec3 total_angular_momentum(const Particles& p) {
  Vec3 s = Vec3::Zero();
  for (std::size_t i = 0; i < p.size(); ++i)
    s += p.mass_kg[i] * p.position_m[i].cross(p.velocity_m_s[i]) +
         0.4 * p.mass_kg[i] * p.radius_m[i] * p.radius_m[i] * p.spin_rad_s[i];
  return s;
}
inline double kinetic_energy(const Particles& p) {
  double e = 0.0;
  for (std::size_t i = 0; i < p.size(); ++i)
    e += 0.5 * p.mass_kg[i] * p.velocity_m_s[i].squaredNorm() +
         0.2 * p.mass_kg[i] * p.radius_m[i] * p.radius_m[i] * p.spin_rad_s[i].squaredNorm();
  return e;
}

// A jittered cubic lattice of n^3 spheres of radius ~r, neighbours overlapping
// by about `overlap` (fraction of r), random velocities and spins.
inline Particles lattice_clump(int n_side, double r, double overlap, double speed, double spin,
                               std::uint64_t seed, double radius_spread = 0.0) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Particles p;
  const double spacing = 2.0 * r * (1.0 - 0.5 * overlap);
  std::uint64_t id = 100;
  for (int i = 0; i < n_side; ++i)
    for (int j = 0; j < n_side; ++j)
      for (int k = 0; k < n_side; ++k) {
        const double ri = r * (1.0 + radius_spread * u(rng));
        const Vec3 x = spacing * Vec3(i, j, k) + 0.02 * r * Vec3(u(rng), u(rng), u(rng));
        const Vec3 v = speed * Vec3(u(rng), u(rng), u(rng));
        const Vec3 w = spin * Vec3(u(rng), u(rng), u(rng));
        // Shuffled ids so that p/n orientation differs from index order.
        id = id * 6364136223846793005ULL + 1442695040888963407ULL;
        p.push_back(id >> 20, 1000.0 * ri * ri * ri, ri, x, v, w);
      }
  return p;
}

// The largest value of the cubic through y[0..3] at s = 0, 1, 2, 3 over 0 <= s <= 3 (Newton's
// forward differences; its derivative b + 2 c s + 3 d s^2 is zero at the interior extrema).
inline double cubic_peak(const double* y) {
  const double d1 = y[1] - y[0], d2 = y[2] - 2.0 * y[1] + y[0], d3 = y[3] - 3.0 * y[2] + 3.0 * y[1] - y[0];
  const double b = d1 - 0.5 * d2 + d3 / 3.0, c = 0.5 * (d2 - d3), d = d3 / 6.0;
  const auto p = [&](double s) { return y[0] + s * (b + s * (c + s * d)); };
  double best = std::max(y[0], y[3]);
  const auto consider = [&](double s) {
    if (s > 0.0 && s < 3.0) best = std::max(best, p(s));
  };
  if (std::abs(d) < 1e-14 * (std::abs(b) + std::abs(c))) {
    if (c != 0.0) consider(-b / (2.0 * c));
  } else {
    const double disc = c * c - 3.0 * b * d;
    if (disc >= 0.0) {
      consider((-c + std::sqrt(disc)) / (3.0 * d));
      consider((-c - std::sqrt(disc)) / (3.0 * d));
    }
  }
  return best;
}

// The peak overlap from the samples of one contact (overlaps > 0 at consecutive steps): the
// cubic through the largest sample, its two neighbours and the next one on the side of the
// larger neighbour, kept inside the contact. A cubic, not a parabola: through exact samples
// of the critically damped overlap t e^-t at 10 steps per collision the parabola through
// the three largest is off by up to 1.5 % (the curve is skewed about its peak), this cubic
// by at most 0.3 % (measured over 16 entry phases).
inline double sampled_peak(const std::vector<double>& x) {
  if (x.empty()) return 0.0;
  const std::size_t n = x.size();
  const std::size_t top = static_cast<std::size_t>(std::max_element(x.begin(), x.end()) - x.begin());
  if (n < 4) return x[top];
  std::size_t first = top >= 1 ? top - 1 : 0;
  if (top >= 2 && top + 1 < n && x[top - 1] > x[top + 1]) first = top - 2;
  first = std::min(first, n - 4);
  return cubic_peak(&x[first]);
}

}  // namespace cairn::testing
