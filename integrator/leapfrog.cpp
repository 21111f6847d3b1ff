#include "integrator/leapfrog.hpp"

#include <algorithm>
#include <chrono>
#include <string>

#include "core/error.hpp"
#include "integrator/tides.hpp"

namespace cairn {

namespace {
// Below this many particles the element-wise loops run serially (thread start-up
// costs more than the work); either way every element gets the same operations.
constexpr std::ptrdiff_t kMinParallelParticles = 4096;
double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}
}  // namespace

Stepper::Stepper(const StepperOptions& options) : options_(options) {
  if (!(options_.dt_s > 0.0)) throw Error("leapfrog: the step must be positive");
  if (options_.gravity) {
    gravity_.emplace(*options_.gravity);
    gravity_every_ = options_.gravity->every_steps;
    if (gravity_every_ > 1 && options_.gravity->near_reach > 0.0)
      near_.emplace(options_.gravity->G, options_.gravity->near_reach, options_.gravity->near_taper);
  }
  if (options_.contacts) contacts_.emplace(*options_.contacts);
}

void Stepper::compute_forces(const Particles& p, std::span<const Vec3> v_pred,
                             std::span<const Vec3> w_pred, std::span<const Vec3> w_half,
                             std::uint64_t step, bool want_potential) {
  const std::size_t n = p.size();
  acc_.resize(n);
  ang_acc_.assign(n, Vec3::Zero());
  if (gravity_ && gravity_every_ > 1) {
    // Multi-rate (leapfrog.hpp): acc_ holds the fast forces only; gravity goes to
    // acc_slow_ when this force time closes an outer step (spread: to acc_scratch_, the
    // closing kick needs the outer step's opening gravity as well).
    if (gravity_due_)
      compute_slow(p, want_potential, spread() ? acc_scratch_ : acc_slow_);
    else if (want_potential)
      compute_slow(p, true, acc_scratch_);
    acc_.assign(n, Vec3::Zero());
    if (near_) {  // the near part of gravity, every step (gravity_near.hpp)
      const auto t0 = std::chrono::steady_clock::now();
      near_->add(p, 1.0, acc_);
      times_.near_gravity_s += seconds_since(t0);
    }
  } else if (gravity_) {
    if (want_potential) potential_.resize(n);
    // Gravity::compute overwrites acc_ (gravity.hpp).
    gravity_->compute(p.position_m, p.mass_kg, p.radius_m, acc_,
                      want_potential ? std::span<double>(potential_) : std::span<double>());
  } else {
    acc_.assign(n, Vec3::Zero());
    potential_.clear();
  }
  if (options_.hill_frequency_rad_s) {
    const auto t0 = std::chrono::steady_clock::now();
    add_hill_tidal_acceleration(*options_.hill_frequency_rad_s, p.position_m, acc_);
    times_.tides_s += seconds_since(t0);
  }
  if (contacts_) {
    contact_stats_ = ContactStepStats{};
    contacts_->add_forces(p, v_pred, w_pred, w_half, options_.dt_s, step, acc_, ang_acc_,
                          contact_stats_);
    times_.contact_search_s += contact_stats_.search_s;
    times_.contact_forces_s += contact_stats_.forces_s;
  }
}

// Gravity at the positions in p into out (acc_slow_: it is then current).
void Stepper::compute_slow(const Particles& p, bool want_potential, std::vector<Vec3>& out) {
  const std::size_t n = p.size();
  if (want_potential) potential_.resize(n);
  out.resize(n);
  gravity_->compute(p.position_m, p.mass_kg, p.radius_m, out,
                    want_potential ? std::span<double>(potential_) : std::span<double>());
  if (near_) {  // the outer step's part: gravity less its near part
    const auto t0 = std::chrono::steady_clock::now();
    near_->add(p, -1.0, out);
    times_.near_gravity_s += seconds_since(t0);
  }
  if (&out == &acc_slow_) slow_stale_ = false;
}

bool Stepper::spread() const {
  return gravity_ && gravity_every_ > 1 && options_.gravity->multirate == MultirateScheme::spread;
}

void Stepper::compute_initial_accelerations(const Particles& p, std::uint64_t step,
                                            bool want_potential) {
  gravity_due_ = true;  // multi-rate: a_slow at the start as well
  // At the start the best force-time velocities are the current ones.
  compute_forces(p, p.velocity_m_s, p.spin_rad_s, p.spin_rad_s, step, want_potential);
  gravity_due_ = false;
  if (spread()) {
    std::swap(acc_slow_, acc_scratch_);  // the first outer step's opening gravity
    slow_stale_ = false;
  }
  if (options_.hill_frequency_rad_s) {
    const double omega = *options_.hill_frequency_rad_s;
    for (std::size_t i = 0; i < p.size(); ++i)
      acc_[i] += hill_coriolis_acceleration(omega, p.velocity_m_s[i]);
  }
}

void Stepper::set_accelerations(const IntegratorState& state, std::size_t n_particles) {
  if (state.acceleration_m_s2.size() != n_particles ||
      state.angular_acceleration_rad_s2.size() != n_particles)
    throw Error("restart: the /integrator accelerations have " +
                std::to_string(state.acceleration_m_s2.size()) + " entries for " +
                std::to_string(n_particles) + " particles");
  acc_ = state.acceleration_m_s2;
  ang_acc_ = state.angular_acceleration_rad_s2;
  // Multi-rate: the snapshot holds the fast accelerations; gravity at an outer-step
  // boundary is recomputed from the positions by the next advance (bit for bit the
  // evaluation the run made there: Gravity is a pure function of the positions). The spread
  // scheme also needs the open outer step's opening gravity, which the snapshot keeps.
  slow_stale_ = true;
  if (spread() && !state.slow_acceleration_m_s2.empty()) {
    if (state.slow_acceleration_m_s2.size() != n_particles)
      throw Error("restart: /integrator/slow_acceleration has " +
                  std::to_string(state.slow_acceleration_m_s2.size()) + " entries for " +
                  std::to_string(n_particles) + " particles");
    acc_slow_ = state.slow_acceleration_m_s2;
    slow_stale_ = false;
  }
}

// Kick-drift-kick (ssdem.md B1). Multi-rate (GRAVITY.md sec. 8), with K = k h and a0, a1 the
// gravity at the outer step's start and end:
//   impulse, the r-RESPA splitting of Tuckerman, Berne & Martyna (1992) J. Chem. Phys. 97,
//     1990: kick K/2 a0 ; k inner KDK steps of the fast forces (contacts, tides) ; kick K/2 a1;
//   spread: k inner KDK steps of the fast forces plus the constant a0 ; kick K/2 (a1 - a0).
// Both give the velocities the same gravity impulse K/2 (a0 + a1), and for gravity alone the
// same map; spread hands the contacts a smooth force instead of two kicks of K/2 a. Written per
// inner step n -> n+1: the outer step opens where n % k == 0 and closes where (n+1) % k == 0,
// so the run's outer steps are fixed by the step number (restarts at any n are exact). With
// k = 1 there is no outer kick: acc_ holds every force.
void Stepper::advance(Particles& p, std::uint64_t step, bool want_potential) {
  const bool multirate = gravity_ && gravity_every_ > 1;
  const bool spreads = spread();
  const std::ptrdiff_t n = static_cast<std::ptrdiff_t>(p.size());
  // compute_initial_accelerations or set_accelerations (which checks the size) came first.
  CAIRN_ASSERT(acc_.size() == p.size());
  const std::uint64_t k = multirate ? static_cast<std::uint64_t>(gravity_every_) : 1;
  const bool ends_run = multirate && options_.end_step > 0 && step + 1 == options_.end_step;
  const bool opens = multirate && step % k == 0, closes = multirate && ((step + 1) % k == 0 || ends_run);
  if (opens && (slow_stale_ || acc_slow_.size() != p.size())) compute_slow(p, false, acc_slow_);
  if (spreads && slow_stale_)
    throw Error("multi-rate restart at step " + std::to_string(step) + ", inside an outer step of every_steps = " +
                std::to_string(k) + ": multirate = \"spread\" needs the outer step's opening gravity "
                "(/integrator/slow_acceleration), which the state given does not have");
  const double h = options_.dt_s;
  const double half_h = 0.5 * h;
  // The outer kicks are K/2 with K = k h_main (also in a stepper for a shortened last step);
  // the run's last outer step closes with (T - K/2), T = its length: (steps before this
  // one since it opened) h_main + h (leapfrog.hpp). Spread closes with T/2 (a1 - a0), so its
  // outer step gives T/2 (a0 + a1) (the inner steps gave T a0).
  const double h_main = options_.main_dt_s > 0.0 ? options_.main_dt_s : h;
  const double half_K = 0.5 * h_main * static_cast<double>(k);
  const double outer_T = static_cast<double>(step % k) * h_main + h;
  const double close_K = !ends_run ? half_K : (spreads ? 0.5 * outer_T : outer_T - half_K);
  v_pred_.resize(p.size());
  w_pred_.resize(p.size());
  w_half_.resize(p.size());

  auto t0 = std::chrono::steady_clock::now();
  // Opening kick and drift (B1 steps 1-2), with the predicted velocity at the force time
  // (pkdgrav scheme): the opening gravity kick of this step, if any, plus the fast forces
  // over h. (Not the closing kick: it needs the previous a_slow, which a restart inside an
  // outer step does not have.) Element-wise, so the result does not depend on how the
  // loop is split over threads.
#pragma omp parallel for schedule(static) if (n > kMinParallelParticles)
  for (std::ptrdiff_t i = 0; i < n; ++i) {
    Vec3& v = p.velocity_m_s[i];
    Vec3& w = p.spin_rad_s[i];
    if (opens && !spreads) v += half_K * acc_slow_[i];  // impulse: outer opening kick K/2 a0
    const Vec3 a = spreads ? Vec3(acc_[i] + acc_slow_[i]) : acc_[i];  // spread: a_fast + a0
    v_pred_[i] = v + h * a;              // v_pred = v_n + h a_n
    w_pred_[i] = w + h * ang_acc_[i];    // w_pred = w_n + h dw_n
    v += half_h * a;                     // v_{n+1/2} (inner kick h/2 a)
    w += half_h * ang_acc_[i];           // w_{n+1/2}
    w_half_[i] = w;
    p.position_m[i] += h * v;            // r_{n+1} = r_n + h v_{n+1/2}
  }
  times_.kick_drift_s += seconds_since(t0);
  // Contacts begun on the drift, onto the path their force would have given them, before
  // any force sees the positions (SSDEM.md sec. 5.4).
  if (contacts_) contacts_->prepare_step(p, h);

  // The trapezoid contact scheme's dashpots and spring increments take the half-step
  // velocities and spins (integrator/SSDEM.md sec. 5); pkdgrav's the predicted ones.
  gravity_due_ = closes;
  if (options_.contacts && options_.contacts->scheme == ContactScheme::trapezoid)
    compute_forces(p, p.velocity_m_s, w_half_, w_half_, step, want_potential);
  else
    compute_forces(p, v_pred_, w_pred_, w_half_, step, want_potential);
  gravity_due_ = false;

  // The contact energy tally and the running peak overlap, at every (inner) step.
  if (contacts_) {
    last_step_ = DissipatedEnergy{contact_stats_.dissipated_normal_J,
                                  contact_stats_.dissipated_tangential_J,
                                  contact_stats_.dissipated_rolling_J,
                                  contact_stats_.dissipated_twisting_J};
    dissipated_.normal_J += contact_stats_.dissipated_normal_J;
    dissipated_.tangential_J += contact_stats_.dissipated_tangential_J;
    dissipated_.rolling_J += contact_stats_.dissipated_rolling_J;
    dissipated_.twisting_J += contact_stats_.dissipated_twisting_J;
    running_max_overlap_ = std::max(running_max_overlap_, contact_stats_.max_overlap_fraction);
  }

  t0 = std::chrono::steady_clock::now();
  // Closing kick (B1 step 4), with the outer closing kick K/2 a_slow where the outer step closes.
  if (options_.hill_frequency_rad_s) {
    const double omega = *options_.hill_frequency_rad_s;
#pragma omp parallel for schedule(static) if (n > kMinParallelParticles)
    for (std::ptrdiff_t i = 0; i < n; ++i) {
      Vec3& v = p.velocity_m_s[i];
      // v_{n+1} = v_{n+1/2} + h/2 (F_{n+1} + C v_{n+1}) [+ K/2 a_slow], solved exactly (tides.hpp).
      Vec3 b = v + half_h * acc_[i];
      if (spreads) {
        b += half_h * acc_slow_[i];
        if (closes) b += close_K * (acc_scratch_[i] - acc_slow_[i]);  // spread: K/2 (a1 - a0)
      } else if (closes) {
        b += close_K * acc_slow_[i];  // impulse: K/2 a1
      }
      v = solve_coriolis_half_kick(omega, h, b);
      acc_[i] += hill_coriolis_acceleration(omega, v);  // a_{n+1} = F + C v_{n+1}
      p.spin_rad_s[i] += half_h * ang_acc_[i];
    }
  } else {
#pragma omp parallel for schedule(static) if (n > kMinParallelParticles)
    for (std::ptrdiff_t i = 0; i < n; ++i) {
      Vec3& v = p.velocity_m_s[i];
      v += half_h * acc_[i];
      if (spreads) {
        v += half_h * acc_slow_[i];
        if (closes) v += close_K * (acc_scratch_[i] - acc_slow_[i]);  // spread: K/2 (a1 - a0)
      } else if (closes) {
        v += close_K * acc_slow_[i];  // impulse: K/2 a1
      }
      p.spin_rad_s[i] += half_h * ang_acc_[i];
    }
  }
  if (spreads && closes) std::swap(acc_slow_, acc_scratch_);  // a1 opens the next outer step
  times_.kick_drift_s += seconds_since(t0);
}

DissipatedEnergy Stepper::dissipated() const {
  return DissipatedEnergy{dissipated_.normal_J - 0.5 * last_step_.normal_J,
                          dissipated_.tangential_J - 0.5 * last_step_.tangential_J,
                          dissipated_.rolling_J - 0.5 * last_step_.rolling_J,
                          dissipated_.twisting_J - 0.5 * last_step_.twisting_J};
}

IntegratorState Stepper::integrator_state() const {
  IntegratorState s;
  s.acceleration_m_s2 = acc_;
  s.angular_acceleration_rad_s2 = ang_acc_;
  if (gravity_) s.every_steps = static_cast<std::uint64_t>(gravity_every_);
  if (spread() && !slow_stale_) s.slow_acceleration_m_s2 = acc_slow_;
  return s;
}

}  // namespace cairn
