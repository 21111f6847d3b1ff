#pragma once
// Conservation diagnostics of a particle state and the run's diagnostics.csv rows.
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "core/particles.hpp"

namespace cairn {

struct Diagnostics {
  double time_s = 0.0;
  std::uint64_t step = 0;
  double wall_s = 0.0;
  double kinetic_J = 0.0;             // sum 1/2 m v^2 (translation)
  double spin_J = 0.0;                // sum 1/2 I w^2, I = 2/5 m r^2
  double potential_J = 0.0;           // 1/2 sum m phi (+ tidal potential with tides on)
  double total_J = 0.0;               // kinetic + spin + potential (Jacobi integral with tides)
  Vec3 momentum_kg_m_s = Vec3::Zero();
  Vec3 angular_momentum_kg_m2_s = Vec3::Zero();  // about the origin: orbital + spin
  std::uint64_t n_contacts = 0;
  double max_overlap_fraction = 0.0;
  double momentum_scale_kg_m_s = 0.0;           // sum m |v|: scale for momentum errors
  double angular_momentum_scale_kg_m2_s = 0.0;  // sum m |r x v| + I |w|
  // Contacts (integrator/SSDEM.md sec. 8): energy held by the contact springs, energy
  // dissipated since the run began (dashpots and sliders, per element and in all), and the
  // largest overlap fraction over every step since the previous row. total_J + contact
  // elastic + dissipated is conserved up to the integration error.
  double contact_elastic_J = 0.0;
  double dissipated_normal_J = 0.0, dissipated_tangential_J = 0.0;
  double dissipated_rolling_J = 0.0, dissipated_twisting_J = 0.0;
  double dissipated_J = 0.0;
  double running_max_overlap_fraction = 0.0;
};

// Energies and momenta of p. potential_J_kg is the specific gravitational potential
// per particle (empty: no self-gravity). With hill_frequency_rad_s the tidal
// potential is added, so total_J is the Jacobi integral of the rotating frame.
// Serial sums in index order: bitwise independent of the thread count.
Diagnostics compute_diagnostics(const Particles& p, std::span<const double> potential_J_kg,
                                std::optional<double> hill_frequency_rad_s);

// The CSV header: the fixed contract columns first (time_s,step,wall_s,kinetic_J, ...,
// n_contacts,max_overlap_fraction), then the two scale columns, then the contact energy
// columns (contact_elastic_J, dissipated_{normal,tangential,rolling,twisting}_J,
// dissipated_J, running_max_overlap_fraction).
std::string diagnostics_csv_header();
std::string diagnostics_csv_row(const Diagnostics& d);
// Parses one row written by diagnostics_csv_row. Throws Error on a malformed row.
Diagnostics parse_diagnostics_csv_row(const std::string& line);

// Relative conservation errors of `now` against `start`.
struct ConservationErrors {
  double energy = 0.0;            // |E - E0| / |E0|
  double momentum = 0.0;          // |P - P0| / (sum m |v|) at the start
  double angular_momentum = 0.0;  // |L - L0| / |L0| (or the scale when L0 = 0)
  double momentum_abs_kg_m_s = 0.0;          // |P - P0|
  double angular_momentum_abs_kg_m2_s = 0.0;  // |L - L0|
  // |(E + elastic + dissipated) - (the same at the start)| / max(|E0|, dissipated): the
  // integration error of a dissipative run.
  double energy_with_dissipation = 0.0;
};
ConservationErrors conservation_errors(const Diagnostics& start, const Diagnostics& now);

}  // namespace cairn
