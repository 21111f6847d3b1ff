#pragma once
// Run-time guards of a contact run (issue 11; integrator/SSDEM.md sec. 9): tunnelling
// (particles moving a large fraction of their radius per step), an energy watchdog
// (E + contact elastic + dissipated should never rise), and the warnings an
// accept_unresolved run owes. Each message is one line naming the particle or key and the
// step. With strict, a trip stops the run (cairn::Error).
#include <cstdint>
#include <iosfwd>
#include <optional>
#include <string>

#include "core/scene.hpp"
#include "integrator/contacts.hpp"
#include "integrator/diagnostics.hpp"

namespace cairn {

// A particle moving more than this fraction of its radius per step (relative to the
// centre of mass) can close on another by twice that: past the overlap stop, or through it.
inline constexpr double kTunnelStepFraction = 0.5;
// The watchdog trips when E + elastic + dissipated exceeds its start by this fraction of
// max(|E0|, E_kinetic+spin at the start, dissipated so far).
inline constexpr double kEnergyWatchdogTolerance = 1e-2;
// Guard warnings: at most one line per this many steps per kind.
inline constexpr std::uint64_t kGuardWarningEverySteps = 1000;

class ContactGuards {
 public:
  // params: the scene's [contacts] (nullptr without contacts: the guards do nothing);
  // gravity: the scene's [gravity] (nullptr without gravity), for the watchdog's message
  // when multi-rate gravity is the likely source (GRAVITY.md sec. 8).
  ContactGuards(const ContactParams* params, bool strict, const GravityParams* gravity = nullptr);

  // Before the first step: the accept_unresolved warning, and the tunnelling check of the
  // initial state (refused with a SceneError unless accept_unresolved).
  void start(const ContactStepStats& initial, double dt_s, std::ostream& log);
  // After every step.
  void check_step(const ContactStepStats& stats, std::uint64_t step, std::ostream& log);
  // At every diagnostics row, against the run's first row.
  void check_row(const Diagnostics& first, const Diagnostics& row, std::ostream& log);

  std::uint64_t n_warnings() const { return n_warnings_; }

 private:
  void trip(const std::string& message, std::uint64_t step, std::ostream& log);
  bool on_ = false, strict_ = false, accept_unresolved_ = false;
  std::uint64_t gravity_every_steps_ = 1;
  std::optional<std::uint64_t> last_tunnel_warning_, last_energy_warning_;
  std::uint64_t n_warnings_ = 0;
};

}  // namespace cairn
