#pragma once
// Kick-drift-kick leapfrog with a fixed step and predicted velocities and spins
// (ssdem.md B1, as pkdgrav's SSDEM): one step n -> n+1 is
//   opening kick  v_pred = v_n + h a_n, w_pred = w_n + h dw_n   (force-time guesses)
//                 v += h/2 a_n, w += h/2 dw_n                    (v_{n+1/2}, w_half)
//   drift         r += h v_{n+1/2}
//   forces at r_{n+1}: gravity (if on), Hill tides (if on), contacts (if on; with
//                 [contacts] scheme = "pkdgrav" they see v_pred, w_pred and w_half, with
//                 the default "trapezoid" the half-step v_{n+1/2} and w_half only)
//   closing kick  v += h/2 a_{n+1}, w += h/2 dw_{n+1}  (Coriolis implicit, tides.hpp)
// Spins are state and are kicked like velocities. The accelerations at the current
// time are kept, so a restart from them continues bit for bit.
// Multi-rate ([gravity] every_steps = k > 1, GravityOptions::every_steps): gravity on an
// outer step of k steps, from where step % k == 0 to where (step + 1) % k == 0, gravity at
// the new positions at its close; the k inner steps above take the fast forces (contacts,
// tides) and, with multirate = "spread" (default), the outer step's opening gravity a0 as a
// constant, closing with a kick K/2 (a1 - a0), K = k h; with "impulse" (r-RESPA) no gravity,
// and kicks K/2 a0 at the open and K/2 a1 at the close. The kept accelerations
// (integrator_state) are then the fast ones (spread: and a0); a restart recomputes gravity
// from the positions at an outer-step boundary. k = 1 is the scheme above, bit for bit. A run
// whose end (StepperOptions::end_step) is not on an outer boundary, or whose last step is
// shortened, closes its last outer step at the end, T its actual length: spread with
// T/2 (a1 - a0), impulse with (T - K/2) a1 (GRAVITY.md sec. 8).
#include <cstdint>
#include <optional>
#include <span>
#include <vector>

#include "core/particles.hpp"
#include "core/snapshot.hpp"
#include "integrator/contacts.hpp"
#include "integrator/gravity.hpp"
#include "integrator/gravity_near.hpp"

namespace cairn {

struct StepperOptions {
  double dt_s = 0.0;                              // fixed step h
  std::optional<GravityOptions> gravity;          // absent: no self-gravity, no tree
  std::optional<ContactModel> contacts;           // absent: no contact search
  std::optional<double> hill_frequency_rad_s;     // absent: isolated cloud (no tides)
  // Multi-rate: the step count at which the run ends (0: not known; outer steps then close
  // only at multiples of k) and the run's step h (0: dt_s), which sets the outer kicks also
  // in a stepper made for a shortened last step. The outer step that holds the run's last
  // step closes there, with the kick that makes its gravity impulse span its actual length.
  std::uint64_t end_step = 0;
  double main_dt_s = 0.0;
};

// Accumulated wall time per phase (s).
struct PhaseTimes {
  double kick_drift_s = 0.0;
  double tides_s = 0.0;
  double contact_search_s = 0.0;
  double contact_forces_s = 0.0;
  double near_gravity_s = 0.0;  // multi-rate: gravity's near part (gravity_near.hpp), both signs
};

// Energy the contacts dissipated since the run began (SSDEM.md sec. 8), per element.
struct DissipatedEnergy {
  double normal_J = 0.0, tangential_J = 0.0, rolling_J = 0.0, twisting_J = 0.0;
  double total_J() const { return normal_J + tangential_J + rolling_J + twisting_J; }
};

class Stepper {
 public:
  explicit Stepper(const StepperOptions& options);

  // Computes a_n and dw_n for the state in p at `step` (v_pred = v, w_pred = w_half = w).
  // With want_potential the gravitational potential at each particle is kept too.
  void compute_initial_accelerations(const Particles& p, std::uint64_t step, bool want_potential);

  // Restores a_n and dw_n from a snapshot (exact restart). Throws Error on a size mismatch.
  void set_accelerations(const IntegratorState& state, std::size_t n_particles);

  // Advances p from step `step` to step + 1. With want_potential the potential at
  // r_{n+1} is computed along with the forces.
  void advance(Particles& p, std::uint64_t step, bool want_potential);

  IntegratorState integrator_state() const;
  std::span<const Vec3> acceleration_m_s2() const { return acc_; }
  std::span<const Vec3> angular_acceleration_rad_s2() const { return ang_acc_; }
  // Specific gravitational potential (J/kg) at the last force evaluation that asked for
  // it; empty without gravity.
  std::span<const double> potential_J_kg() const { return potential_; }

  const StepperOptions& options() const { return options_; }
  const Gravity* gravity() const { return gravity_ ? &*gravity_ : nullptr; }
  ContactSolver* contacts() { return contacts_ ? &*contacts_ : nullptr; }
  const ContactSolver* contacts() const { return contacts_ ? &*contacts_ : nullptr; }
  const ContactStepStats& last_contact_stats() const { return contact_stats_; }
  // Tallied over every advance (not the initial force evaluation): the force at t_{n+1}
  // kicks over [t_{n+1/2}, t_{n+3/2}], so the energy dissipated by t_{n+1} (as the kinetic
  // energy at t_{n+1} sees it) is the tally with half the last step's share taken out.
  // Set on a resume from the last diagnostics row (so a resumed tally lacks half the share
  // of the resume step), or handed on to another stepper that continues this one.
  DissipatedEnergy dissipated() const;
  void set_dissipated(const DissipatedEnergy& d) { dissipated_ = d; last_step_ = {}; }
  // The largest contact overlap fraction over the steps since the last reset (every step,
  // unlike the sampled rows); reset_running_max_overlap starts a new window.
  double running_max_overlap_fraction() const { return running_max_overlap_; }
  // Returns the window's maximum and starts a new window (a diagnostics row's read).
  double take_running_max_overlap_fraction() const {
    const double v = running_max_overlap_;
    running_max_overlap_ = 0.0;
    return v;
  }
  const PhaseTimes& times() const { return times_; }

 private:
  // Non-Coriolis accelerations F and angular accelerations at the positions in p.
  void compute_forces(const Particles& p, std::span<const Vec3> v_pred, std::span<const Vec3> w_pred,
                      std::span<const Vec3> w_half, std::uint64_t step, bool want_potential);
  void compute_slow(const Particles& p, bool want_potential, std::vector<Vec3>& out);
  bool spread() const;  // multi-rate with multirate = spread

  StepperOptions options_;
  std::optional<Gravity> gravity_;
  std::optional<NearGravity> near_;  // multi-rate with near_reach > 0: gravity's near part
  std::optional<ContactSolver> contacts_;
  std::vector<Vec3> acc_, ang_acc_;        // a_n (Coriolis included), dw_n
  std::vector<Vec3> v_pred_, w_pred_, w_half_;
  std::vector<double> potential_;
  // Multi-rate state: gravity every gravity_every_ steps into acc_slow_ (spread: the
  // opening gravity a0 of the outer step under way; acc_scratch_ takes a1 at its close).
  int gravity_every_ = 1;
  bool gravity_due_ = false, slow_stale_ = true;
  std::vector<Vec3> acc_slow_, acc_scratch_;
  ContactStepStats contact_stats_;
  DissipatedEnergy dissipated_, last_step_;
  mutable double running_max_overlap_ = 0.0;  // a read-and-reset window (take_...)
  PhaseTimes times_;
};

}  // namespace cairn
