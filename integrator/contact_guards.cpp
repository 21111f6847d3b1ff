// Run-time guards of a contact run (integrator/contact_guards.hpp; SSDEM.md sec. 9).
#include "integrator/contact_guards.hpp"

#include <algorithm>
#include <cmath>
#include <ostream>
#include <sstream>

#include "core/error.hpp"

namespace cairn {

namespace {
std::string num(double v) {
  std::ostringstream s;
  s.precision(4);
  s << v;
  return s.str();
}
}  // namespace

ContactGuards::ContactGuards(const ContactParams* params, bool strict, const GravityParams* gravity)
    : on_(params != nullptr),
      strict_(strict),
      accept_unresolved_(params && params->accept_unresolved),
      gravity_every_steps_(gravity ? gravity->every_steps : 1) {}

void ContactGuards::trip(const std::string& message, std::uint64_t step, std::ostream& log) {
  ++n_warnings_;
  std::string line = message;
  if (accept_unresolved_) line += " ([contacts] accept_unresolved = true: the dt checks are off)";
  if (strict_) throw Error("step " + std::to_string(step) + ": " + line + "; stopped (--strict)");
  log << "warning: step " << step << ": " << line << "\n";
}

void ContactGuards::start(const ContactStepStats& initial, double dt_s, std::ostream& log) {
  if (!on_) return;
  if (accept_unresolved_)
    log << "warning: [contacts] accept_unresolved = true: the step is not checked against the "
           "collision time or the stability bound of the contact springs; results may be "
           "unresolved or unstable (the energy watchdog and the tunnelling guard still report)\n";
  if (initial.max_step_fraction > kTunnelStepFraction) {
    const std::string what = "particle id " + std::to_string(initial.max_step_id) + " moves " +
                             num(initial.max_step_fraction) +
                             " of its radius per step (dt = " + num(dt_s) +
                             " s, relative to the centre of mass): a pair closing this fast can "
                             "pass through each other without a contact (tunnelling); the largest "
                             "safe dt is " + num(dt_s * kTunnelStepFraction / initial.max_step_fraction) + " s";
    if (!accept_unresolved_ || strict_)
      throw SceneError("[run] dt_s: " + what + " (or set [contacts] accept_unresolved = true)");
    trip(what, 0, log);
  }
}

void ContactGuards::check_step(const ContactStepStats& stats, std::uint64_t step, std::ostream& log) {
  if (!on_ || !(stats.max_step_fraction > kTunnelStepFraction)) return;
  if (last_tunnel_warning_ && step - *last_tunnel_warning_ < kGuardWarningEverySteps) return;
  last_tunnel_warning_ = step;
  trip("particle id " + std::to_string(stats.max_step_id) + " moves " + num(stats.max_step_fraction) +
           " of its radius per step (> " + num(kTunnelStepFraction) +
           "): pairs can pass through each other without a contact (tunnelling); lower dt_s",
       step, log);
}

void ContactGuards::check_row(const Diagnostics& first, const Diagnostics& row, std::ostream& log) {
  if (!on_) return;
  const double start = first.total_J + first.contact_elastic_J + first.dissipated_J;
  const double now = row.total_J + row.contact_elastic_J + row.dissipated_J;
  const double scale = std::max({std::abs(first.total_J), first.kinetic_J + first.spin_J,
                                 row.dissipated_J - first.dissipated_J});
  if (!(now - start > kEnergyWatchdogTolerance * scale) && std::isfinite(now)) return;
  if (last_energy_warning_ && row.step - *last_energy_warning_ < kGuardWarningEverySteps) return;
  last_energy_warning_ = row.step;
  trip("energy watchdog: E + contact elastic + dissipated rose by " + num(now - start) + " J (" +
           num(scale > 0.0 ? (now - start) / scale : INFINITY) + " of its scale " + num(scale) +
           " J, tolerance " + num(kEnergyWatchdogTolerance) + "): " +
           (gravity_every_steps_ > 1
                ? "the integration gains energy; with [gravity] every_steps = " + std::to_string(gravity_every_steps_) +
                      ", multi-rate gravity heats dense moving aggregates (integrator/GRAVITY.md sec. 8): "
                      "every_steps = 1, or near_reach = 3, removes it"
                : std::string("the contact integration gains energy (unresolved or unstable step?)")),
       row.step, log);
}

}  // namespace cairn
