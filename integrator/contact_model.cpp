// Contact constants from observables: damping from restitution, stiffness from
// a target overlap, collision time and the timestep rule. Derivations:
// integrator/SSDEM.md sections 2 and 6.
#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <sstream>

#include "core/error.hpp"
#include "core/units.hpp"
#include "integrator/contact_search.hpp"
#include "integrator/contacts.hpp"

namespace cairn {

namespace {

constexpr double kPi = units::pi;

std::string format_value(double v) {
  std::ostringstream s;
  s.precision(6);
  s << v;
  return s.str();
}

// "[contacts] key = value: problem (allowed ...)".
void require(bool ok, const std::string& key, double value, const std::string& allowed) {
  if (!ok)
    throw SceneError("[contacts] " + key + " = " + format_value(value) + ": out of range (allowed " +
                     allowed + ")");
}

double reduced_mass(double a, double b) { return a * b / (a + b); }

}  // namespace

// SSDEM.md eq. (2.3): zeta = gamma / omega_0 = -ln e / sqrt(pi^2 + ln^2 e); e -> 0 is critical.
double damping_ratio(double eps) {
  if (eps <= 0.0) return 1.0;
  if (eps >= 1.0) return 0.0;
  const double l = std::log(eps);
  return -l / std::sqrt(kPi * kPi + l * l);
}

// Schwartz et al. 2012 eq. 15: C = -2 ln e sqrt(k mu / (pi^2 + ln^2 e)) = 2 zeta sqrt(k mu).
double damping_per_sqrt_kg(double k, double eps) { return 2.0 * damping_ratio(eps) * std::sqrt(k); }

// SSDEM.md eq. (2.5): tau = pi / omega_1 = sqrt(mu/k) sqrt(pi^2 + ln^2 e).
double collision_time_s(double k, double mu, double eps) {
  if (eps <= 0.0) return std::numeric_limits<double>::infinity();
  const double l = std::log(std::min(eps, 1.0));
  return std::sqrt(mu / k) * std::sqrt(kPi * kPi + l * l);
}

// SSDEM.md eq. (2.6): x_max = (v/omega_0) exp(-(zeta/sqrt(1-zeta^2)) atan(sqrt(1-zeta^2)/zeta)).
double max_overlap_m(double k, double mu, double eps, double v) {
  const double omega0 = std::sqrt(k / mu);
  const double zeta = damping_ratio(eps);
  if (zeta <= 0.0) return v / omega0;
  if (zeta >= 1.0) return v / omega0 * std::exp(-1.0);  // critical: x = v t e^{-omega0 t}
  const double q = std::sqrt(1.0 - zeta * zeta);
  return v / omega0 * std::exp(-(zeta / q) * std::atan(q / zeta));
}

// Inverse of eq. 15: e = exp(-pi zeta / sqrt(1 - zeta^2)), zeta = C / (2 sqrt(k mu)).
double restitution_from_damping(double k, double mu, double c) {
  const double zeta = c / (2.0 * std::sqrt(k * mu));
  if (zeta >= 1.0) return 0.0;
  return std::exp(-kPi * zeta / std::sqrt(1.0 - zeta * zeta));
}

// SSDEM.md sec. 5.3: the fastest spring of a pair of reduced mass mu, omega_max^2 =
// max(k_n/mu, 3.5 k_t/mu [mu_s > 0], 2.5 beta^2 k_n/mu [mu_r > 0], 5 beta^2 k_t/mu
// [mu_t mu_s > 0]) (upper bounds over radii: l^2/I <= 2.5/m, (beta R*)^2/I <= 2.5 beta^2/m).
double fastest_contact_frequency_rad_s(const ContactModel& m, double mu_kg) {
  double w2 = m.k_n / mu_kg;
  if (m.mu_s > 0.0) w2 = std::max(w2, 3.5 * m.k_t / mu_kg);
  if (m.mu_r > 0.0) w2 = std::max(w2, 2.5 * m.beta * m.beta * m.k_n / mu_kg);
  if (m.mu_t > 0.0 && m.mu_s > 0.0) w2 = std::max(w2, 5.0 * m.beta * m.beta * m.k_t / mu_kg);
  return std::sqrt(w2);
}

// SSDEM.md sec. 5.3: the trapezoid scheme is stable for every mode of a network of
// factor nu iff (omega h)^2 nu <= 4, for any damping: h_max = 2 / (omega_max sqrt(nu)).
double stable_step_s(const ContactModel& m, double mu_kg, double network_factor) {
  return 2.0 / (fastest_contact_frequency_rad_s(m, mu_kg) * std::sqrt(network_factor));
}

ContactModel make_contact_model(const ContactParams& params, const Particles& particles) {
  require(params.eps_n >= 0.0 && params.eps_n <= 1.0, "eps_n", params.eps_n, "[0, 1]");
  require(params.eps_t >= 0.0 && params.eps_t <= 1.0, "eps_t", params.eps_t, "[0, 1]");
  require(params.mu_s >= 0.0 && std::isfinite(params.mu_s), "mu_s", params.mu_s, ">= 0");
  require(params.mu_r >= 0.0 && std::isfinite(params.mu_r), "mu_r", params.mu_r, ">= 0");
  require(params.mu_t >= 0.0 && std::isfinite(params.mu_t), "mu_t", params.mu_t, ">= 0");
  require(params.beta > 0.0 && std::isfinite(params.beta), "beta", params.beta, "> 0");
  require(params.k_t_over_k_n > 0.0 && std::isfinite(params.k_t_over_k_n), "k_t_over_k_n",
          params.k_t_over_k_n, "> 0");
  require(params.steps_per_collision > 0.0 && std::isfinite(params.steps_per_collision),
          "steps_per_collision", params.steps_per_collision, "> 0");
  require(params.min_steps_per_collision >= 0.0, "min_steps_per_collision",
          params.min_steps_per_collision, ">= 0");
  require(params.overlap_warn_fraction > 0.0 && params.overlap_warn_fraction <= 1.0,
          "overlap_warn_fraction", params.overlap_warn_fraction, "(0, 1]");
  require(params.overlap_stop_fraction > 0.0 && params.overlap_stop_fraction <= 1.0,
          "overlap_stop_fraction", params.overlap_stop_fraction, "(0, 1]");

  ContactModel m;
  m.eps_n = params.eps_n;
  m.eps_t = params.eps_t;
  m.mu_s = params.mu_s;
  m.mu_r = params.mu_r;
  m.mu_t = params.mu_t;
  m.beta = params.beta;
  m.slip_rule = params.slip_rule;
  m.scheme = params.scheme;
  m.overlap_warn_fraction = params.overlap_warn_fraction;
  m.overlap_stop_fraction = params.overlap_stop_fraction;

  const std::size_t n = particles.size();
  if (params.k_n && params.max_overlap)
    throw SceneError("[contacts] k_n and max_overlap are both given: give one (k_n = " +
                     format_value(*params.k_n) + ", max_overlap = " +
                     format_value(*params.max_overlap) + ")");
  if (params.k_n) {
    require(*params.k_n > 0.0 && std::isfinite(*params.k_n), "k_n", *params.k_n, "> 0");
    m.k_n = *params.k_n;
  } else if (params.max_overlap) {
    // The allowed range is the scene parser's (core/scene.cpp); here only what the
    // formula needs (a positive fraction).
    require(*params.max_overlap > 0.0 && std::isfinite(*params.max_overlap), "max_overlap",
            *params.max_overlap, "> 0, a fraction of the smaller radius");
    if (!params.reference_speed_m_s)
      throw SceneError("[contacts] max_overlap = " + format_value(*params.max_overlap) +
                       ": needs reference_speed_m_s (the head-on approach speed it applies to)");
    const double v0 = *params.reference_speed_m_s;
    require(v0 > 0.0 && std::isfinite(v0), "reference_speed_m_s", v0, "> 0");
    if (n < 2)
      throw SceneError("[contacts] max_overlap = " + format_value(*params.max_overlap) +
                       ": needs at least two particles to derive k_n");
    // x_max = v0 sqrt(mu/k) f(zeta) (eq. 2.6) and x_max <= max_overlap * min(r_a, r_b) give
    // k = max over pairs of mu (v0 f / (max_overlap r_min))^2: the pair maximising
    // mu / r_min^2. Sorting by radius (descending), each particle's worst partner among
    // those no smaller is the heaviest of them.
    std::vector<std::size_t> order(n);
    std::iota(order.begin(), order.end(), std::size_t{0});
    std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
      return particles.radius_m[a] > particles.radius_m[b];
    });
    double worst = 0.0, heaviest = particles.mass_kg[order[0]];
    for (std::size_t k = 1; k < n; ++k) {
      const std::size_t i = order[k];
      const double r = particles.radius_m[i];
      worst = std::max(worst, reduced_mass(particles.mass_kg[i], heaviest) / (r * r));
      heaviest = std::max(heaviest, particles.mass_kg[i]);
    }
    const double f = max_overlap_m(1.0, 1.0, m.eps_n, 1.0);  // x_max omega_0 / v0
    m.k_n = worst * std::pow(v0 * f / *params.max_overlap, 2);
  } else {
    throw SceneError("[contacts] needs k_n or max_overlap (with reference_speed_m_s)");
  }
  m.k_t = params.k_t_over_k_n * m.k_n;
  m.damping_n_per_sqrt_kg = damping_per_sqrt_kg(m.k_n, m.eps_n);
  m.damping_t_per_sqrt_kg = damping_per_sqrt_kg(m.k_t, m.eps_t);

  // Lightest pair: the two smallest masses (mu grows with either mass).
  if (n == 0) {
    m.collision_time_s = std::numeric_limits<double>::infinity();
    return m;
  }
  double m1 = std::numeric_limits<double>::infinity(), m2 = m1;
  for (double mass : particles.mass_kg) {
    if (mass < m1) {
      m2 = m1;
      m1 = mass;
    } else if (mass < m2) {
      m2 = mass;
    }
  }
  if (n == 1) m2 = m1;
  m.lightest_pair_reduced_mass_kg = reduced_mass(m1, m2);
  // Resolution time: ln eps_n clamped at -pi (zeta <= 1/sqrt 2), where tau stops
  // measuring how fast the contact moves (SSDEM.md sec. 6).
  const double eps_resolved = std::max(m.eps_n, std::exp(-kPi));
  m.collision_time_s = collision_time_s(m.k_n, m.lightest_pair_reduced_mass_kg, eps_resolved);
  if (m.scheme == ContactScheme::trapezoid)
    m.stable_step_s = stable_step_s(m, m.lightest_pair_reduced_mass_kg, kAssumedNetworkFactor);
  return m;
}

double steps_for_peak_overlap_within_one_percent(double eps_n) {
  if (eps_n >= 0.2) return 5.0;
  if (eps_n >= 0.1) return 6.0;
  if (eps_n >= 0.05) return 7.0;
  return eps_n >= 0.01 ? 8.0 : 9.0;
}

double choose_timestep_s(const ContactParams& params, const ContactModel& model,
                         const std::optional<double>& dt_s) {
  const double tau = model.collision_time_s;
  if (!dt_s) {
    if (!(tau > 0.0) || !std::isfinite(tau))
      throw SceneError("[run] dt_s = \"auto\": no finite contact collision time (tau = " +
                       format_value(tau) + " s); give dt_s");
  }
  const double dt = dt_s ? *dt_s : tau / params.steps_per_collision;
  if (!(dt > 0.0) || !std::isfinite(dt))
    throw SceneError("[run] dt_s = " + format_value(dt) + ": out of range (allowed > 0)");
  const double steps = tau / dt;
  if (steps < params.min_steps_per_collision && !params.accept_unresolved) {
    const double largest = tau / params.min_steps_per_collision;
    const std::string what =
        dt_s ? "[run] dt_s = " + format_value(dt)
             : "[contacts] steps_per_collision = " + format_value(params.steps_per_collision);
    throw SceneError(what + ": only " + format_value(steps) +
                     " steps per contact collision time (tau = " + format_value(tau) +
                     " s for the lightest pair), below min_steps_per_collision = " +
                     format_value(params.min_steps_per_collision) +
                     "; the largest stable dt is " + format_value(largest) +
                     " s (or set [contacts] accept_unresolved = true)");
  }
  if (model.scheme == ContactScheme::trapezoid && dt > model.stable_step_s &&
      !params.accept_unresolved) {
    const std::string what =
        dt_s ? "[run] dt_s = " + format_value(dt)
             : "[contacts] steps_per_collision = " + format_value(params.steps_per_collision);
    throw SceneError(what + ": above the stability bound of the contact springs, dt <= 2 / (omega_max "
                     "sqrt(" + format_value(kAssumedNetworkFactor) + ")) = " +
                     format_value(model.stable_step_s) + " s (omega_max = " +
                     format_value(fastest_contact_frequency_rad_s(model, model.lightest_pair_reduced_mass_kg)) +
                     " rad/s, the fastest of the normal, tangential (k_t_over_k_n), rolling and "
                     "twisting springs of the lightest pair, in a network of factor " +
                     format_value(kAssumedNetworkFactor) + "; integrator/SSDEM.md sec. 5.3); use dt_s <= " +
                     format_value(model.stable_step_s) + " s (or set [contacts] accept_unresolved = true)");
  }
  return dt;
}

namespace {

// "particles id a and id b (indices i, j) overlap by x m (f of the smaller radius)".
std::string describe_overlap(const Particles& p, std::uint32_t i, std::uint32_t j, double& fraction) {
  const double d = (p.position_m[j] - p.position_m[i]).norm();
  const double x = p.radius_m[i] + p.radius_m[j] - d;
  fraction = x / std::min(p.radius_m[i], p.radius_m[j]);
  return "particles id " + std::to_string(std::min(p.id[i], p.id[j])) + " and id " +
         std::to_string(std::max(p.id[i], p.id[j])) + " (indices " + std::to_string(i) + ", " +
         std::to_string(j) + ") overlap by " + format_value(x) + " m (" + format_value(fraction) +
         " of the smaller radius)";
}

}  // namespace

void check_no_overlaps(const Particles& p, const std::string& origin) {
  ContactSearchBuffers buffers;
  std::vector<IndexPair> pairs;
  find_overlapping_pairs(p.position_m, p.radius_m, buffers, pairs);
  if (pairs.empty()) return;
  double frac = 0.0;
  throw Error(origin + ": " + describe_overlap(p, pairs.front().first, pairs.front().second, frac) +
              " at the start; " + std::to_string(pairs.size()) +
              " overlapping pair(s) in all; initial overlaps are rejected (a settled state from an "
              "earlier run: set [contacts] initial_overlaps = \"accept\")");
}

InitialOverlaps check_initial_overlaps(const Particles& p, const ContactParams& params,
                                       const std::string& origin) {
  if (!params.accept_initial_overlaps) {
    check_no_overlaps(p, origin);
    return {};
  }
  ContactSearchBuffers buffers;
  std::vector<IndexPair> pairs;
  find_overlapping_pairs(p.position_m, p.radius_m, buffers, pairs);
  InitialOverlaps out;
  out.n_pairs = pairs.size();
  for (const auto& [i, j] : pairs) {
    double frac = 0.0;
    const std::string what = describe_overlap(p, i, j, frac);
    // The overlap stop applies from the start (the first force evaluation would stop there).
    if (!(frac <= params.overlap_stop_fraction))
      throw Error(origin + ": " + what + " at the start, past [contacts] overlap_stop_fraction = " +
                  format_value(params.overlap_stop_fraction) +
                  " (initial_overlaps = \"accept\" takes settled overlaps, not this)");
    if (frac > out.max_overlap_fraction) {
      out.max_overlap_fraction = frac;
      out.max_overlap_id_a = std::min(p.id[i], p.id[j]);
      out.max_overlap_id_b = std::max(p.id[i], p.id[j]);
    }
  }
  return out;
}

}  // namespace cairn
