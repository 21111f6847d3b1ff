// SSDEM contact forces with per-contact history (SSDEM.md sections 1-5).
// Each pair is oriented p = lower id, n = higher id, so the stored state is the
// snapshot's /contacts state (normal a -> b) with no sign flips.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cmath>
#include <limits>
#include <memory>
#include <unordered_map>

#include <Eigen/Geometry>

#include "core/astro.hpp"
#include "core/error.hpp"
#include "core/units.hpp"
#include "integrator/contact_search.hpp"
#include "integrator/contacts.hpp"
#include "integrator/gravity_cell.hpp"

#ifdef _OPENMP
#include <omp.h>
#endif

namespace cairn {

namespace {

// Loops shorter than this run on one thread (waking the team costs more).
constexpr std::int64_t kParallelMinItems = 2048;
// Steps between two makings of the contact-local order (Impl::particle_of): its cost, a sort
// and one rebuild of the search's list, is then ~1e-3 of the contact phase per step.
constexpr std::uint64_t kOrderRefreshSteps = 500;
// build_index sorts a particle's pairs in place up to this many (packed keys on the stack).
constexpr std::size_t kSortedDegree = 32;
constexpr double kPi = units::pi;

// body(k) for k = 0 .. n-1, threaded when n is large; each k writes only its own slots, so
// the result does not depend on the thread count.
template <class Body>
void for_each_index(std::size_t n, Body&& body) {
  const auto n_i = static_cast<std::int64_t>(n);
#ifdef _OPENMP
#pragma omp parallel for schedule(static) if (n_i >= kParallelMinItems)
#endif
  for (std::int64_t kk = 0; kk < n_i; ++kk) body(static_cast<std::size_t>(kk));
}

// Persistent state of one contact (SSDEM.md sec. 3).
struct PairState {
  Vec3 shear = Vec3::Zero();        // S, m
  Vec3 normal_prev = Vec3::Zero();  // unit normal p -> n at the last step
  Vec3 roll = Vec3::Zero();         // Theta_r, rad
  double twist = 0.0;               // phi_t, rad
};

// Energy a contact's springs hold (the tangential, rolling and twisting elements).
struct SpringEnergy {
  double tangential_J = 0, rolling_J = 0, twisting_J = 0;
};

// Per-pair result of one step.
struct PairResult {
  Vec3 force;      // on p (n gets -force), N
  Vec3 torque_p;   // N m
  Vec3 torque_n;   // N m
};

// Energy bookkeeping of one contact over one step (SSDEM.md sec. 8): the energy each
// element dissipates (d_*) and the energy its springs hold afterwards (elastic).
struct PairEnergy {
  double d_n = 0, d_t = 0, d_r = 0, d_q = 0, elastic = 0;
  PairEnergy& operator+=(const PairEnergy& e) {
    d_n += e.d_n;
    d_t += e.d_t;
    d_r += e.d_r;
    d_q += e.d_q;
    elastic += e.elastic;
    return *this;
  }
};

// Rodrigues: rotate v about the unit axis a by the angle with cosine c and sine s.
inline Vec3 rotate(const Vec3& v, const Vec3& a, double c, double s) {
  const Vec3 along = a * a.dot(v);
  return along + (v - along) * c + a.cross(v) * s;
}

// cos and sin; below 1e-3 rad (every step of a resolved contact) by their Taylor
// series, whose first omitted terms are < 1e-24: exact in double precision. kPkdgravBits:
// the series as the pkdgrav scheme has always evaluated it (by divisions, kept bit for
// bit); else by multiplications with the reciprocals (the trapezoid scheme: round-off apart
// the same, and a division costs several multiplications).
template <bool kPkdgravBits>
inline void small_angle_cos_sin(double a, double& c, double& s) {
  if (std::abs(a) < 1e-3) {
    const double a2 = a * a;
    if constexpr (kPkdgravBits) {
      s = a * (1.0 - a2 / 6.0 * (1.0 - a2 / 20.0));
      c = 1.0 - a2 / 2.0 * (1.0 - a2 / 12.0 * (1.0 - a2 / 30.0));
    } else {
      s = a * (1.0 - a2 * (1.0 / 6.0) * (1.0 - a2 * (1.0 / 20.0)));
      c = 1.0 - a2 * 0.5 * (1.0 - a2 * (1.0 / 12.0) * (1.0 - a2 * (1.0 / 30.0)));
    }
  } else {
    c = std::cos(a);
    s = std::sin(a);
  }
}

struct PairInput {
  Vec3 xp, xn, vp, vn, wp, wn, whp, whn;
  double sp, sn, mp, mn;
  // Network factor of this contact (trapezoid scheme; SSDEM.md sec. 5.3): the row sum
  // bound kappa >= 1 of the contact-space stiffness; 1 for an isolated pair.
  double kappa = 1.0;
  // Inverse moments of inertia 1/I_p and 1/I_n (trapezoid pass 2: from predict).
  double inv_ip = 0, inv_in = 0;
};

// Geometry and relative velocity of one pair (SSDEM.md sec. 1).
struct PairGeometry {
  Vec3 nhat, u, u_t;
  double d = 0, x = 0, lp = 0, ln = 0, mu = 0, sqrt_mu = 0, u_n = 0;
};

// The normal part of a pair's geometry, all the frictionless trapezoid passes need: the
// unit normal p -> n, the overlap, the normal rate at the half step and the reduced mass.
struct NormalGeometry {
  Vec3 nhat;
  double x = 0, u_n = 0, mu = 0;
};
// With friction, pass 2 reads also the lever arms; the half-step relative velocity it needs
// only where the kick interval is cut, and then makes again (set_contact_velocity).
struct SpringGeometry {
  NormalGeometry normal;
  double lp = 0, ln = 0;
};
// Pass 2's PairGeometry from the stored normal part (no lever arms, no half-step velocity yet).
inline PairGeometry stored_geometry(const NormalGeometry& n, double sqrt_mu) {
  PairGeometry g;
  g.nhat = n.nhat;
  g.x = n.x;
  g.u_n = n.u_n;
  g.mu = n.mu;
  g.sqrt_mu = sqrt_mu;
  return g;
}

// Relative velocity of n's material with respect to p's at the contact point (eq. 1.3), and
// its normal and tangential parts, from g's normal and lever arms.
[[gnu::always_inline]] inline void set_contact_velocity(PairGeometry& g, const Vec3& vp, const Vec3& vn,
                                                        const Vec3& wp, const Vec3& wn) {
  g.u = (vn - vp) + g.ln * g.nhat.cross(wn) + g.lp * g.nhat.cross(wp);
  g.u_n = g.u.dot(g.nhat);
  g.u_t = g.u - g.u_n * g.nhat;
}

[[gnu::always_inline]] inline PairGeometry pair_geometry(const PairInput& in) {
  PairGeometry g;
  const Vec3 rho = in.xn - in.xp;
  const double d2 = rho.squaredNorm();
  g.d = std::sqrt(d2);
  const double inv_d = 1.0 / g.d;
  g.nhat = rho * inv_d;
  g.x = in.sp + in.sn - g.d;
  // Lever arms to the centre of the intersection circle (SSDEM.md eq. 1.2).
  g.lp = (in.sp * in.sp - in.sn * in.sn + d2) * (0.5 * inv_d);
  g.ln = g.d - g.lp;
  g.mu = in.mp * in.mn / (in.mp + in.mn);
  g.sqrt_mu = std::sqrt(g.mu);
  set_contact_velocity(g, in.vp, in.vn, in.wp, in.wn);
  return g;
}

// ---- PKDGRAV scheme (SSDEM.md sec. 5.1): dashpots and spring increments from the
// predicted velocities v_pred = v_n + h a_n, kept term for term (bit for bit).

// Normal force on p along nhat (S12 eq. 16: -k_n x + C_n u.n); the total is not clipped
// (near separation the dashpot may make it attractive, as in PKDGRAV; SSDEM.md sec. 2).
inline double normal_force_pkdgrav(const ContactModel& m, const PairGeometry& g) {
  const double c_n = m.damping_n_per_sqrt_kg * g.sqrt_mu;
  return -m.k_n * g.x + c_n * g.u_n;
}

// Carries the stored springs with the contact frame (SSDEM.md sec. 3): twist about the
// mid-step normal by the mean half-step spin, then the rotation n_old -> n. kPkdgravBits as
// for small_angle_cos_sin (the unit axes by division, or by one reciprocal).
template <bool kPkdgravBits>
inline void transport_springs(const PairState& old, const PairInput& in, const Vec3& nhat,
                              double h, Vec3& shear, Vec3& roll) {
  const Vec3& n_old = old.normal_prev;
  Vec3 axis = n_old + nhat;
  const double axis_norm = axis.norm();
  if (axis_norm > 0.0) {
    if constexpr (kPkdgravBits) axis /= axis_norm; else axis *= 1.0 / axis_norm;
    const double angle = h * 0.5 * (in.whp + in.whn).dot(axis);
    if (angle != 0.0) {
      double c, s;
      small_angle_cos_sin<kPkdgravBits>(angle, c, s);
      shear = rotate(shear, axis, c, s);
      roll = rotate(roll, axis, c, s);
    }
  }
  Vec3 tilt = n_old.cross(nhat);
  const double sin_tilt = tilt.norm();
  if (sin_tilt > 0.0) {
    if constexpr (kPkdgravBits) tilt /= sin_tilt; else tilt *= 1.0 / sin_tilt;
    const double cos_tilt = n_old.dot(nhat);
    shear = rotate(shear, tilt, cos_tilt, sin_tilt);
    roll = rotate(roll, tilt, cos_tilt, sin_tilt);
  }
}

// Tangential spring-dashpot-slider (S12 eq. 17: F_T = k_t S + C_t u_t on p; SSDEM.md
// sec. 3); `shear` is the transported S, updated in place. Returns F_T on p.
inline Vec3 tangential_force_pkdgrav(const ContactModel& m, const PairGeometry& g, double h,
                                     double normal_load, Vec3& shear, bool& sliding) {
  const double c_t = m.damping_t_per_sqrt_kg * g.sqrt_mu;
  shear += h * g.u_t;
  Vec3 f_t = m.k_t * shear + c_t * g.u_t;
  const double cap = m.mu_s * normal_load;
  const double f_t_norm = f_t.norm();
  if (f_t_norm > cap) {  // slider (SSDEM.md sec. 3)
    sliding = true;
    if (m.slip_rule == SlipRule::pkdgrav) {
      // PKDGRAV: spring reset, the dashpot force capped at mu_s N.
      shear.setZero();
      const double speed = g.u_t.norm();
      if (speed > 0.0)
        f_t = (std::min(cap, c_t * speed) / speed) * g.u_t;
      else
        f_t.setZero();
    } else {
      // Strict Coulomb: |F_T| = mu_s N along the trial force; spring made consistent.
      f_t *= cap / f_t_norm;
      shear = (f_t - c_t * g.u_t) / m.k_t;
    }
  }
  return f_t;
}

// Rolling spring-dashpot-slider: k_r = k_n L^2, C_r = C_n L^2, cap mu_r L N (SSDEM.md
// sec. 4). Returns the moment on p (n gets the opposite); `roll` updated in place.
inline Vec3 rolling_rate(const PairGeometry& g, const Vec3& w_rel, double w_twist) {
  // PKDGRAV's correction for unequal lever arms (zero for equal spheres or u = 0).
  return w_rel - w_twist * g.nhat + ((g.ln - g.lp) / (2.0 * g.lp * g.ln)) * g.nhat.cross(g.u);
}
inline Vec3 rolling_moment_pkdgrav(const ContactModel& m, const PairGeometry& g, const Vec3& w_rel,
                                   double w_twist, double lever, double h, double normal_load,
                                   Vec3& roll) {
  const double c_n = m.damping_n_per_sqrt_kg * g.sqrt_mu;
  const Vec3 w_roll = rolling_rate(g, w_rel, w_twist);
  const Vec3 increment = h * w_roll;
  roll += increment;
  const double l2 = lever * lever;
  Vec3 moment = (m.k_n * l2) * roll;
  const double cap = m.mu_r * lever * normal_load;
  const double moment_norm = moment.norm();
  if (moment_norm > cap) {
    moment *= cap / moment_norm;
    roll -= increment;  // PKDGRAV's slider: this step's increment undone, no damping
  } else {
    moment += (c_n * l2) * w_roll;
  }
  return moment;
}

// Twisting: k_q = 2 k_t L^2, C_q = 2 C_t L^2, cap mu_t L mu_s N (SSDEM.md sec. 4).
// Returns the moment on p along nhat (n gets the opposite); `twist` updated in place.
inline double twisting_moment_pkdgrav(const ContactModel& m, const PairGeometry& g,
                                      double w_twist, double lever, double h, double normal_load,
                                      double& twist) {
  const double c_t = m.damping_t_per_sqrt_kg * g.sqrt_mu;
  const double increment = h * w_twist;
  twist += increment;
  const double l2 = lever * lever;
  double moment = 2.0 * m.k_t * l2 * twist;
  const double cap = m.mu_t * lever * m.mu_s * normal_load;
  if (std::abs(moment) > cap) {
    moment = std::copysign(cap, moment);
    twist -= increment;
  } else {
    moment += 2.0 * c_t * l2 * w_twist;
  }
  return moment;
}

// Friction energy of one contact this step (SSDEM.md sec. 8): each element takes
// P h from the bodies (P = F_t.u_t, M_r.Omega_rel, M_t w_t at the force-time rates: the
// contact's power out of the bodies, the torques of F_t included through u_t) and its spring
// goes from U_prev to U = |spring|^2 k / 2; what is not stored is dissipated,
// d = P h - (U - U_prev). `before` holds U_prev (spring_energy of the old state; zero for a
// new contact).
// With `own` (trapezoid), the rates are the predicted ones less half the kick of this
// element's force beyond the spring already in the prediction (own->shear etc.: the pass-1
// springs; inverse masses w_t, w_r): the mean of the rates before and after the kick.
struct OwnKick {
  PairState springs;  // as in the prediction (pass 1)
  double w_t = 0, w_r = 0;
};
inline SpringEnergy spring_energy(const ContactModel& m, const PairState* s, double lever) {
  if (!s) return SpringEnergy{};
  const double l2 = lever * lever;
  const double k_r = m.k_n * l2, k_q = 2.0 * m.k_t * l2;
  return SpringEnergy{0.5 * m.k_t * s->shear.squaredNorm(), 0.5 * k_r * s->roll.squaredNorm(),
                      0.5 * k_q * s->twist * s->twist};
}
inline void friction_energy(const ContactModel& m, const PairGeometry& g, const Vec3& u_t_pred,
                            const Vec3& w_rel_pred, double lever, double h, const PairResult& out,
                            const SpringEnergy& before, const PairState& now, PairEnergy& e,
                            const OwnKick* own = nullptr) {
  const double l2 = lever * lever;
  const double k_r = m.k_n * l2, k_q = 2.0 * m.k_t * l2;
  const Vec3 f_t = out.force - out.force.dot(g.nhat) * g.nhat;
  const double m_t = out.torque_p.dot(g.nhat);
  const Vec3 m_r = out.torque_p - g.lp * g.nhat.cross(f_t) - m_t * g.nhat;
  Vec3 u_t = u_t_pred, w_rel = w_rel_pred;
  if (own) {
    u_t -= (0.5 * h * own->w_t) * (f_t - m.k_t * own->springs.shear);
    w_rel -= (0.5 * h * own->w_r) * (m_r - k_r * own->springs.roll +
                                     (m_t - k_q * own->springs.twist) * g.nhat);
  }
  const SpringEnergy after = spring_energy(m, &now, lever);
  if (m.mu_s > 0.0) e.d_t = h * f_t.dot(u_t) - (after.tangential_J - before.tangential_J);
  if (m.mu_r > 0.0) e.d_r = h * m_r.dot(w_rel) - (after.rolling_J - before.rolling_J);
  if (m.mu_t > 0.0 && m.mu_s > 0.0)
    e.d_q = h * m_t * w_rel.dot(g.nhat) - (after.twisting_J - before.twisting_J);
  e.elastic += after.tangential_J + after.rolling_J + after.twisting_J;
}

// The PKDGRAV per-contact law (SSDEM.md sec. 1-4). `old` is null on the first contact
// step. Returns the overlap fraction x / min(r); fills `out`, `state` (with friction),
// `sliding`.
inline double pair_law_pkdgrav(const ContactModel& m, const PairInput& in, double h,
                               const PairState* old, PairState& state, PairResult& out,
                               bool& sliding, PairEnergy& energy) {
  const PairGeometry g = pair_geometry(in);
  const double overlap_fraction = g.x / std::min(in.sp, in.sn);
  const double f_n = normal_force_pkdgrav(m, g);
  out.force = f_n * g.nhat;
  out.torque_p.setZero();
  out.torque_n.setZero();
  sliding = false;
  // The dashpot C_n u_n takes C_n u_n^2 h at the predicted rate (SSDEM.md sec. 8).
  energy = PairEnergy{};
  energy.d_n = (f_n + m.k_n * g.x) * g.u_n * h;
  energy.elastic = 0.5 * m.k_n * g.x * g.x;
  if (m.frictionless()) return overlap_fraction;

  const double normal_load = std::abs(f_n);  // N = |F_N| including damping (PKDGRAV)
  Vec3 shear = Vec3::Zero(), roll = Vec3::Zero();
  double twist = 0.0;
  if (old) {
    shear = old->shear;
    roll = old->roll;
    twist = old->twist;
    transport_springs<true>(*old, in, g.nhat, h, shear, roll);
  }
  state.normal_prev = g.nhat;
  if (m.mu_s > 0.0) {
    const Vec3 f_t = tangential_force_pkdgrav(m, g, h, normal_load, shear, sliding);
    out.force += f_t;
    out.torque_p = g.lp * g.nhat.cross(f_t);
    out.torque_n = g.ln * g.nhat.cross(f_t);
  }
  const double r_star = in.sp * in.sn / (in.sp + in.sn);
  const double lever = m.beta * r_star;  // beta R* (Zhang et al. 2017; Jiang et al. 2015)
  const Vec3 w_rel = in.wn - in.wp;
  const double w_twist = w_rel.dot(g.nhat);
  if (m.mu_r > 0.0) {
    const Vec3 moment = rolling_moment_pkdgrav(m, g, w_rel, w_twist, lever, h, normal_load, roll);
    out.torque_p += moment;
    out.torque_n -= moment;
  }
  if (m.mu_t > 0.0 && m.mu_s > 0.0) {
    const double moment = twisting_moment_pkdgrav(m, g, w_twist, lever, h, normal_load, twist);
    out.torque_p += moment * g.nhat;
    out.torque_n -= moment * g.nhat;
  }
  state.shear = shear;
  state.roll = roll;
  state.twist = twist;
  friction_energy(m, g, g.u_t, w_rel, lever, h, out, spring_energy(m, old, lever), state, energy);
  return overlap_fraction;
}

// ---- Trapezoid scheme (SSDEM.md sec. 5.2-5.4), two passes over the pairs.

// v minus its component along the unit n, rescaled to |v| (SSDEM.md sec. 3: keeps the
// spring in the tangent plane without draining its energy).
inline Vec3 onto_tangent_plane(const Vec3& v, const Vec3& n) {
  const double len2 = v.squaredNorm();
  if (len2 == 0.0) return v;
  const Vec3 t = v - n.dot(v) * n;
  const double t2 = t.squaredNorm();
  return t2 > 0.0 ? Vec3(t * std::sqrt(len2 / t2)) : Vec3(Vec3::Zero());
}

// Trapezoidal dashpot (SSDEM.md sec. 5.2): c times the mean of the rate over the kick
// interval, with the rate at the force time predicted from every non-dashpot force
// (rate_pred) and the dashpot's own contribution implicit:
// F = c rate_pred / (1 + kappa h c w / 2), w the inverse effective mass (d rate/dt = -w F).
// An isolated pair (kappa = 1) then follows the central-difference recurrence.
inline double dashpot_gain(double c, double w, double h, double kappa) {
  return c / (1.0 + 0.5 * kappa * h * c * w);
}

// The time since the contact began on the last drift, 0 when the pair already overlapped
// one step back. The drift is a straight chord of the separation, rho(t_{n+1} - s) = rho -
// s v_rel (v_rel at the half step); |rho - s v_rel| = s_p + s_n at the entry (exact for
// oblique approaches too, where the overlap is not linear in s; SSDEM.md sec. 5.4).
// rho = x_n - x_p and v_rel = v_n - v_p (half step), reach = s_p + s_n.
inline double time_since_entry(const Vec3& rho, const Vec3& v_rel, double reach, double h) {
  if ((rho - h * v_rel).squaredNorm() < reach * reach) return 0.0;
  const double a = v_rel.squaredNorm(), bq = -2.0 * rho.dot(v_rel);
  const double cq = rho.squaredNorm() - reach * reach;  // < 0: overlapping now
  const double disc = std::sqrt(std::max(0.0, bq * bq - 4.0 * a * cq));
  // The positive root (cq < 0), written without cancellation.
  return std::clamp(bq > 0.0 ? -2.0 * cq / (bq + disc) : (disc - bq) / (2.0 * a), 1e-300, h);
}
inline double time_since_entry(const PairInput& half, double h) {
  return time_since_entry(half.xn - half.xp, half.vn - half.vp, half.sp + half.sn, h);
}

// The damped oscillator mu x'' = -k x - C x' (S12 eq. 16) from x = 0, x' = v0: its overlap
// and spring area A = int_0^t x at time t, under-, critically or over-damped (the normal
// mode is at most critical, eps_n >= 0; a tangential mode can be over-damped); the area from
// the first integral x' = v0 - omega^2 A - 2 gamma x (SSDEM.md sec. 5.4). x = v0 e^{-gamma t}
// s(t) with s = sin(omega_1 t) / omega_1, t, or sinh(kappa t) / kappa, kappa^2 = gamma^2 -
// omega^2, and s' = cos(omega_1 t), 1 or cosh(kappa t).
struct OscillatorPath {
  double x = 0, area = 0;
};
inline OscillatorPath oscillator_path(double w2, double gamma, double v0, double t) {
  const double d2 = w2 - gamma * gamma, th2 = std::abs(d2) * t * t;
  double s = 0.0, ds = 1.0;
  if (th2 < 1e-8) {  // |omega_1 t| < 1e-4: the series (d2 > 0 under-, < 0 over-damped)
    s = t * (1.0 - d2 * t * t / 6.0);
    ds = 1.0 - 0.5 * d2 * t * t;
  } else if (d2 > 0.0) {
    const double wd = std::sqrt(d2);
    s = std::sin(wd * t) / wd;
    ds = std::cos(wd * t);
  } else {
    const double kd = std::sqrt(-d2);
    s = std::sinh(kd * t) / kd;
    ds = std::cosh(kd * t);
  }
  const double decay = std::exp(-gamma * t);
  OscillatorPath o;
  o.x = v0 * decay * s;
  if (w2 * t * t < 1e-6) {  // the first integral cancels here; its series to O(t^3)
    o.area = v0 * t * t * (0.5 - gamma * t / 3.0);
  } else {
    const double rate = v0 * decay * (ds - gamma * s);
    o.area = (v0 - rate - 2.0 * gamma * o.x) / w2;
  }
  return o;
}

// The no-slip tangential mode of a contact from its entry, per unit of the entry's
// tangential rate: omega_t^2 = k_t w_t and gamma_t = C_t w_t / 2, w_t the inverse effective
// mass of the contact-point rate (SSDEM.md sec. 5.2). S(t) = u_t x, int S = u_t area.
inline OscillatorPath tangential_path(const ContactModel& m, double c_t, double w_t, double t) {
  return oscillator_path(m.k_t * w_t, 0.5 * c_t * w_t, 1.0, t);
}

// Pass 1: springs only, with the increments from the half-step velocities in `in` (the
// midpoint rule: the stored springs integrate the same velocities as the positions).
// Fills `out` with the spring force and torques, `state` with the springs and `before` with
// the old springs' energies (for pass 2's friction energy, sec. 8).
inline double trapezoid_springs(const ContactModel& m, const PairInput& in, double h,
                                const PairState* old, PairState& state, PairResult& out,
                                PairGeometry& g, SpringEnergy& before, double entry_s) {
  g = pair_geometry(in);
  const double overlap_fraction = g.x / std::min(in.sp, in.sn);
  out.force = (-m.k_n * g.x) * g.nhat;
  out.torque_p.setZero();
  out.torque_n.setZero();
  if (m.frictionless()) return overlap_fraction;
  Vec3 shear = Vec3::Zero(), roll = Vec3::Zero();
  double twist = 0.0;
  // Increments over h, but on the first step of an approaching contact only over the
  // time since it began, x / |u_n| (SSDEM.md sec. 5.4).
  double h_increment = h;
  if (old) {
    shear = old->shear;
    roll = old->roll;
    twist = old->twist;
    transport_springs<false>(*old, in, g.nhat, h, shear, roll);
    // S.n = 0 and Theta_r.n = 0 to round-off (the rotations keep it only to second order).
    shear = onto_tangent_plane(shear, g.nhat);
    roll = onto_tangent_plane(roll, g.nhat);
  } else if (entry_s > 0.0) {  // moved onto the oscillator's path (prepare_step): its age
    h_increment = entry_s;
  } else if (g.u_n < 0.0) {
    h_increment = std::min(h, g.x / -g.u_n);
  }
  state.normal_prev = g.nhat;
  const Vec3 w_rel = in.wn - in.wp;
  const double w_twist = w_rel.dot(g.nhat);
  const double r_star = in.sp * in.sn / (in.sp + in.sn);
  const double lever = m.beta * r_star, l2 = lever * lever;
  before = spring_energy(m, old, lever);
  if (m.mu_s > 0.0) {
    if (!old && entry_s > 0.0) {  // on the tangential oscillator's path since the entry
      const double w_t = 1.0 / g.mu + g.lp * g.lp / sphere_inertia_kg_m2(in.mp, in.sp) +
                         g.ln * g.ln / sphere_inertia_kg_m2(in.mn, in.sn);
      shear = tangential_path(m, m.damping_t_per_sqrt_kg * g.sqrt_mu, w_t, entry_s).x * g.u_t;
    } else {
      shear += h_increment * g.u_t;
    }
    const Vec3 f_t = m.k_t * shear;
    out.force += f_t;
    out.torque_p = g.lp * g.nhat.cross(f_t);
    out.torque_n = g.ln * g.nhat.cross(f_t);
  }
  if (m.mu_r > 0.0) {
    roll += h_increment * rolling_rate(g, w_rel, w_twist);
    const Vec3 moment = (m.k_n * l2) * roll;
    out.torque_p += moment;
    out.torque_n -= moment;
  }
  if (m.mu_t > 0.0 && m.mu_s > 0.0) {
    twist += h_increment * w_twist;
    const double moment = 2.0 * m.k_t * l2 * twist;
    out.torque_p += moment * g.nhat;
    out.torque_n -= moment * g.nhat;
  }
  state.shear = shear;
  state.roll = roll;
  state.twist = twist;
  return overlap_fraction;
}

// Normal impulse of one contact over the kick interval of its force time t (SSDEM.md sec.
// 5.4), returned as forces (impulse / h) and the fraction phi of h the contact lasts.
// The drift moves the overlap on chords: x(t') = x - (t' - t) u^- before t (u^- = u_n at
// the half step) and x - (t' - t) u^+ after (u^+ = u_n after the kick). On these chords
// the dashpot impulse is exact whatever the rate does, C int u_n dt = -C [x]: -C times
// the change of the overlap between the contact's start in the interval (x at t - h/2,
// or 0 when the contact began since the last step, x + h u^- <= 0) and its end (x at
// t + h/2, or 0 when it ends before the next force time, x - h u^+ <= 0); so the dashpot
// impulses of a whole contact sum to exactly zero, as the oscillator's do, whatever the
// entry and exit phases. The spring impulse is the midpoint rule -k x h, with the half
// interval the contact begins (ends) in replaced by the chord's area since the entry
// (until the exit), x^2 / (2 |u|). u_full is the rate after the kick predicted from every
// non-dashpot force; the dashpot's own effect on u^+ is implicit (gain, with kappa).
struct NormalImpulse {
  double f_spring = 0, f_damp = 0, phi = 1;
  // The contact's part of the kick interval around the force time t: [t - t_first, t + t_last].
  double t_first = 0, t_last = 0;
  double dissipated_J = 0;       // f_damp h (u^- + u^+) / 2: the dashpot's work in the kick
  bool accounted_ahead = false;  // the impulse until the exit includes the next step's
};
// The interior overlaps of a contact follow (1 + g) y_{n+2} - (2 - W^2) y_{n+1} + (1 - g) y_n
// = 0 (g = gamma h, W = omega_0 h; SSDEM.md sec. 5.2), continued to real s through the
// roots z of (1 + g) z^2 - (2 - W^2) z + (1 - g). RecurrencePeak: the first maximum over s > 0
// of the solution through y_0, y_1, and its derivative in y_1 (by the envelope theorem the
// solution through 0, 1 at s*). Closed forms: complex z = rho e^{+-i theta}, y(s) = rho^s R
// sin(theta s + phi) / sin(theta) with R cos(phi) = y_1 / rho - y_0 cos(theta), R sin(phi) =
// y_0 sin(theta), maximal at theta s* + phi = atan2(theta, -ln rho); real z_1 > z_2, y(s) =
// A z_1^s + B z_2^s, maximal at (z_1 / z_2)^s* = -B ln z_2 / (A ln z_1); double z, y(s) =
// (y_0 + (y_1 / z - y_0) s) z^s, at s* = -1 / ln z - y_0 / (y_1 / z - y_0).
struct RecurrencePeak {
  double peak = 0, d_peak_d_y1 = 0;
};
inline bool recurrence_peak(double g, double w, double y0, double y1, RecurrencePeak& out) {
  const double a = 1.0 + g, b = 2.0 - w * w, c = 1.0 - g;
  const double disc = b * b - 4.0 * a * c;
  double s = 0.0;
  if (disc < 0.0 || g <= 0.0) {
    const double rho = std::sqrt(c / a), theta = std::acos(std::clamp(b / (2.0 * std::sqrt(a * c)), -1.0, 1.0));
    const double sigma = std::log(rho), sin_theta = std::sin(theta);
    const double ra = y1 / rho - y0 * std::cos(theta), rb = y0 * sin_theta;
    const double psi = std::atan2(theta, -sigma), phi = std::atan2(rb, ra);
    s = (psi - phi) / theta;
    out.peak = std::exp(sigma * s) * std::hypot(ra, rb) * std::sin(psi) / sin_theta;
    out.d_peak_d_y1 = std::exp(sigma * (s - 1.0)) * std::sin(theta * s) / sin_theta;
  } else if (disc > 1e-14 * b * b) {
    const double q = std::sqrt(disc), z1 = (b + q) / (2.0 * a), z2 = (b - q) / (2.0 * a);
    const double big = (y1 - y0 * z2) / (z1 - z2), small = (y0 * z1 - y1) / (z1 - z2);
    const double ratio = -small * std::log(z2) / (big * std::log(z1));
    if (!(big > 0.0) || !(ratio > 0.0)) return false;
    s = std::log(ratio) / std::log(z1 / z2);
    out.peak = big * std::pow(z1, s) + small * std::pow(z2, s);
    out.d_peak_d_y1 = (std::pow(z1, s) - std::pow(z2, s)) / (z1 - z2);
  } else {
    const double z = b / (2.0 * a), slope = y1 / z - y0;
    if (!(slope > 0.0)) return false;
    s = -1.0 / std::log(z) - y0 / slope;
    out.peak = (y0 + slope * s) * std::pow(z, s);
    out.d_peak_d_y1 = s * std::pow(z, s - 1.0);
  }
  return s > 0.0 && std::isfinite(out.peak) && out.d_peak_d_y1 > 0.0;
}

// The restitution of the interior recurrence (1 + g) y_{n+2} - (2 - W^2) y_{n+1} + (1 - g)
// y_n = 0: its solution continued to real s is rho^s sin(theta s) / sin(theta) from an entry
// at s = 0, so the rate at the exit s = pi / theta over the rate at the entry is
// rho^{pi / theta}, rho = sqrt((1 - g) / (1 + g)) = e^{-atanh g}, cos(theta) = (1 - W^2 / 2) /
// sqrt(1 - g^2). 0 where the roots are real (no exit).
inline double recurrence_restitution(double g, double w) {
  const double q = (1.0 - 0.5 * w * w) / std::sqrt(1.0 - g * g);
  if (!(q < 1.0)) return 0.0;
  return std::exp(-std::atanh(g) * kPi / std::acos(q));
}

// The restitution-fitted normal dashpot (SSDEM.md sec. 5.4, 5.): the trapezoidal rule damps
// the recurrence a little more per contact than the oscillator (rho^{pi/theta} against
// eps_n = e^{-pi zeta / sqrt(1 - zeta^2)}; -5 % relative at eps_n = 0.05 and 10 steps, the
// same for every phase), so the impulses use C' = r C with r(W) the ratio for which the
// recurrence's restitution is eps_n, solved once per model over W^2 in [0, 1) and
// interpolated linearly in W^2 (r = 1 + a W^2 + b W^4 + ...: the table's error is at most
// 2^-16 b / 4, ~4e-6 b).
// r = 1 without damping, at critical damping (no exit to fit) and for W >= 1 (unresolved).
class DampingFit {
 public:
  DampingFit() = default;
  explicit DampingFit(double zeta) {
    if (!(zeta > 0.0 && zeta < 1.0)) return;
    const double target = std::exp(-kPi * zeta / std::sqrt(1.0 - zeta * zeta));
    ratio_.assign(kIntervals + 1, 1.0);
    for (int q = 1; q <= kIntervals; ++q) {
      const double w = std::sqrt(std::min(static_cast<double>(q) / kIntervals, 1.0 - 1e-9)), g = zeta * w;
      // recurrence_restitution falls with g; it is 0 from the discrete critical damping on.
      double lo = 0.5 * g, hi = std::min(1.5 * g, w * std::sqrt(1.0 - 0.25 * w * w));
      for (int it = 0; it < 64; ++it) {
        const double mid = 0.5 * (lo + hi);
        (recurrence_restitution(mid, w) > target ? lo : hi) = mid;
      }
      ratio_[static_cast<std::size_t>(q)] = 0.5 * (lo + hi) / g;
    }
  }
  // C' / C at W^2 = (omega_0 h)^2.
  double ratio(double w2) const {
    if (ratio_.empty() || !(w2 < 1.0) || !(w2 > 0.0)) return 1.0;
    const double t = w2 * kIntervals;
    const auto q = static_cast<std::size_t>(t);
    return ratio_[q] + (t - static_cast<double>(q)) * (ratio_[q + 1] - ratio_[q]);
  }

 private:
  static constexpr int kIntervals = 256;
  std::vector<double> ratio_;  // at W^2 = q / kIntervals
};

// The oscillator's peak overlap in units of v0 / omega_0: e^{-gamma t*} at the first
// turning point t* (zeta = g / W <= 1; e^-1 at critical damping).
inline double oscillator_peak(double g, double w) {
  const double zeta = std::min(g / w, 1.0), r = std::sqrt(1.0 - zeta * zeta);
  return zeta < 1.0 ? std::exp(-zeta / r * std::atan2(r, zeta)) : std::exp(-1.0);
}

// The amplitude corrector's factor c (SSDEM.md sec. 5.4, 4.): entered at a force time at
// speed v0, the scheme's first drift has u^+ = v0 / (1 + g) and its overlaps then follow the
// recurrence from y_0 = 0; c scales the rate so that their peak is the oscillator's. At
// g = 0 it is cos(theta / 2) = sqrt(1 - W^2 / 4). Lengths in units of v0 / omega_0 (h v0 = W).
// g: the recurrence's (r gamma h with DampingFit's r), g_true: the oscillator's gamma h.
inline double amplitude_factor(double g, double g_true, double w) {
  if (g <= 0.0) return std::sqrt(1.0 - 0.25 * w * w);
  RecurrencePeak rp;
  if (!recurrence_peak(g, w, 0.0, w / (1.0 + g), rp)) return 1.0;
  return oscillator_peak(g_true, w) / rp.peak;
}

// The corrector's factor for a contact moved onto the oscillator's path (prepare_step): its
// first sample is the path's overlap y0 (units of v0 / omega_0) and the kick gives the
// rate u^+ = -un v0; c scales u^+ so that the recurrence through y0 and y0 + c W un peaks at
// the oscillator's peak (Newton in y_1 from the force-time factor, to which it reduces at
// y0 = 0). Falls back to the force-time factor where the path is already at its peak.
inline double path_entry_factor(double g, double g_true, double w, double y0, double un) {
  const double c0 = amplitude_factor(g, g_true, w), target = oscillator_peak(g_true, w);
  if (!(un > 0.0) || !(y0 > 0.0) || !(y0 < target)) return c0;
  double y1 = y0 + c0 * w * un;
  for (int it = 0; it < 8; ++it) {
    RecurrencePeak rp;
    if (!recurrence_peak(g, w, y0, y1, rp)) return c0;
    const double miss = rp.peak - target;
    y1 -= miss / rp.d_peak_d_y1;
    if (std::abs(miss) < 1e-13 * target) break;
  }
  const double c = (y1 - y0) / (w * un);
  return c > 0.5 && c < 1.5 ? c : c0;
}

// since_entry: the time since the contact began on the last drift (0 < since_entry <= h),
// or 0 when the pair already overlapped one step back.
// on_path: the pair was moved onto the oscillator's path at this step (prepare_step), so x is
// the path's overlap since_entry after the entry and the first part's area is the path's.
// damping_ratio: C' / C of DampingFit (1: the plain trapezoidal dashpot).
inline NormalImpulse normal_impulse(double k, double c, const PairGeometry& g, double u_full,
                                    double h, double kappa, double since_entry, bool on_path,
                                    double damping_ratio) {
  const double x = g.x, u_half = g.u_n, b = kappa * h / g.mu;  // d u^+ / d f_damp = -b
  const bool new_contact = since_entry > 0.0;
  // Start of the contact in the interval: overlap and the area/time of the first half.
  const double x_start = new_contact ? 0.0 : x + 0.5 * h * u_half;
  const double t_first = new_contact ? since_entry : 0.5 * h;
  const double gamma_n = 0.5 * c / g.mu, w2_n = k / g.mu;
  // The dashpot of the impulses, C' = r C (DampingFit), and its recurrence's g; the
  // oscillator's own gamma stays in the path, the end series and the corrector's target.
  const double c_d = c * damping_ratio, g_rec = 0.5 * c_d * h / g.mu;
  const double area_first = !new_contact ? 0.5 * h * x
                            : on_path    ? oscillator_path(w2_n, gamma_n, -u_half, t_first).area
                                         : 0.5 * x * t_first;
  // u^+ without this contact's dashpot, with the first half's spring area (exact chord).
  const double u0_raw = u_full + k * (area_first - 0.5 * h * x) / g.mu;
  NormalImpulse r;
  // Entry lumping. On the chords the scheme keeps u = u_entry + omega^2 A + 2 gamma x
  // exactly (A = int x dt since the entry; the dashpot telescopes), as the oscillator does,
  // so the restitution is set by the spring area alone. The drift to x ignored the
  // deceleration since the entry (t_first ago): where the oscillator reaches this x it has
  // the larger area (2/3) gamma v0 t_first^3 + O(t^4) than the free chord's x^2 / (2 v0);
  // the missing spring impulse is added here (SSDEM.md sec. 5.4).
  double entry_kick = 0.0;  // added to u^+
  if (new_contact && !on_path) {
    const double gamma = 0.5 * c / g.mu, w2 = k / g.mu, v0 = -u_half, d = t_first;
    entry_kick = w2 * v0 * d * d * d *
                 ((2.0 / 3.0) * gamma + (gamma * gamma + 0.125 * w2) * d +
                  (1.6 * gamma * gamma * gamma + (8.0 / 15.0) * gamma * w2) * d * d);
  }
  const double u0 = u0_raw + entry_kick;
  // Contact continues to the next force time: end at t + h/2, x_end = x - (h/2) u^+.
  // Amplitude corrector (SSDEM.md sec. 5.4, 4.): inside the contact the leapfrog's samples
  // lie on A sin(theta n) with v_{n+1/2}^2 + omega^2 x_n x_{n+1} = (A omega cos(theta/2))^2
  // conserved, sin(theta/2) = omega h / 2: entered at the true speed v0 the overlap
  // oscillates with A = v0 / (omega cos(theta/2)), 1 / cos(theta/2) too large. So the
  // relative normal rate is scaled by c_amp = cos(theta/2) = sqrt(1 - (omega h)^2 / 4) when the
  // contact begins and by 1 / c_amp when it ends (the discrete rate is c_amp times the true
  // one); the kinetic energy this moves is tallied with the dashpot's.
  // The factor is needed at a contact's two ends only (it costs a few transcendentals).
  const double w2h2 = w2_n * h * h;
  const auto c_amp_at_end = [&] {
    return w2h2 < 1.0 ? amplitude_factor(g_rec, gamma_n * h, std::sqrt(w2h2)) : 1.0;
  };
  // The dashpot's force of a contact that continues to the next force time, from the rate
  // u_0 after the kick without it and d u^+ / d f_damp = -b (implicit).
  const auto continuing_damp = [&](double u_0, double b_) {
    return (c_d / h) * (x_start - x + 0.5 * h * u_0) / (1.0 + 0.5 * c_d * b_);
  };
  const double f_cont = continuing_damp(u0, b);
  if (x - h * (u0 - b * f_cont) > 0.0) {
    r.f_damp = f_cont;
    // The kick's work: f h times the mean of the rates before and after it.
    // (the pair's own share of the kick: the other contacts' dashpots act on u^+ too, which
    // the factor kappa in b bounds for stability but does not measure).
    r.dissipated_J = f_cont * h * 0.5 * (u_half + u0 - (h / g.mu) * f_cont);
    r.f_spring = -k * (area_first + 0.5 * h * x) / h - g.mu * entry_kick / h;
    if (new_contact) {  // the corrector's entry: u^+ -> c_amp u^+
      const double u_plus = u0 - b * f_cont;
      double c_amp = 1.0;
      if (on_path && w2h2 < 1.0 && u_half < 0.0) {
        // The first sample is the path's overlap: the factor that gives the isolated pair
        // (its own spring the only force, kappa = 1) the oscillator's peak, applied to the
        // rate the other forces give too (as the force-time factor is).
        const double v0 = -u_half, w0 = std::sqrt(w2h2) / h, b1 = h / g.mu;
        const double u0_pair = u_half + (k / g.mu) * (area_first + 0.5 * h * x);
        const double u_plus_pair = u0_pair - b1 * continuing_damp(u0_pair, b1);
        c_amp = path_entry_factor(g_rec, gamma_n * h, std::sqrt(w2h2), x * w0 / v0, -u_plus_pair / v0);
      } else {
        c_amp = c_amp_at_end();
      }
      r.f_spring += (g.mu / h) * (1.0 - c_amp) * u_plus;
      r.dissipated_J += 0.5 * g.mu * (1.0 - c_amp * c_amp) * u_plus * u_plus;
    }
    r.phi = (t_first + 0.5 * h) / h;
    r.t_first = t_first;
    r.t_last = 0.5 * h;
    return r;
  }
  // It ends before the next force time: end at x = 0. Second half: the area until the
  // exit. The chord at the after-kick speed gives x^2 / (2 u^+); the oscillator,
  // decelerated by its dashpot on the way out (x'' = 2 gamma u at the exit), reaches x = 0
  // with the smaller area A2(u^+) (= x^2 / (2 u^+) - (2/3) gamma u^+ t^3 + O(t^4), t = x /
  // u^+): the area of the oscillator's path that leaves at the rate u^+, which run backward
  // from the exit is the path from x = 0 at rate u^+ with the dashpot's sign flipped, up to
  // the time tau at which it has the overlap x (Newton from the chord's x / u^+; SSDEM.md
  // sec. 5.4). u^+ depends on A2 through the spring impulse: u^+ = u_e + omega^2 A2(u^+), a
  // contraction (omega^2 t^2 / 2 < 1).
  const double gamma = 0.5 * c / g.mu, w2 = k / g.mu;
  const auto area2 = [&](double u) {
    double tau = x / u;
    for (int it = 0; it < 8; ++it) {
      const OscillatorPath back = oscillator_path(w2, -gamma, u, tau);
      const double rate = u - w2 * back.area + 2.0 * gamma * back.x;  // its first integral
      const double step = (back.x - x) / rate;
      tau -= step;
      if (!(std::abs(step) > 1e-13 * tau)) break;
    }
    return oscillator_path(w2, -gamma, u, tau).area;
  };
  const double f_exit = (c_d / h) * x_start;
  const double u_e = u0 - b * f_exit - 0.5 * w2 * h * x;  // the midpoint credit taken out
  double u_plus = u0 - b * f_exit;
  for (int it = 0; it < 4 && u_plus > 0.0; ++it) u_plus = u_e + w2 * area2(u_plus);
  r.f_damp = f_exit;
  if (!(u_plus > 0.0 && x - h * u_plus <= 0.0)) {
    // Neither end is consistent: the dashpot impulse jumps by C x / 2 between them (the
    // chord with the after-kick speed exits a little after the next force time, while the
    // contact's speed falls during the step). The contact is ended here with every impulse
    // until its exit, and flagged: when the next step finds it still overlapping on its
    // way out, it adds nothing (ContactSolver keeps the flags for one step).
    if (u_plus >= 0.5 * x / h) {
      r.accounted_ahead = true;
    } else {  // a far inconsistent exit: end exactly touching at the next force time
      u_plus = x / h;
      r.f_damp = (u0 - w2 * (0.5 * h * x - area2(u_plus)) - u_plus) / b;
    }
  }
  const double t_second = x / u_plus;
  r.dissipated_J = r.f_damp * h * 0.5 * (u_half + u_plus + (b - h / g.mu) * r.f_damp);
  r.f_spring = -k * (area_first + area2(u_plus)) / h - g.mu * entry_kick / h;
  if (!new_contact) {  // the corrector's exit: u^+ -> u^+ / c_amp (none for a one-step graze)
    const double c_amp = c_amp_at_end();
    r.f_spring -= (g.mu / h) * (1.0 / c_amp - 1.0) * u_plus;
    r.dissipated_J -= 0.5 * g.mu * (1.0 / (c_amp * c_amp) - 1.0) * u_plus * u_plus;
  }
  r.phi = (t_first + t_second) / h;
  r.t_first = t_first;
  r.t_last = t_second;
  return r;
}

// A contact ended by the last step with every impulse until its exit
// (NormalImpulse::accounted_ahead) and still on its way out: no force; the springs let go
// (what they held is dissipated).
inline void release_ended_ahead(const ContactModel& m, const PairInput& half, const PairState* old,
                                PairState& state, PairResult& out, PairEnergy& energy) {
  out.force.setZero();
  if (old) {
    const double l2 = std::pow(m.beta * half.sp * half.sn / (half.sp + half.sn), 2);
    energy.d_t = 0.5 * m.k_t * old->shear.squaredNorm();
    energy.d_r = 0.5 * m.k_n * l2 * old->roll.squaredNorm();
    energy.d_q = m.k_t * l2 * old->twist * old->twist;
  }
  state.shear.setZero();
  state.roll.setZero();
  state.twist = 0.0;
}


// What the trapezoid friction terms share (SSDEM.md sec. 5.2): the pass-1 geometry at the
// predicted rates (gp), the step, the network factor, the entry/exit weight phi of the
// kick interval and the normal load N = |F_N| (damping included, PKDGRAV) of the caps.
struct FrictionContext {
  const PairGeometry& gp;
  double h = 0, kappa = 1, phi = 1, normal_load = 0;
  // The contact's part of the kick interval, [t - t_first, t + t_last] (phi h long), and
  // the pass-1 geometry (rates at the half step, u^-). Inside a contact both are h/2.
  double t_first = 0, t_last = 0;
  const PairGeometry* g_half = nullptr;
  Vec3 w_rel_half = Vec3::Zero();  // relative spin at the half step, w_n - w_p
  bool on_path = false;            // a contact moved onto the oscillator's path (prepare_step)
  bool cut_interval = false;       // t_first or t_last is not h/2: entry or exit in the interval
  bool cut() const { return cut_interval; }
};

// A spring-dashpot element over a kick interval cut by the contact's entry or exit
// (FrictionContext::cut). The spring s moves at the rate u^- before the force time and u^+
// after it, so over [t - t_first, t + t_last] it holds int s = phi h s + (t_last^2 u^+ -
// t_first^2 u^-) / 2, and its dashpot's impulse telescopes, int C u = C (t_first u^- +
// t_last u^+), with u^+ = u_0 - b F_damp (u_0 the rate after the kick without this
// dashpot, b = kappa h w: the dashpot implicit, as dashpot_gain is inside a contact, to
// which both reduce at t_first = t_last = h/2). Returns the element's mean force over h.
// area_first, moved_first: int s and the change of s over [t - t_first, t]; on the linear
// chord t_first s - t_first^2 u^- / 2 and t_first u^- (cut_interval_force below), on the
// oscillator's path its area and s itself (a contact moved onto its path, prepare_step).
template <class V>
inline V cut_interval_force(double k, double c, double w, const FrictionContext& f, const V& s,
                            const V& u_minus, const V& u_pred, const V& area_first, const V& moved_first) {
  const double h = f.h, b = f.kappa * h * w;
  const V u0 = 2.0 * u_pred - u_minus;  // u_pred = (u^- + u_0) / 2
  const V f_damp = (c / (h + c * f.t_last * b)) * (moved_first + f.t_last * u0);
  const V u_plus = u0 - b * f_damp;
  return (k / h) * (area_first + f.t_last * s + (0.5 * f.t_last * f.t_last) * u_plus) + f_damp;
}
template <class V>
inline V cut_interval_force(double k, double c, double w, const FrictionContext& f, const V& s,
                            const V& u_minus, const V& u_pred) {
  return cut_interval_force(k, c, w, f, s, u_minus, u_pred,
                            V(f.t_first * s - (0.5 * f.t_first * f.t_first) * u_minus), V(f.t_first * u_minus));
}

// Tangential spring-dashpot-slider, F_T = phi (k_t S + C_t u_t) (S12 eq. 17) with the
// trapezoidal dashpot (inverse mass w_t = 1/mu + l_p^2/I_p + l_n^2/I_n). A binding cap:
// slip_rule pkdgrav resets the spring (the dashpot force capped at mu_s N), coulomb holds
// |F_T| = mu_s N and the spring exactly it. Returns F_T on p; `shear` updated in place.
inline Vec3 tangential_force_trapezoid(const ContactModel& m, const FrictionContext& f, double w_t,
                                       Vec3& shear, bool& sliding) {
  const double c_t = m.damping_t_per_sqrt_kg * f.gp.sqrt_mu;
  Vec3 f_t;
  if (f.cut() && f.on_path) {  // the tangential oscillator's path since the entry (sec. 5.4)
    const OscillatorPath unit = tangential_path(m, c_t, w_t, f.t_first);
    f_t = cut_interval_force(m.k_t, c_t, w_t, f, shear, f.g_half->u_t, f.gp.u_t,
                             Vec3(unit.area * f.g_half->u_t), shear);
  } else if (f.cut()) {
    f_t = cut_interval_force(m.k_t, c_t, w_t, f, shear, f.g_half->u_t, f.gp.u_t);
  } else {
    f_t = f.phi * (m.k_t * shear + dashpot_gain(c_t, w_t, f.h, f.kappa) * f.gp.u_t);
  }
  const double cap = m.mu_s * f.normal_load;
  const double f_t_norm = f_t.norm();
  if (f_t_norm > cap) {
    sliding = true;
    if (m.slip_rule == SlipRule::pkdgrav) {
      shear.setZero();
      const double speed = f.gp.u_t.norm();
      f_t = speed > 0.0 ? Vec3((std::min(cap, f.phi * c_t * speed) / speed) * f.gp.u_t)
                        : Vec3(Vec3::Zero());
    } else {
      f_t *= cap / f_t_norm;
      shear = f_t / m.k_t;
    }
  }
  return f_t;
}

// Rolling: M_r = phi (k_r Theta_r + C_r Omega_roll), k_r = k_n L^2, C_r = C_n L^2, cap
// mu_r L N (SSDEM.md sec. 4); a binding cap holds M_r at the cap and the spring exactly it.
// Returns the moment on p (n gets the opposite); `roll` updated in place.
inline Vec3 rolling_moment_trapezoid(const ContactModel& m, const FrictionContext& f, const Vec3& w_rel,
                                     double w_twist, double lever, double inv_i, Vec3& roll) {
  const double l2 = lever * lever, k_r = m.k_n * l2;
  const double c_n = m.damping_n_per_sqrt_kg * f.gp.sqrt_mu;
  const Vec3 rate = rolling_rate(f.gp, w_rel, w_twist);
  Vec3 moment;
  if (f.cut()) {
    const Vec3 rate_half =
        rolling_rate(*f.g_half, f.w_rel_half, f.w_rel_half.dot(f.g_half->nhat));
    moment = cut_interval_force(k_r, c_n * l2, inv_i, f, roll, rate_half, rate);
  } else {
    moment = f.phi * (k_r * roll + dashpot_gain(c_n * l2, inv_i, f.h, f.kappa) * rate);
  }
  const double cap = m.mu_r * lever * f.normal_load;
  const double norm = moment.norm();
  if (norm > cap) {
    moment *= cap / norm;
    roll = moment / k_r;
  }
  return moment;
}

// Twisting: M_t = phi (k_q phi_t + C_q w_t), k_q = 2 k_t L^2, C_q = 2 C_t L^2, cap
// mu_t L mu_s N (SSDEM.md sec. 4), held like the rolling cap. Returns the moment on p
// along nhat (n gets the opposite); `twist` updated in place.
inline double twisting_moment_trapezoid(const ContactModel& m, const FrictionContext& f, double w_twist,
                                        double lever, double inv_i, double& twist) {
  const double l2 = lever * lever, k_q = 2.0 * m.k_t * l2;
  const double c_t = m.damping_t_per_sqrt_kg * f.gp.sqrt_mu;
  double moment =
      f.cut() ? cut_interval_force(k_q, 2.0 * c_t * l2, inv_i, f, twist, f.w_rel_half.dot(f.g_half->nhat), w_twist)
              : f.phi * (k_q * twist + dashpot_gain(2.0 * c_t * l2, inv_i, f.h, f.kappa) * w_twist);
  const double cap = m.mu_t * lever * m.mu_s * f.normal_load;
  if (std::abs(moment) > cap) {
    moment = std::copysign(cap, moment);
    twist = moment / k_q;
  }
  return moment;
}

// Pass 2's normal part: the impulse over the kick interval (sec. 5.4) from the rate after the
// kick predicted with every non-dashpot force, u^- + h (du/dt)_springs = 2 u_n_pred - u^-
// (u_n_pred: the normal rate at the force time from the predicted velocities). Returns false
// when the pair was ended ahead at the last step and is on its way out (no force).
inline bool trapezoid_normal(const ContactModel& m, const DampingFit& fit, const PairGeometry& g,
                             double u_n_pred, double h, double kappa, bool accounted, double since_entry,
                             bool on_path, NormalImpulse& ni, PairResult& out, bool& ahead,
                             PairEnergy& energy) {
  ahead = false;
  energy = PairEnergy{};
  energy.elastic = 0.5 * m.k_n * g.x * g.x;
  if (accounted && g.u_n > 0.0 && g.x <= h * g.u_n) {
    out.force.setZero();
    return false;
  }
  const double c_n = m.damping_n_per_sqrt_kg * g.sqrt_mu;
  ni = normal_impulse(m.k_n, c_n, g, 2.0 * u_n_pred - g.u_n, h, kappa, since_entry, on_path,
                      fit.ratio(m.k_n * h * h / g.mu));
  // S12 eq. 16 over the kick interval, not clipped (SSDEM.md sec. 2).
  ahead = ni.accounted_ahead;
  energy.d_n = ni.dissipated_J;
  out.force = (ni.f_spring + ni.f_damp) * g.nhat;
  return true;
}

// Pass 2: the dashpots from the rates at the force time predicted with every
// non-dashpot force (`pred`: v_half + h/2 a_springs, w_half + h/2 alpha_springs), the
// sliders (a binding cap sets the stored spring to the cap along the force: it never
// holds more than it can give back), and the entry/exit weight. `half` carries the
// half-step velocities; `state` holds the pass-1 springs and is updated by the sliders.
// `g`: pass 1's geometry without the half-step relative velocity, which half_rates(g,
// w_rel_half) sets, with the half-step relative spin, where the kick interval is cut. `energy` comes in with the springs' energies before the
// step (spring_energy of the old state, put there by pass 1) in d_t, d_r and d_q.
template <class HalfRates>
inline void trapezoid_dashpots(const ContactModel& m, const DampingFit& fit, const PairInput& half,
                               const PairInput& pred, PairGeometry& g, HalfRates&& half_rates,
                               double h, bool accounted, const PairState* old, PairState& state,
                               PairResult& out, bool& sliding, bool& ahead, PairEnergy& energy,
                               double since_entry, bool on_path) {
  const SpringEnergy before{energy.d_t, energy.d_r, energy.d_q};
  sliding = false;
  out.torque_p.setZero();
  out.torque_n.setZero();
  // The pass-1 geometry with the relative velocity at the predicted rates (eq. 1.3).
  PairGeometry gp = g;
  set_contact_velocity(gp, pred.vp, pred.vn, pred.wp, pred.wn);
  NormalImpulse ni;
  if (!trapezoid_normal(m, fit, g, gp.u_n, h, half.kappa, accounted, since_entry, on_path, ni, out, ahead,
                        energy)) {
    release_ended_ahead(m, half, old, state, out, energy);
    return;
  }
  if (m.frictionless()) return;
  const bool cut = ni.t_first != 0.5 * h || ni.t_last != 0.5 * h;
  Vec3 w_rel_half = Vec3::Zero();
  if (cut) half_rates(g, w_rel_half);
  const double f_n = ni.f_spring + ni.f_damp;
  // The friction terms are weighted by phi while they stick (their springs do not vanish
  // at x = 0); a binding cap is mu N itself, already continuous.
  const FrictionContext f{gp,        h,  half.kappa,        ni.phi,  std::abs(f_n), ni.t_first,
                          ni.t_last, &g, w_rel_half,        on_path, cut};
  const double inv_i = half.inv_ip + half.inv_in;
  OwnKick own;
  own.springs = state;
  own.w_r = inv_i;
  own.w_t = 1.0 / g.mu + g.lp * g.lp * half.inv_ip + g.ln * g.ln * half.inv_in;
  const double lever = m.beta * (half.sp * half.sn / (half.sp + half.sn));
  if (m.mu_s > 0.0) {
    const Vec3 f_t = tangential_force_trapezoid(m, f, own.w_t, state.shear, sliding);
    out.force += f_t;
    out.torque_p = g.lp * g.nhat.cross(f_t);
    out.torque_n = g.ln * g.nhat.cross(f_t);
  }
  const Vec3 w_rel = pred.wn - pred.wp;
  const double w_twist = w_rel.dot(g.nhat);
  if (m.mu_r > 0.0) {
    const Vec3 moment = rolling_moment_trapezoid(m, f, w_rel, w_twist, lever, inv_i, state.roll);
    out.torque_p += moment;
    out.torque_n -= moment;
  }
  if (m.mu_t > 0.0 && m.mu_s > 0.0) {
    const double moment = twisting_moment_trapezoid(m, f, w_twist, lever, inv_i, state.twist);
    out.torque_p += moment * g.nhat;
    out.torque_n -= moment * g.nhat;
  }
  friction_energy(m, g, gp.u_t, w_rel, lever, h, out, before, state, energy, &own);
}

// How many pairs ahead pass 2 asks for its particles' records.
constexpr std::int64_t kPrefetchPairs = 8;

// (i, j) as one integer with the same order as the pair.
inline std::uint64_t pair_key(const IndexPair& ij) {
  return (static_cast<std::uint64_t>(ij.first) << 32) | ij.second;
}

std::string fmt(double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.4g", v);
  return buf;
}

// ---- One add_forces call, in parts (Impl methods below).

// What one add_forces call reads: the positions in `p` (the force time) and the rates the
// scheme takes (SSDEM.md sec. 5: the half-step ones for the trapezoid scheme), in the
// contact-local order (sec. 5.7): particle_of[a] is the caller's index of slot a, for the
// caller's acc and ang_acc.
struct StepArrays {
  const Particles& p;
  std::span<const Vec3> v_pred, w_pred, w_half;
  double dt = 0;
  std::span<const std::uint32_t> particle_of;
};

// Per particle, what trapezoid pass 2 reads, packed so that a pair reads two records of
// each array: the rate at the force time predicted with every non-dashpot force, v_half +
// h/2 a (gravity, tides and the pass-1 springs), and the sum of sqrt(mu) over the
// particle's contacts over its mass (for the network factor kappa); with friction also
// the predicted spin w_half + h/2 alpha, 1/I and the radius (the half-step spin only a cut
// kick interval needs, and it is read there).
struct PredictedRate {
  Vec3 v_pred;
  double q_over_m = 0;
};
struct PredictedSpin {
  Vec3 w_pred;
  double inv_inertia = 0, radius_m = 0;  // 1/I, kg^-1 m^-2
};

// Tunnelling guard (SSDEM.md sec. 9): the largest h |v - v_cm| / r over the particles and
// its id (serial, index order).
void tunnelling_fraction(const StepArrays& a, ContactStepStats& stats) {
  const Particles& p = a.p;
  const std::size_t n = p.size();
  Vec3 mv = Vec3::Zero();
  double mass = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    mv += p.mass_kg[i] * a.v_pred[i];
    mass += p.mass_kg[i];
  }
  const Vec3 v_cm = mass > 0.0 ? Vec3(mv / mass) : Vec3(Vec3::Zero());
  for (std::size_t i = 0; i < n; ++i) {
    const double q = a.dt * (a.v_pred[i] - v_cm).norm() / p.radius_m[i];
    if (q > stats.max_step_fraction) {
      stats.max_step_fraction = q;
      stats.max_step_id = p.id[i];
    }
  }
}

}  // namespace

struct ContactSolver::Impl {
  ContactModel model;
  DampingFit normal_fit;  // trapezoid: the restitution-fitted normal dashpot
  ContactSearchBuffers search;
  std::vector<IndexPair> pairs, prev_pairs;
  std::vector<PairState> state, prev_state;
  std::vector<std::int64_t> match;       // index into prev_state, or -1
  std::vector<std::uint64_t> prev_ids;   // particle ids the prev_pairs indices refer to
  bool have_prev = false;
  std::optional<ContactHistory> pending;  // from set_history, bound on the next step
  std::vector<Vec3> force, torque_p, torque_n;  // per pair (torques only with friction)
  std::vector<double> overlap_fraction;
  std::vector<PairEnergy> energy;   // per pair (SSDEM.md sec. 8)
  std::vector<std::uint8_t> prev_matched;  // per previous contact: found again this step
  std::vector<double> since_entry;  // per pair (trapezoid): time since a contact began on the drift, else 0
  std::vector<std::uint8_t> flags;  // bit 0 sliding, bit 1 p is the pair's second index
  // Per slot: its pairs, particle_pairs[pair_start[a] .. pair_start[a + 1]), in the caller's
  // index order (build_index).
  std::vector<std::uint32_t> pair_start, pair_head, pair_fill, particle_pairs;
  std::vector<IndexPair> indexed_pairs;  // the pairs the index was built for
  bool index_valid = false;              // false once the slots change
  // The contact-local order (SSDEM.md sec. 5.7): the solver works on copies of the caller's
  // arrays in Morton order, slot a holding the caller's particle particle_of[a], so that a
  // contact's two particles are near in memory. Made anew every kOrderRefreshSteps steps.
  // Results do not depend on it: pairs are computed each on its own, and every sum over
  // pairs, the tally and the moves of prepare_step run in the caller's index order.
  std::vector<std::uint32_t> particle_of, slot_of;
  std::uint64_t steps_in_order = 0, steps_to_refresh = 0;
  bool caller_order = true;  // the slots are the caller's indices: no copies
  Particles local;  // id, mass, radius, position; velocity in prepare_step
  std::vector<Vec3> local_v_pred, local_w_pred, local_w_half;
  std::vector<std::pair<std::uint64_t, std::uint32_t>> morton_keyed;
  std::vector<PairEnergy> caller_energy;  // tally: per caller index, its pairs' energies

  std::vector<SpringGeometry> geometry;         // per pair (trapezoid pass 1 -> pass 2), with friction
  std::vector<NormalGeometry> normal_geometry;  // the same without friction
  std::vector<double> pair_sqrt_mu;             // per pair (trapezoid): sqrt(mu), for kappa
  std::vector<PredictedRate> predicted_rate;    // per particle (trapezoid pass 1 -> pass 2)
  std::vector<PredictedSpin> predicted_spin;    // the same, with friction
  // Trapezoid: id pairs (lower, higher) ended ahead of their exit at the last step, sorted.
  std::vector<std::pair<std::uint64_t, std::uint64_t>> ended_ahead;
  // prepare_step (SSDEM.md sec. 5.4): the pairs found there, for the add_forces that
  // follows, and per pair the age of a contact moved onto the oscillator's path (else 0).
  bool prepared = false;
  double prepare_search_s = 0.0;
  std::vector<double> entry_s, entry_shift_m;

  ContactHistory id_history() const;
  void bind_history(const ContactHistory& h, const Particles& p);
  void order_for_step(const Particles& p);
  void gather(const Particles& p, bool with_velocity);
  // The canonical key of a pair of slots: the caller's (i, j), i < j, by which the moves
  // and the pairs named are ordered.
  std::uint64_t caller_key(const IndexPair& ab) const {
    const std::uint64_t i = particle_of[ab.first], j = particle_of[ab.second];
    return (std::min(i, j) << 32) | std::max(i, j);
  }
  void build_index(std::size_t n);
  [[gnu::always_inline]] inline void sum_pair_terms(std::size_t i, bool friction, Vec3& f, Vec3& t,
                                                     double* q_sum = nullptr) const;
  // body(i) for every particle with a contact (threaded; each i writes only its own slots).
  template <class Body>
  void for_each_particle_in_contact(std::size_t n, Body&& body) const {
    for_each_index(n, [&](std::size_t i) {
      if (pair_start[i] != pair_start[i + 1]) body(i);
    });
  }
  void accumulate(const Particles& p, bool friction, std::span<Vec3> acc, std::span<Vec3> ang_acc);
  void predict(const StepArrays& a, std::span<const Vec3> acc, std::span<const Vec3> ang_acc);

  // Parts of add_forces.
  SpringEnergy match_history(const Particles& p);
  void resize_per_pair(bool friction);
  [[gnu::always_inline]] inline PairInput pair_input(const StepArrays& a, std::size_t k, bool& flip) const;
  const PairState* old_state(std::size_t k) const;
  void store(std::size_t k, const PairResult& r, std::uint8_t pair_flags);
  void pkdgrav_pass(const StepArrays& a);
  void trapezoid_spring_pass(const StepArrays& a);
  void trapezoid_dashpot_pass(const StepArrays& a, double& max_kappa);
  void tally(const Particles& p, std::uint64_t step, ContactStepStats& stats);
};

// Per slot: its pairs in the caller's index order, the order the sums ran in before the
// contact-local order: the pairs with a partner of higher caller index first (the head,
// which ends at pair_head[a]), then those with a lower one, each by the partner's index. So
// a sum over a particle's pairs does not depend on the slots (and the pkdgrav scheme's
// results stay bit for bit). An entry is 2 k + 1 where the slot is pair k's first, else 2 k.
void ContactSolver::Impl::build_index(std::size_t n) {
  // Kept while the pairs and the slots are those it was built for (most steps of a pile).
  if (index_valid && pair_start.size() == n + 1 && indexed_pairs == pairs) return;
  const std::size_t n_pairs = pairs.size();
  if (n_pairs >= (std::size_t{1} << 31))  // an entry packs 2 k + 1 in 32 bits
    throw Error("contacts: " + std::to_string(n_pairs) + " contacts, more than the 2^31 - 1 the solver indexes");
  index_valid = true;
  indexed_pairs = pairs;
  pair_start.assign(n + 1, 0);
  for (const auto& [a, b] : pairs) {
    ++pair_start[a + 1];
    ++pair_start[b + 1];
  }
  for (std::size_t a = 0; a < n; ++a) pair_start[a + 1] += pair_start[a];
  pair_fill.assign(pair_start.begin(), pair_start.end() - 1);
  particle_pairs.resize(2 * n_pairs);
  // The slot as first (partners ascending: the pairs are sorted), then as second: in the
  // caller's order (slot = caller index) that is already the order above.
  for (std::size_t k = 0; k < n_pairs; ++k)
    particle_pairs[pair_fill[pairs[k].first]++] = static_cast<std::uint32_t>(2 * k + 1);
  pair_head.assign(pair_fill.begin(), pair_fill.end());
  for (std::size_t k = 0; k < n_pairs; ++k)
    particle_pairs[pair_fill[pairs[k].second]++] = static_cast<std::uint32_t>(2 * k);
  if (caller_order) return;
  // Else each entry keyed (other < self, other) by the partner's caller index and sorted by
  // insertion (a particle has a few contacts), the key packed above the entry.
  for_each_index(n, [&](std::size_t a) {
    const std::uint64_t self = particle_of[a];
    std::uint32_t* list = particle_pairs.data() + pair_start[a];
    const std::size_t len = pair_start[a + 1] - pair_start[a];
    auto key = [&](std::uint32_t e) {
      const IndexPair& ab = pairs[e >> 1];
      const std::uint64_t other = particle_of[(e & 1) ? ab.second : ab.first];
      return (static_cast<std::uint64_t>(other < self) << 63) | (other << 32) | e;
    };
    std::uint64_t keyed[kSortedDegree];
    std::size_t head = 0;
    if (len > kSortedDegree) {  // a rare crowd
      std::sort(list, list + len, [&](std::uint32_t x, std::uint32_t y) { return key(x) < key(y); });
      while (head < len && !(key(list[head]) >> 63)) ++head;
    } else {
      for (std::size_t q = 0; q < len; ++q) {
        const std::uint64_t kk = key(list[q]);
        head += !(kk >> 63);
        std::size_t r = q;
        for (; r > 0 && keyed[r - 1] > kk; --r) keyed[r] = keyed[r - 1];
        keyed[r] = kk;
      }
      for (std::size_t q = 0; q < len; ++q) list[q] = static_cast<std::uint32_t>(keyed[q]);
    }
    pair_head[a] = pair_start[a] + static_cast<std::uint32_t>(head);
  });
}

// Slot a's sum of its pair terms in build_index's order (independent of the thread count
// and of the slots): p of a pair gets +force and torque_p; n gets -force and torque_n.
// (Sums in locals, stored once: through the references every += went to memory.)
inline void ContactSolver::Impl::sum_pair_terms(std::size_t a, bool friction, Vec3& f_out, Vec3& t_out,
                                                double* q_sum) const {
  Vec3 f = Vec3::Zero(), t = Vec3::Zero();
  double q = 0.0;
  for (std::uint32_t s = pair_start[a]; s < pair_start[a + 1]; ++s) {
    const std::uint32_t e = particle_pairs[s], k = e >> 1;
    const bool a_is_p = (e & 1) != ((flags[k] & 2) != 0);
    if (a_is_p) f += force[k]; else f -= force[k];
    if (friction) t += a_is_p ? torque_p[k] : torque_n[k];
    if (q_sum) q += pair_sqrt_mu[k];
  }
  f_out = f;
  t_out = t;
  if (q_sum) *q_sum = q;
}

// Adds force/m and torque/I of every particle's contacts to the caller's acc and ang_acc
// (p: the local copy; slot a is the caller's particle_of[a]).
// In the contact-local order also each particle's share of the pairs' energies for tally,
// in caller_energy.
void ContactSolver::Impl::accumulate(const Particles& p, bool friction, std::span<Vec3> acc,
                                     std::span<Vec3> ang_acc) {
  if (!caller_order) caller_energy.assign(p.size(), PairEnergy{});
  for_each_particle_in_contact(p.size(), [&](std::size_t a) {
    Vec3 f, t;
    sum_pair_terms(a, friction, f, t);
    const std::uint32_t i = particle_of[a];
    acc[i] += f / p.mass_kg[a];
    if (friction) ang_acc[i] += t / sphere_inertia_kg_m2(p.mass_kg[a], p.radius_m[a]);
    if (caller_order) return;  // tally sums them in its pass over the pairs
    // The energies of its pairs with a partner of higher caller index (the head of its
    // build_index list): tally sums these over the caller's order, independent of the slots.
    PairEnergy sum;
    for (std::uint32_t q = pair_start[a]; q < pair_head[a]; ++q) sum += energy[particle_pairs[q] >> 1];
    caller_energy[i] = sum;
  });
}

// Trapezoid, after pass 1: each particle's predicted rates (PredictedRate, PredictedSpin)
// from the pass-1 springs and the incoming acc and ang_acc (gravity and tides), for the
// particles in contact.
void ContactSolver::Impl::predict(const StepArrays& a, std::span<const Vec3> acc,
                                  std::span<const Vec3> ang_acc) {
  const Particles& p = a.p;
  const bool friction = !model.frictionless();
  const double half_h = 0.5 * a.dt;
  predicted_rate.resize(p.size());
  if (friction) predicted_spin.resize(p.size());
  for_each_particle_in_contact(p.size(), [&](std::size_t i) {
    Vec3 f, t;
    double q_sum = 0.0;
    sum_pair_terms(i, friction, f, t, &q_sum);
    const double m = p.mass_kg[i];
    const std::uint32_t caller = a.particle_of[i];  // acc and ang_acc are in the caller's order
    predicted_rate[i] = PredictedRate{a.v_pred[i] + half_h * (acc[caller] + f / m), q_sum / m};
    if (friction) {
      const double r = p.radius_m[i], inv_inertia = 1.0 / sphere_inertia_kg_m2(m, r);
      predicted_spin[i] =
          PredictedSpin{a.w_pred[i] + half_h * (ang_acc[caller] + t * inv_inertia), inv_inertia, r};
    }
  });
}

namespace {
// The pairs of the last step whose two slots are more than `near` apart under slot_of_caller
// (caller index -> slot): those whose two particles' records are unlikely to share the cache.
std::size_t far_pairs(std::span<const IndexPair> last, std::span<const std::uint32_t> particle_of,
                      std::span<const std::uint32_t> slot_of_caller, std::int64_t near) {
  std::size_t far = 0;
  for (const auto& [a, b] : last) {
    const std::int64_t sa = slot_of_caller[particle_of[a]], sb = slot_of_caller[particle_of[b]];
    far += static_cast<std::size_t>(std::abs(sa - sb) > near);
  }
  return far;
}
}  // namespace

// Chooses the slots: the caller's own order (no copies) or the Morton order, whichever
// leaves fewer of the last step's pairs far apart (by more than n / 8); first the caller's,
// judged again at the next step (when the pairs are known), then every kOrderRefreshSteps
// steps. A run's index
// order is random in space (its aggregates gather particles from all over the starting
// cloud), a built pile's often is not. The caller's order while a position is not finite.
void ContactSolver::Impl::order_for_step(const Particles& p) {
  const std::size_t n = p.size();
  if (particle_of.size() == n && ++steps_in_order < steps_to_refresh) return;
  if (n >= (std::size_t{1} << 31))  // build_index packs a caller index in 31 bits
    throw Error("contacts: " + std::to_string(n) + " particles, more than the 2^31 - 1 the solver indexes");
  steps_in_order = 0;
  std::vector<std::uint32_t> identity(n);
  for (std::size_t a = 0; a < n; ++a) identity[a] = static_cast<std::uint32_t>(a);
  std::vector<std::uint32_t> order = identity;
  const bool finite = std::all_of(p.position_m.begin(), p.position_m.end(),
                                  [](const Vec3& x) { return x.allFinite(); });
  if (particle_of.size() != n) {
    steps_to_refresh = 1;  // the pairs are not known yet
  } else {
    steps_to_refresh = kOrderRefreshSteps;
    if (finite) {
      gravity_cell::sort_keys_morton(p.position_m, morton_keyed);
      std::vector<std::uint32_t> morton_slot_of(n);
      for (std::size_t a = 0; a < n; ++a) morton_slot_of[morton_keyed[a].second] = static_cast<std::uint32_t>(a);
      const std::span<const IndexPair> last = model.frictionless() ? pairs : prev_pairs;
      const std::int64_t near = model.local_order_reach;
      // Worth its copies (~ n scattered writes) only when it saves more scattered reads
      // (~ 4 passes over the far pairs): not in a sparse cloud, where few particles touch.
      const std::size_t far_morton = far_pairs(last, particle_of, morton_slot_of, near);
      if (far_pairs(last, particle_of, identity, near) > far_morton + n / 8)
        for (std::size_t a = 0; a < n; ++a) order[a] = morton_keyed[a].second;
    }
  }
  caller_order = order == identity;
  if (order == particle_of) return;
  particle_of.swap(order);
  index_valid = false;
  slot_of.resize(n);
  for (std::size_t a = 0; a < n; ++a) slot_of[particle_of[a]] = static_cast<std::uint32_t>(a);
  search.reset();  // its list is over the old slots; the history follows by id (match_history)
}

// The caller's particles into their slots (a pass in the caller's order: reads in sequence,
// measured faster here than writes in sequence).
void ContactSolver::Impl::gather(const Particles& p, bool with_velocity) {
  const std::size_t n = p.size();
  local.id.resize(n);
  local.mass_kg.resize(n);
  local.radius_m.resize(n);
  local.position_m.resize(n);
  if (with_velocity) local.velocity_m_s.resize(n);
  for_each_index(n, [&](std::size_t i) {
    const std::uint32_t a = slot_of[i];
    local.id[a] = p.id[i];
    local.mass_kg[a] = p.mass_kg[i];
    local.radius_m[a] = p.radius_m[i];
    local.position_m[a] = p.position_m[i];
    if (with_velocity) local.velocity_m_s[a] = p.velocity_m_s[i];
  });
}

void ContactSolver::prepare_step(Particles& caller, double dt) {
  Impl& s = *impl_;
  s.prepared = false;
  if (s.model.scheme != ContactScheme::trapezoid) return;
  const auto t0 = std::chrono::steady_clock::now();
  s.order_for_step(caller);
  if (!s.caller_order) s.gather(caller, true);
  Particles& p = s.caller_order ? caller : s.local;
  find_overlapping_pairs(p.position_m, p.radius_m, s.search, s.pairs);
  const std::size_t n_pairs = s.pairs.size();
  s.entry_s.assign(n_pairs, 0.0);
  s.entry_shift_m.assign(n_pairs, 0.0);
  // Each contact begun on the drift: its age d (the chord's root), and how far the chord
  // ran past the path, x - X(d) (>= 0: the contact force only slows the approach).
  for_each_index(n_pairs, [&](std::size_t k) {
    auto [i, j] = s.pairs[k];
    if (s.particle_of[i] > s.particle_of[j]) std::swap(i, j);  // the caller's (i, j)
    const Vec3 rho = p.position_m[j] - p.position_m[i], v_rel = p.velocity_m_s[j] - p.velocity_m_s[i];
    const double reach = p.radius_m[i] + p.radius_m[j];
    const double d = time_since_entry(rho, v_rel, reach, dt);  // 0 for most: overlapping one step back
    if (!(d > 0.0)) return;
    // The normal approach speed (spins add nothing along the normal) and the pair's oscillator.
    const double dist = rho.norm(), x = reach - dist, v0 = -v_rel.dot(rho) / dist;
    if (!(v0 > 0.0)) return;
    const double mu = p.mass_kg[i] * p.mass_kg[j] / (p.mass_kg[i] + p.mass_kg[j]);
    const double gamma = 0.5 * s.model.damping_n_per_sqrt_kg / std::sqrt(mu), w2 = s.model.k_n / mu;
    const OscillatorPath path = oscillator_path(w2, gamma, v0, d);
    if (!(path.x > 0.0) || !(x > path.x)) return;
    s.entry_s[k] = d;
    s.entry_shift_m[k] = x - path.x;
  });
  // Move each such pair apart along its normal, about its centre of mass, in the order of
  // the caller's (i, j) (the same for any thread count and slots); the relative tangential
  // velocity is scaled by rho / (rho + shift), so the pair's orbital angular momentum
  // mu rho x v_rel is kept.
  std::vector<std::uint32_t> to_move;
  for (std::size_t k = 0; k < n_pairs; ++k)
    if (s.entry_shift_m[k] > 0.0) to_move.push_back(static_cast<std::uint32_t>(k));
  std::sort(to_move.begin(), to_move.end(), [&](std::uint32_t x, std::uint32_t y) {
    return s.caller_key(s.pairs[x]) < s.caller_key(s.pairs[y]);
  });
  const bool moved = !to_move.empty();
  for (const std::uint32_t k : to_move) {
    const double shift = s.entry_shift_m[k];
    auto [i, j] = s.pairs[k];
    if (s.particle_of[i] > s.particle_of[j]) std::swap(i, j);
    const Vec3 rho = p.position_m[j] - p.position_m[i];
    const double dist = rho.norm();
    const Vec3 n = rho / dist;
    const double mi = p.mass_kg[i], mj = p.mass_kg[j], m = mi + mj;
    p.position_m[i] -= (mj / m * shift) * n;
    p.position_m[j] += (mi / m * shift) * n;
    const Vec3 v_rel = p.velocity_m_s[j] - p.velocity_m_s[i];
    const Vec3 dv = (-shift / (dist + shift)) * (v_rel - v_rel.dot(n) * n);
    p.velocity_m_s[i] -= (mj / m) * dv;
    p.velocity_m_s[j] += (mi / m) * dv;
  }
  if (!s.caller_order)
    for (const std::uint32_t k : to_move)  // back to the caller
      for (const std::uint32_t a : {s.pairs[k].first, s.pairs[k].second}) {
      caller.position_m[s.particle_of[a]] = p.position_m[a];
      caller.velocity_m_s[s.particle_of[a]] = p.velocity_m_s[a];
    }
  if (moved) {
    // A moved sphere may part from, or touch, a third: the pairs again (the list is
    // reused), each moved pair keeping its age (both lists are sorted by (i, j)).
    std::vector<IndexPair> before;
    before.swap(s.pairs);
    std::vector<double> age;
    age.swap(s.entry_s);
    find_overlapping_pairs(p.position_m, p.radius_m, s.search, s.pairs);
    s.entry_s.assign(s.pairs.size(), 0.0);
    for (std::size_t a = 0, b = 0; a < before.size() && b < s.pairs.size();) {
      if (before[a] < s.pairs[b]) {
        ++a;
      } else if (s.pairs[b] < before[a]) {
        ++b;
      } else {
        s.entry_s[b++] = age[a++];
      }
    }
  }
  s.prepared = true;
  s.prepare_search_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

ContactHistory ContactSolver::Impl::id_history() const {
  if (pending) return *pending;
  ContactHistory h;
  const std::size_t n = prev_pairs.size();
  std::vector<std::size_t> order(n);
  for (std::size_t k = 0; k < n; ++k) order[k] = k;
  auto key = [&](std::size_t k) {
    const std::uint64_t a = prev_ids[prev_pairs[k].first], b = prev_ids[prev_pairs[k].second];
    return std::pair(std::min(a, b), std::max(a, b));
  };
  std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return key(a) < key(b); });
  for (std::size_t k : order) {
    const auto [a, b] = key(k);
    h.id_a.push_back(a);
    h.id_b.push_back(b);
    h.shear_m.push_back(prev_state[k].shear);
    h.normal_prev.push_back(prev_state[k].normal_prev);
    h.roll_rad.push_back(prev_state[k].roll);
    h.twist_rad.push_back(prev_state[k].twist);
  }
  return h;
}

// Maps id-keyed history onto the current particle indices (unknown ids dropped).
void ContactSolver::Impl::bind_history(const ContactHistory& h, const Particles& p) {
  std::unordered_map<std::uint64_t, std::uint32_t> index_of;
  index_of.reserve(p.size());
  for (std::uint32_t i = 0; i < p.size(); ++i) index_of.emplace(p.id[i], i);
  std::vector<std::pair<IndexPair, PairState>> bound;
  bound.reserve(h.size());
  for (std::size_t k = 0; k < h.size(); ++k) {
    const auto a = index_of.find(h.id_a[k]), b = index_of.find(h.id_b[k]);
    if (a == index_of.end() || b == index_of.end()) continue;
    const std::uint32_t i = std::min(a->second, b->second), j = std::max(a->second, b->second);
    bound.push_back({IndexPair(i, j), PairState{h.shear_m[k], h.normal_prev[k], h.roll_rad[k],
                                                h.twist_rad[k]}});
  }
  std::sort(bound.begin(), bound.end(),
            [](const auto& x, const auto& y) { return x.first < y.first; });
  prev_pairs.clear();
  prev_state.clear();
  for (const auto& [ij, s] : bound) {
    prev_pairs.push_back(ij);
    prev_state.push_back(s);
  }
  prev_ids = p.id;
  have_prev = true;
}

ContactSolver::ContactSolver(const ContactModel& model) : impl_(std::make_unique<Impl>()) {
  impl_->model = model;
  // zeta = gamma / omega_0 = damping_n_per_sqrt_kg / (2 sqrt(k_n)), the same for every pair.
  if (model.scheme == ContactScheme::trapezoid && model.k_n > 0.0)
    impl_->normal_fit = DampingFit(model.damping_n_per_sqrt_kg / (2.0 * std::sqrt(model.k_n)));
}
ContactSolver::~ContactSolver() = default;
ContactSolver::ContactSolver(ContactSolver&&) noexcept = default;
ContactSolver& ContactSolver::operator=(ContactSolver&&) noexcept = default;

const ContactModel& ContactSolver::model() const { return impl_->model; }

ContactHistory ContactSolver::history() const {
  ContactHistory h = impl_->model.frictionless() ? ContactHistory{} : impl_->id_history();
  for (const auto& [a, b] : impl_->ended_ahead) {  // also without friction: they change the next force
    h.ended_ahead_a.push_back(a);
    h.ended_ahead_b.push_back(b);
  }
  return h;
}

void ContactSolver::set_history(const ContactHistory& h) {
  const std::size_t n = h.size();
  if (h.id_b.size() != n || h.shear_m.size() != n || h.normal_prev.size() != n ||
      h.roll_rad.size() != n || h.twist_rad.size() != n)
    throw Error("contact history: arrays of unequal length (id_a has " + std::to_string(n) + ")");
  for (std::size_t k = 0; k < n; ++k) {
    if (!(h.id_a[k] < h.id_b[k]))
      throw Error("contact history: entry " + std::to_string(k) + " has id_a = " +
                  std::to_string(h.id_a[k]) + " not below id_b = " + std::to_string(h.id_b[k]));
    const double nn = h.normal_prev[k].norm();
    if (!h.shear_m[k].allFinite() || !h.roll_rad[k].allFinite() || !std::isfinite(h.twist_rad[k]) ||
        !(std::abs(nn - 1.0) < 1e-6))
      throw Error("contact history: entry " + std::to_string(k) + " (ids " +
                  std::to_string(h.id_a[k]) + ", " + std::to_string(h.id_b[k]) +
                  ") has a non-finite value or a normal_prev that is not a unit vector");
  }
  // Keep the history() contract (sorted by (id_a, id_b)) and reject duplicate pairs.
  std::vector<std::size_t> order(n);
  for (std::size_t k = 0; k < n; ++k) order[k] = k;
  std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
    return std::pair(h.id_a[a], h.id_b[a]) < std::pair(h.id_a[b], h.id_b[b]);
  });
  ContactHistory sorted;
  for (std::size_t q = 0; q < n; ++q) {
    const std::size_t k = order[q];
    if (q > 0 && h.id_a[k] == sorted.id_a.back() && h.id_b[k] == sorted.id_b.back())
      throw Error("contact history: the pair of ids " + std::to_string(h.id_a[k]) + ", " +
                  std::to_string(h.id_b[k]) + " appears twice");
    sorted.id_a.push_back(h.id_a[k]);
    sorted.id_b.push_back(h.id_b[k]);
    sorted.shear_m.push_back(h.shear_m[k]);
    sorted.normal_prev.push_back(h.normal_prev[k]);
    sorted.roll_rad.push_back(h.roll_rad[k]);
    sorted.twist_rad.push_back(h.twist_rad[k]);
  }
  impl_->pending = std::move(sorted);
  impl_->have_prev = false;
  impl_->prev_pairs.clear();
  impl_->prev_state.clear();
  if (impl_->model.frictionless()) impl_->pending.reset();
  // The contacts the last step ended ahead of their exit (by id: no binding needed).
  if (h.ended_ahead_a.size() != h.ended_ahead_b.size())
    throw Error("contact history: ended_ahead_a has " + std::to_string(h.ended_ahead_a.size()) +
                " entries, ended_ahead_b " + std::to_string(h.ended_ahead_b.size()));
  impl_->ended_ahead.clear();
  for (std::size_t k = 0; k < h.ended_ahead_a.size(); ++k) {
    if (!(h.ended_ahead_a[k] < h.ended_ahead_b[k]))
      throw Error("contact history: ended_ahead entry " + std::to_string(k) + " has id_a = " +
                  std::to_string(h.ended_ahead_a[k]) + " not below id_b = " + std::to_string(h.ended_ahead_b[k]));
    impl_->ended_ahead.emplace_back(h.ended_ahead_a[k], h.ended_ahead_b[k]);
  }
  std::sort(impl_->ended_ahead.begin(), impl_->ended_ahead.end());
}

// Finds each pair's history: a linear merge of the sorted (i, j) lists when the particle
// order is unchanged, else bind the id-keyed history first. Returns the springs of the
// contacts that ended since the last step (they let go: dissipated).
SpringEnergy ContactSolver::Impl::match_history(const Particles& p) {
  SpringEnergy ended;
  if (pending) {
    const ContactHistory h = *pending;
    pending.reset();
    bind_history(h, p);
  } else if (have_prev && prev_ids != p.id) {
    const ContactHistory h = id_history();
    bind_history(h, p);
  }
  const std::size_t n_pairs = pairs.size();
  match.resize(n_pairs);
  const std::size_t n_prev = have_prev ? prev_pairs.size() : 0;
  std::size_t q = 0;
  for (std::size_t k = 0; k < n_pairs; ++k) {
    const std::uint64_t key = pair_key(pairs[k]);
    while (q < n_prev && pair_key(prev_pairs[q]) < key) ++q;
    match[k] = (q < n_prev && pair_key(prev_pairs[q]) == key) ? static_cast<std::int64_t>(q) : -1;
  }
  prev_matched.assign(n_prev, 0);
  for (std::size_t k = 0; k < n_pairs; ++k)
    if (match[k] >= 0) prev_matched[static_cast<std::size_t>(match[k])] = 1;
  // In the caller's (i, j) order, each pair from its lower caller index (independent of the slots).
  std::vector<std::uint32_t> gone;
  for (std::size_t q2 = 0; q2 < n_prev; ++q2)
    if (!prev_matched[q2]) gone.push_back(static_cast<std::uint32_t>(q2));
  std::sort(gone.begin(), gone.end(), [&](std::uint32_t x, std::uint32_t y) {
    return caller_key(prev_pairs[x]) < caller_key(prev_pairs[y]);
  });
  for (const std::uint32_t q2 : gone) {
    auto [i, j] = prev_pairs[q2];
    if (particle_of[i] > particle_of[j]) std::swap(i, j);
    const double ri = p.radius_m[i], rj = p.radius_m[j];
    const double l2 = std::pow(model.beta * ri * rj / (ri + rj), 2);
    const PairState& st = prev_state[q2];
    ended.tangential_J += 0.5 * model.k_t * st.shear.squaredNorm();
    ended.rolling_J += 0.5 * model.k_n * l2 * st.roll.squaredNorm();
    ended.twisting_J += model.k_t * l2 * st.twist * st.twist;
  }
  state.resize(n_pairs);
  return ended;
}

void ContactSolver::Impl::resize_per_pair(bool friction) {
  const std::size_t n_pairs = pairs.size();
  force.resize(n_pairs);
  if (friction) {
    torque_p.resize(n_pairs);
    torque_n.resize(n_pairs);
  }
  overlap_fraction.resize(n_pairs);
  energy.resize(n_pairs);
  flags.resize(n_pairs);
}

// Pair k oriented p = lower id (flip: p is the pair's second index).
inline PairInput ContactSolver::Impl::pair_input(const StepArrays& a, std::size_t k, bool& flip) const {
  const auto [i, j] = pairs[k];
  flip = a.p.id[i] > a.p.id[j];
  const std::uint32_t u = flip ? j : i, v = flip ? i : j;
  return PairInput{a.p.position_m[u], a.p.position_m[v], a.v_pred[u], a.v_pred[v], a.w_pred[u],
                   a.w_pred[v],       a.w_half[u],       a.w_half[v], a.p.radius_m[u], a.p.radius_m[v],
                   a.p.mass_kg[u],    a.p.mass_kg[v]};
}

// The history of pair k (null for a new contact or without friction).
const PairState* ContactSolver::Impl::old_state(std::size_t k) const {
  if (!model.frictionless() && match[k] >= 0) return &prev_state[static_cast<std::size_t>(match[k])];
  return nullptr;
}

void ContactSolver::Impl::store(std::size_t k, const PairResult& r, std::uint8_t pair_flags) {
  force[k] = r.force;
  if (!model.frictionless()) {
    torque_p[k] = r.torque_p;
    torque_n[k] = r.torque_n;
  }
  flags[k] = pair_flags;
}

// PKDGRAV scheme (SSDEM.md sec. 5.1): one pass of the per-contact law.
void ContactSolver::Impl::pkdgrav_pass(const StepArrays& a) {
  const bool friction = !model.frictionless();
  for_each_index(pairs.size(), [&](std::size_t k) {
    bool flip = false;
    const PairInput in = pair_input(a, k, flip);
    PairState dummy;
    PairResult result;
    bool sliding = false;
    overlap_fraction[k] = pair_law_pkdgrav(model, in, a.dt, old_state(k), friction ? state[k] : dummy,
                                           result, sliding, energy[k]);
    store(k, result, static_cast<std::uint8_t>((sliding ? 1 : 0) | (flip ? 2 : 0)));
  });
}

// Trapezoid pass 1: the springs (increments from the half-step velocities), the geometry
// pass 2 reuses, and the time since each contact begun on the drift began.
void ContactSolver::Impl::trapezoid_spring_pass(const StepArrays& a) {
  const std::size_t n_pairs = pairs.size();
  since_entry.resize(n_pairs);
  pair_sqrt_mu.resize(n_pairs);
  const Particles& p = a.p;
  if (model.frictionless()) {  // the normal spring only: no spins, no stored springs
    normal_geometry.resize(n_pairs);
    for_each_index(n_pairs, [&](std::size_t k) {
      const auto [i, j] = pairs[k];
      const bool flip = p.id[i] > p.id[j];
      const std::uint32_t u = flip ? j : i, v = flip ? i : j;
      const Vec3 rho = p.position_m[v] - p.position_m[u], v_rel = a.v_pred[v] - a.v_pred[u];
      const double sp = p.radius_m[u], sn = p.radius_m[v], d = rho.norm();
      NormalGeometry& g = normal_geometry[k];
      g.nhat = rho * (1.0 / d);
      g.x = sp + sn - d;
      g.u_n = v_rel.dot(g.nhat);
      g.mu = p.mass_kg[u] * p.mass_kg[v] / (p.mass_kg[u] + p.mass_kg[v]);
      pair_sqrt_mu[k] = std::sqrt(g.mu);
      overlap_fraction[k] = g.x / std::min(sp, sn);
      force[k] = (-model.k_n * g.x) * g.nhat;
      flags[k] = flip ? 2 : 0;
      // entry_s > 0: moved onto the oscillator's path at that age (prepare_step).
      since_entry[k] = entry_s[k] > 0.0 ? entry_s[k] : time_since_entry(rho, v_rel, sp + sn, a.dt);
    });
    return;
  }
  geometry.resize(n_pairs);
  for_each_index(n_pairs, [&](std::size_t k) {
    bool flip = false;
    const PairInput in = pair_input(a, k, flip);
    PairResult result;
    PairGeometry g;
    SpringEnergy before;
    overlap_fraction[k] =
        trapezoid_springs(model, in, a.dt, old_state(k), state[k], result, g, before, entry_s[k]);
    geometry[k] = SpringGeometry{NormalGeometry{g.nhat, g.x, g.u_n, g.mu}, g.lp, g.ln};
    pair_sqrt_mu[k] = g.sqrt_mu;
    energy[k] = PairEnergy{0.0, before.tangential_J, before.rolling_J, before.twisting_J, 0.0};
    since_entry[k] = entry_s[k] > 0.0 ? entry_s[k] : time_since_entry(in, a.dt);
    store(k, result, static_cast<std::uint8_t>(flip ? 2 : 0));
  });
}

// Trapezoid pass 2: the network factors (SSDEM.md sec. 5.3: kappa = sqrt(mu) (q_i/m_i +
// q_j/m_j), q the particle's sum of sqrt(mu) over its contacts, the row-sum (Gershgorin)
// bound of the contact-space stiffness, 1 for an isolated pair); the dashpots at the rates
// predicted with the pass-1 springs (predict), sliders, entry/exit weights; then
// the pairs ended ahead of their exit. Without friction only the normal rate is predicted.
void ContactSolver::Impl::trapezoid_dashpot_pass(const StepArrays& a, double& max_kappa) {
  const bool friction = !model.frictionless();
  const Particles& p = a.p;
  const std::int64_t n_pairs_i = static_cast<std::int64_t>(pairs.size());
  double max_k = 0.0;
#ifdef _OPENMP
#pragma omp parallel for schedule(static) if (n_pairs_i >= kParallelMinItems) reduction(max : max_k)
#endif
  for (std::int64_t kk = 0; kk < n_pairs_i; ++kk) {
    const std::size_t k = static_cast<std::size_t>(kk);
    if (kPrefetchPairs > 0 && kk + kPrefetchPairs < n_pairs_i) {  // the records a few pairs ahead
      const auto [i_ahead, j_ahead] = pairs[k + kPrefetchPairs];
      __builtin_prefetch(&predicted_rate[i_ahead]);
      __builtin_prefetch(&predicted_rate[j_ahead]);
      if (friction) {
        __builtin_prefetch(&predicted_spin[i_ahead]);
        __builtin_prefetch(&predicted_spin[j_ahead]);
      }
    }
    const auto [i, j] = pairs[k];
    const bool flip = (flags[k] & 2) != 0;
    const std::uint32_t u = flip ? j : i, v = flip ? i : j;
    const PredictedRate &rp = predicted_rate[u], &rn = predicted_rate[v];
    const double kappa = std::max(1.0, pair_sqrt_mu[k] * (rp.q_over_m + rn.q_over_m));
    max_k = std::max(max_k, kappa);
    const bool accounted =
        !ended_ahead.empty() &&
        std::binary_search(ended_ahead.begin(), ended_ahead.end(),
                           std::pair(std::min(p.id[i], p.id[j]), std::max(p.id[i], p.id[j])));
    const bool on_path = entry_s[k] > 0.0;  // moved onto the oscillator's path (prepare_step)
    PairResult result;
    bool sliding = false, ahead = false;
    if (!friction) {
      const PairGeometry g = stored_geometry(normal_geometry[k], pair_sqrt_mu[k]);
      NormalImpulse ni;
      trapezoid_normal(model, normal_fit, g, (rn.v_pred - rp.v_pred).dot(g.nhat), a.dt, kappa, accounted,
                       since_entry[k],
                       on_path, ni, result, ahead, energy[k]);
    } else {
      // What trapezoid_dashpots reads of the half-step and predicted rates.
      const PredictedSpin &sp = predicted_spin[u], &sn = predicted_spin[v];
      PairInput half, pred;
      half.sp = sp.radius_m;
      half.sn = sn.radius_m;
      half.inv_ip = sp.inv_inertia;
      half.inv_in = sn.inv_inertia;
      half.kappa = kappa;
      pred.vp = rp.v_pred;
      pred.vn = rn.v_pred;
      pred.wp = sp.w_pred;
      pred.wn = sn.w_pred;
      const SpringGeometry& sg = geometry[k];
      PairGeometry g = stored_geometry(sg.normal, pair_sqrt_mu[k]);
      g.lp = sg.lp;
      g.ln = sg.ln;
      // The rates pass 1 had (pair_input), bit for bit, and the half-step relative spin.
      auto half_rates = [&](PairGeometry& gh, Vec3& w_rel_half) {
        set_contact_velocity(gh, a.v_pred[u], a.v_pred[v], a.w_pred[u], a.w_pred[v]);
        w_rel_half = a.w_half[v] - a.w_half[u];
      };
      trapezoid_dashpots(model, normal_fit, half, pred, g, half_rates, a.dt, accounted, old_state(k),
                         state[k], result, sliding, ahead, energy[k], since_entry[k], on_path);
    }
    store(k, result, static_cast<std::uint8_t>((sliding ? 1 : 0) | (flip ? 2 : 0) | (ahead ? 4 : 0)));
  }
  max_kappa = max_k;
  ended_ahead.clear();
  for (std::size_t k = 0; k < pairs.size(); ++k)
    if (flags[k] & 4) {
      const auto [i, j] = pairs[k];
      ended_ahead.emplace_back(std::min(p.id[i], p.id[j]), std::max(p.id[i], p.id[j]));
    }
  std::sort(ended_ahead.begin(), ended_ahead.end());
}

// Per-step diagnostics, independent of the slots and the thread count: energies, the
// overlap histogram and the largest overlap; throws when an overlap passes
// overlap_stop_fraction.
void ContactSolver::Impl::tally(const Particles& p, std::uint64_t step, ContactStepStats& stats) {
  const ContactModel& m = model;
  const std::size_t n_pairs = pairs.size();
  // The energies, per particle over its pairs with a partner of higher caller index (in
  // the partners' order), then over the particles in the caller's order. In the caller's
  // order those pairs are the run of pairs k with that first index: one pass in pair order.
  // Else each particle's share is in caller_energy (accumulate, which runs first).
  // Each particle's share onto stats in turn (which holds the springs of the contacts that
  // ended).
  auto add = [&](const PairEnergy& e) {
    stats.dissipated_normal_J += e.d_n;
    stats.dissipated_tangential_J += e.d_t;
    stats.dissipated_rolling_J += e.d_r;
    stats.dissipated_twisting_J += e.d_q;
    stats.elastic_J += e.elastic;
  };
  if (caller_order) {
    PairEnergy run;
    for (std::size_t k = 0; k < n_pairs; ++k) {
      if (k > 0 && pairs[k].first != pairs[k - 1].first) {
        add(run);
        run = PairEnergy{};
      }
      run += energy[k];
    }
    if (n_pairs > 0) add(run);
  } else {
    for (const PairEnergy& e : caller_energy) add(e);
  }
  // The counts, and the pairs named: the largest overlap and one past the stop, each the
  // lowest caller (i, j) among equals.
  stats.overlap_histogram.assign(kOverlapHistogramBins + 1, 0);
  std::int64_t worst = -1, stop = -1;
  auto lower = [&](std::size_t k, std::int64_t than) {
    return caller_key(pairs[k]) < caller_key(pairs[static_cast<std::size_t>(than)]);
  };
  for (std::size_t k = 0; k < n_pairs; ++k) {
    const double f = overlap_fraction[k];
    const std::size_t bin = std::min<std::size_t>(static_cast<std::size_t>(f / 0.01), kOverlapHistogramBins);
    ++stats.overlap_histogram[bin];
    if (f > m.overlap_warn_fraction) ++stats.n_past_warn;
    if (flags[k] & 1) ++stats.n_sliding;
    if (worst < 0) {
      worst = static_cast<std::int64_t>(k);
    } else {
      const double fw = overlap_fraction[static_cast<std::size_t>(worst)];
      if (f > fw || (f == fw && lower(k, worst))) worst = static_cast<std::int64_t>(k);
    }
    if (!(f <= m.overlap_stop_fraction) && (stop < 0 || lower(k, stop))) stop = static_cast<std::int64_t>(k);
  }
  if (worst >= 0) {
    const auto [i, j] = pairs[static_cast<std::size_t>(worst)];
    stats.max_overlap_fraction = overlap_fraction[static_cast<std::size_t>(worst)];
    stats.max_overlap_id_a = std::min(p.id[i], p.id[j]);
    stats.max_overlap_id_b = std::max(p.id[i], p.id[j]);
  }
  if (stop >= 0) {
    const auto [i, j] = pairs[static_cast<std::size_t>(stop)];
    throw Error("contact overlap " + fmt(overlap_fraction[static_cast<std::size_t>(stop)]) +
                " of the smaller radius between particles id " + std::to_string(std::min(p.id[i], p.id[j])) +
                " and id " + std::to_string(std::max(p.id[i], p.id[j])) + " at step " + std::to_string(step) +
                " exceeds [contacts] overlap_stop_fraction = " + fmt(m.overlap_stop_fraction) +
                "; the springs are too soft for these speeds (raise k_n or lower max_overlap, "
                "and dt with it)");
  }
}

void ContactSolver::add_forces(const Particles& caller, std::span<const Vec3> v_pred,
                               std::span<const Vec3> w_pred, std::span<const Vec3> w_half,
                               double dt, std::uint64_t step, std::span<Vec3> acc,
                               std::span<Vec3> ang_acc, ContactStepStats& stats) {
  Impl& s = *impl_;
  const std::size_t n = caller.size();
  if (v_pred.size() != n || w_pred.size() != n || w_half.size() != n || acc.size() != n ||
      ang_acc.size() != n || caller.position_m.size() != n || caller.radius_m.size() != n ||
      caller.mass_kg.size() != n)
    throw Error("ContactSolver::add_forces: array sizes differ from the particle count " +
                std::to_string(n));
  const bool friction = !s.model.frictionless();
  using clock = std::chrono::steady_clock;
  const auto t0 = clock::now();
  double search_s = 0.0;
  // The caller's arrays into the contact-local slots (prepare_step, when it ran, chose them
  // and gathered the positions at which it found the pairs, with the velocities). An array
  // the caller passes twice (the trapezoid's w_pred = w_half) or that prepare_step gathered
  // (its v_pred = the velocities) is not copied again.
  const bool prepared = s.prepared;
  if (!prepared) s.order_for_step(caller);
  std::span<const Vec3> local_v_pred = s.local_v_pred, local_w_pred = s.local_w_pred,
                        local_w_half = s.local_w_half;
  if (!s.caller_order) {
    if (!prepared) s.gather(caller, false);
    auto to_slots = [&](std::span<const Vec3> from, std::vector<Vec3>& to) {
      to.resize(n);
      for_each_index(n, [&](std::size_t i) { to[s.slot_of[i]] = from[i]; });
      return std::span<const Vec3>(to);
    };
    local_w_half = to_slots(w_half, s.local_w_half);
    local_w_pred = w_pred.data() == w_half.data() ? local_w_half : to_slots(w_pred, s.local_w_pred);
    local_v_pred = prepared && v_pred.data() == caller.velocity_m_s.data()
                       ? std::span<const Vec3>(s.local.velocity_m_s)
                       : to_slots(v_pred, s.local_v_pred);
  }
  const Particles& p = s.caller_order ? caller : s.local;
  const auto t_gathered = clock::now();
  if (prepared) {  // the pairs prepare_step found at these positions
    s.prepared = false;
    search_s = s.prepare_search_s;
  } else {
    find_overlapping_pairs(p.position_m, p.radius_m, s.search, s.pairs);
    s.entry_s.assign(s.pairs.size(), 0.0);
  }
  const auto t1 = clock::now();
  const SpringEnergy ended = friction ? s.match_history(p) : SpringEnergy{};
  s.resize_per_pair(friction);
  s.build_index(n);
  const StepArrays arrays = s.caller_order
                                ? StepArrays{p, v_pred, w_pred, w_half, dt, s.particle_of}
                                : StepArrays{p, local_v_pred, local_w_pred, local_w_half, dt, s.particle_of};
  double max_kappa = 0.0;
  if (s.model.scheme == ContactScheme::pkdgrav) {
    s.pkdgrav_pass(arrays);
  } else {
    s.trapezoid_spring_pass(arrays);
    // The rates predicted with every non-dashpot force (the incoming acc holds gravity and tides).
    s.predict(arrays, acc, ang_acc);
    s.trapezoid_dashpot_pass(arrays, max_kappa);
  }
  stats = ContactStepStats{};
  stats.n_contacts = s.pairs.size();
  stats.max_network_factor = max_kappa;
  stats.local_order = !s.caller_order;
  tunnelling_fraction(StepArrays{caller, v_pred, w_pred, w_half, dt, {}}, stats);
  stats.dissipated_tangential_J = ended.tangential_J;
  stats.dissipated_rolling_J = ended.rolling_J;
  stats.dissipated_twisting_J = ended.twisting_J;
  s.accumulate(p, friction, acc, ang_acc);
  s.tally(p, step, stats);
  if (friction) {
    std::swap(s.prev_pairs, s.pairs);
    std::swap(s.prev_state, s.state);
    if (!s.have_prev || s.prev_ids != p.id) s.prev_ids = p.id;
    s.have_prev = true;
  }
  const auto t2 = clock::now();
  stats.search_s = search_s + std::chrono::duration<double>(t1 - t_gathered).count();
  stats.forces_s = std::chrono::duration<double>((t2 - t1) + (t_gathered - t0)).count();
}

}  // namespace cairn
