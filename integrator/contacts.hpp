#pragma once
// SSDEM contact physics (Schwartz, Richardson & Michel 2012; rolling and twisting
// per Zhang et al. 2017): contact search, spring-dashpot-slider forces and
// torques with per-contact history, stiffness and timestep from observables.
// Equations, derivations and conventions: integrator/SSDEM.md.
#include <cstdint>
#include <limits>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "core/particles.hpp"
#include "core/scene.hpp"
#include "core/snapshot.hpp"

namespace cairn {

// Constants derived once from the [contacts] section and the particle set.
struct ContactModel {
  double k_n = 0.0, k_t = 0.0;       // kg/s^2
  double eps_n = 0.5, eps_t = 1.0;
  double mu_s = 0.0, mu_r = 0.0, mu_t = 0.0, beta = 0.5;
  SlipRule slip_rule = SlipRule::pkdgrav;
  ContactScheme scheme = ContactScheme::trapezoid;
  // tau = sqrt(mu/k_n) sqrt(pi^2 + ln^2 eps_n) for the lightest pair; for
  // eps_n < exp(-pi) (nearly critical damping, where tau diverges) ln eps_n is
  // clamped at -pi, i.e. tau = sqrt(2) pi sqrt(mu/k_n): the resolution time.
  double collision_time_s = 0.0;
  double overlap_warn_fraction = 0.15, overlap_stop_fraction = 0.5;
  // Derived: C = damping_n_per_sqrt_kg * sqrt(mu) (kg/s), same for t (SSDEM.md sec. 2).
  double damping_n_per_sqrt_kg = 0.0, damping_t_per_sqrt_kg = 0.0;
  double lightest_pair_reduced_mass_kg = 0.0;
  // Largest step the scheme's stability bound allows for the lightest pair in a network
  // of factor kAssumedNetworkFactor (SSDEM.md sec. 6; trapezoid scheme only, else inf).
  double stable_step_s = std::numeric_limits<double>::infinity();
  // The contact-local order (SSDEM.md sec. 5.7): two slots more than this many apart count
  // as far (records ~1 MB apart). Not a scene key: tests lower it so that small scenes take
  // the Morton order too.
  std::int64_t local_order_reach = 4096;
  // No history needed: no tangential (mu_s) and no rolling (mu_r) resistance; twisting
  // needs mu_s too (its cap is mu_t L mu_s N), so mu_t alone stores nothing.
  bool frictionless() const { return mu_s == 0.0 && mu_r == 0.0; }
};

// Network factor the dt check assumes for the trapezoid scheme (SSDEM.md sec. 5.3): the
// largest row-sum bound kappa = sqrt(mu) sum_i q_i/m_i of a contact, (z_i + z_j)/2 for
// equal spheres of coordinations z_i, z_j; 12 = the kissing number (an equal sphere
// touches at most 12 others at small overlaps). The solver reports the largest kappa met.
inline constexpr double kAssumedNetworkFactor = 12.0;

// Number of 0.01-wide overlap-fraction bins before the overflow bin.
inline constexpr std::size_t kOverlapHistogramBins = 50;

// Damped linear oscillator closed forms (SSDEM.md sec. 2). eps in [0, 1].
double damping_ratio(double eps);                                  // zeta = -ln e / sqrt(pi^2 + ln^2 e)
double damping_per_sqrt_kg(double k_kg_s2, double eps);            // C / sqrt(mu)
double collision_time_s(double k_kg_s2, double mu_kg, double eps); // pi / omega_1 (inf at eps = 0)
double max_overlap_m(double k_kg_s2, double mu_kg, double eps, double speed_m_s);
// Inverse of damping_per_sqrt_kg: the restitution a dashpot C gives the pair.
double restitution_from_damping(double k_kg_s2, double mu_kg, double c_kg_s);

// SSDEM.md sec. 5.3: the fastest spring frequency of a pair of reduced mass mu (normal,
// and tangential, rolling, twisting when on), and the trapezoid scheme's stability
// bound 2 / (omega_max sqrt(network_factor)).
double fastest_contact_frequency_rad_s(const ContactModel& m, double mu_kg);
double stable_step_s(const ContactModel& m, double mu_kg, double network_factor);

// Derives k_n (directly or from max_overlap at reference_speed_m_s), k_t and the
// collision time of the lightest pair. Throws SceneError on impossible input.
ContactModel make_contact_model(const ContactParams& params, const Particles& particles);

// The step to use: dt_s if given, else tau / steps_per_collision. Throws
// SceneError when tau/dt < min_steps_per_collision unless accept_unresolved;
// the message names the largest stable dt.
double choose_timestep_s(const ContactParams& params, const ContactModel& model,
                         const std::optional<double>& dt_s);

// Steps per resolution time (collision_time_s / dt) from which the trapezoid scheme keeps
// the peak overlap of a collision within 1 % of the oscillator's for this eps_n, measured
// over every entry phase (SSDEM.md sec. 5.4, ContactStiffAccuracy.PeakOverlapWithinOne-
// PercentAtTenSteps): 5 for eps_n >= 0.2, 6 from 0.1, 7 from 0.05, 8 from 0.01, 9 below;
// all below the dt check's default floor (min_steps_per_collision = 10). A run with fewer
// is told so at its start.
double steps_for_peak_overlap_within_one_percent(double eps_n);

// Throws cairn::Error naming the first overlapping pair (by id, in (i, j)
// index order) and `origin`; the stepper rejects initial overlaps with it.
void check_no_overlaps(const Particles& p, const std::string& origin);

// The overlaps of a start state (SSDEM.md sec. 10). params.accept_initial_overlaps false:
// check_no_overlaps. True: throws cairn::Error only for an overlap past
// params.overlap_stop_fraction (naming the pair, its overlap and `origin`). Returns the
// number of overlapping pairs and the largest overlap.
struct InitialOverlaps {
  std::size_t n_pairs = 0;
  double max_overlap_fraction = 0.0;  // overlap / smaller radius
  std::uint64_t max_overlap_id_a = 0, max_overlap_id_b = 0;
};
InitialOverlaps check_initial_overlaps(const Particles& p, const ContactParams& params,
                                       const std::string& origin);

// Per-step diagnostics of the contact network (overwritten by add_forces).
struct ContactStepStats {
  std::uint64_t n_contacts = 0;
  double max_overlap_fraction = 0.0;      // overlap / smaller radius
  std::uint64_t max_overlap_id_a = 0, max_overlap_id_b = 0;
  std::vector<std::uint64_t> overlap_histogram;  // bins of overlap fraction, 0.01 wide, last = overflow
  std::uint64_t n_past_warn = 0;          // contacts past overlap_warn_fraction
  std::uint64_t n_sliding = 0;            // contacts whose tangential slider is active
  double max_network_factor = 0.0;        // largest kappa this step (trapezoid scheme; else 0)
  bool local_order = false;               // worked on Morton-ordered copies (SSDEM.md sec. 5.7)
  // Energy (SSDEM.md sec. 8): dissipated this step by the dashpots and sliders of each kind
  // (with the springs of contacts that ended), and held by all springs after the step.
  double dissipated_normal_J = 0.0, dissipated_tangential_J = 0.0;
  double dissipated_rolling_J = 0.0, dissipated_twisting_J = 0.0;
  double elastic_J = 0.0;
  // Tunnelling guard: the largest h |v - v_cm| / r over the particles and its id (a pair
  // closing this fast moves by twice this fraction of a radius per step).
  double max_step_fraction = 0.0;
  std::uint64_t max_step_id = 0;
  double search_s = 0.0, forces_s = 0.0;  // wall time
};

// Keeps the contact history between steps (keyed by the ordered id pair).
class ContactSolver {
 public:
  ContactSolver(const ContactModel& model);
  ~ContactSolver();
  ContactSolver(ContactSolver&&) noexcept;
  ContactSolver& operator=(ContactSolver&&) noexcept;

  // Adds contact accelerations and angular accelerations to acc/ang_acc for the
  // positions in `p` (the force time), using predicted velocities and spins for
  // the dashpots and the half-step spins to carry the springs with the contact
  // frame. dt is the step. Throws cairn::Error when an overlap passes
  // overlap_stop_fraction (naming the pair and `step`).
  void add_forces(const Particles& p, std::span<const Vec3> v_pred, std::span<const Vec3> w_pred,
                  std::span<const Vec3> w_half, double dt, std::uint64_t step,
                  std::span<Vec3> acc, std::span<Vec3> ang_acc, ContactStepStats& stats);

  // Trapezoid scheme, between the drift and the force evaluation (gravity included): a
  // contact that began on the drift had no force on it there, so its chord ran deeper
  // than the contact force would have let it (by ~ gamma v0 d^2; near critical damping
  // past the oscillator's own peak). This finds the overlapping pairs and moves each such
  // pair apart onto the damped oscillator's path at its age d, along the normal about its
  // centre of mass, keeping its momentum and orbital angular momentum (SSDEM.md sec. 5.4);
  // the next add_forces takes these pairs and the path's area. Without it add_forces lumps
  // the entry into the impulse instead (prescribed kinematics, the first force evaluation).
  // The pkdgrav scheme: does nothing.
  void prepare_step(Particles& p, double dt);

  const ContactModel& model() const;
  ContactHistory history() const;            // sorted by (id_a, id_b)
  void set_history(const ContactHistory& h); // for restart

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace cairn
