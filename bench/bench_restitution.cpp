// Accuracy against cost of the contact integration: head-on restitution,
// contact time and peak overlap, and no-slip tangential restitution, against
// steps per collision (5, 10, 20, 50, and the paper's dt = 4.7 s with
// k_n = 1e11 kg/s^2, m = 4.19e13 kg, r = 2.15 km). Targets: damped-oscillator
// closed forms (integrator/SSDEM.md). Usage: bench_restitution
#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>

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
Result collide(double m, double r, double k, double eps_n, double eps_t, double v_n, double h,
               double phase = 0.5) {
  ContactModel model = simple_model(k, eps_n, 1.0e6, eps_t);
  Particles p = head_on_pair(m, m, r, r, v_n, Vec3(0, 0.2 * v_n, 0));
  p.position_m[1].x() += phase * v_n * h;
  KdkLoop loop(p, model, h);
  const double ut0 = contact_velocity(loop.p).y();
  loop.initial_forces();
  auto gap = [&] { return (loop.p.position_m[1] - loop.p.position_m[0]).norm() - 2.0 * r; };
  double t = 0, g_prev = gap(), t_in = -1, t_out = -1;
  Result out;
  for (int s = 0; s < 100000; ++s) {
    loop.advance();
    ++out.steps_taken;
    t += h;
    const double g = gap();
    out.max_overlap = std::max(out.max_overlap, -g);
    if (g_prev >= 0 && g < 0 && t_in < 0) t_in = t - h * g / (g - g_prev);
    if (g_prev < 0 && g >= 0 && t_in >= 0) {
      t_out = t - h * g / (g - g_prev);
      loop.advance();
      break;
    }
    g_prev = g;
  }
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

}  // namespace

int main() {
  const double m = 4.19e13, r = 2150.0, k = 1.0e11, paper_dt = 4.7, v_n = 1.0;
  const double mu = 0.5 * m;
  std::printf("paper particle: m = %.3g kg, r = %.4g m, k_n = %.3g kg/s^2, mu = m/2\n", m, r, k);
  std::printf("%6s %6s %9s %9s | %10s %10s %10s %10s %10s | %9s %9s\n", "eps_n", "eps_t",
              "steps/col", "dt_s", "err_eps_n", "worst|err|", "err_tau", "err_x_max", "err_eps_t",
              "steps", "cpu_us");
  for (double eps : {0.2, 0.5, 0.8, 1.0}) {
    const double eps_t = eps < 1.0 ? 0.5 : 1.0;
    const double tau = contact_time(k, mu, eps);
    const double paper_steps = tau / paper_dt;
    for (double steps : {5.0, 10.0, 20.0, 50.0, paper_steps}) {
      const double h = tau / steps;
      const std::clock_t c0 = std::clock();
      const Result res = collide(m, r, k, eps, eps_t, v_n, h);
      const double cpu_us = 1e6 * static_cast<double>(std::clock() - c0) / CLOCKS_PER_SEC;
      double worst = 0.0;  // over 8 entry phases: the exit-step error (SSDEM.md sec. 5)
      for (int q = 0; q < 8; ++q) {
        const Result rq = collide(m, r, k, eps, eps_t, v_n, h, q / 8.0);
        worst = std::max(worst, std::abs(rq.restitution / eps - 1.0));
      }
      std::printf("%6.2f %6.2f %9.2f %9.3f | %+10.4f %10.4f %+10.4f %+10.4f %+10.4f | %9d %9.1f%s\n",
                  eps, eps_t, steps, h, res.restitution / eps - 1.0, worst,
                  res.contact_time / tau - 1.0,
                  res.max_overlap / peak_overlap(k, mu, eps, v_n) - 1.0,
                  res.tangential - tangential_target(k, mu, eps, eps_t), res.steps_taken, cpu_us,
                  steps == paper_steps ? "  <- paper dt = 4.7 s" : "");
    }
  }
  std::printf("errors: relative for eps_n, tau, x_max; absolute for the tangential restitution "
              "(target from Schwartz et al. 2012 eq. 35). Row: entry phase 0.5 of a step; "
              "worst|err|: largest |eps_n error| over 8 entry phases. cpu_us: one collision.\n");
  return 0;
}
