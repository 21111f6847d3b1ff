// SSDEM contact forces with per-contact history (SSDEM.md sections 1-5).
// Each pair is oriented p = lower id, n = higher id, so the stored state is the
// snapshot's /contacts state (normal a -> b) with no sign flips.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cmath>
#include <limits>
#include <unordered_map>

#include <Eigen/Geometry>

#include "core/astro.hpp"
#include "core/error.hpp"
#include "integrator/contact_search.hpp"
#include "integrator/contacts.hpp"

#ifdef _OPENMP
#include <omp.h>
#endif

namespace cairn {

namespace {

// Loops shorter than this run on one thread (waking the team costs more).
constexpr std::int64_t kParallelMinItems = 2048;

// Persistent state of one contact (SSDEM.md sec. 3).
struct PairState {
  Vec3 shear = Vec3::Zero();        // S, m
  Vec3 normal_prev = Vec3::Zero();  // unit normal p -> n at the last step
  Vec3 roll = Vec3::Zero();         // Theta_r, rad
  double twist = 0.0;               // phi_t, rad
};

// Per-pair result of one step.
struct PairResult {
  Vec3 force;      // on p (n gets -force), N
  Vec3 torque_p;   // N m
  Vec3 torque_n;   // N m
};

// Rodrigues: rotate v about the unit axis a by the angle with cosine c and sine s.
inline Vec3 rotate(const Vec3& v, const Vec3& a, double c, double s) {
  const Vec3 along = a * a.dot(v);
  return along + (v - along) * c + a.cross(v) * s;
}

// cos and sin; below 1e-3 rad (every step of a resolved contact) by their Taylor
// series, whose first omitted terms are < 1e-24: exact in double precision.
inline void small_angle_cos_sin(double a, double& c, double& s) {
  if (std::abs(a) < 1e-3) {
    const double a2 = a * a;
    s = a * (1.0 - a2 / 6.0 * (1.0 - a2 / 20.0));
    c = 1.0 - a2 / 2.0 * (1.0 - a2 / 12.0 * (1.0 - a2 / 30.0));
  } else {
    c = std::cos(a);
    s = std::sin(a);
  }
}

struct PairInput {
  Vec3 xp, xn, vp, vn, wp, wn, whp, whn;
  double sp, sn, mp, mn;
};

// The per-contact law (SSDEM.md sec. 1-4). `old` is null on the first contact step.
// Returns the overlap fraction x / min(r); fills `out`, `state` (with friction), `sliding`.
inline double pair_law(const ContactModel& m, const PairInput& in, double h, const PairState* old,
                       PairState& state, PairResult& out, bool& sliding) {
  const Vec3 rho = in.xn - in.xp;
  const double d2 = rho.squaredNorm();
  const double d = std::sqrt(d2);
  const double inv_d = 1.0 / d;
  const Vec3 nhat = rho * inv_d;
  const double x = in.sp + in.sn - d;
  const double overlap_fraction = x / std::min(in.sp, in.sn);
  // Lever arms to the centre of the intersection circle (SSDEM.md eq. 1.2).
  const double lp = (in.sp * in.sp - in.sn * in.sn + d2) * (0.5 * inv_d);
  const double ln = d - lp;
  const double mu = in.mp * in.mn / (in.mp + in.mn);
  const double sqrt_mu = std::sqrt(mu);
  // Relative velocity of n's material with respect to p's at the contact point (eq. 1.3).
  const Vec3 u = (in.vn - in.vp) + ln * nhat.cross(in.wn) + lp * nhat.cross(in.wp);
  const double u_n = u.dot(nhat);
  // Normal force on p, Schwartz et al. 2012 eq. 16: F_N = (-k_n x + C_n u.n) n. No clipping:
  // near separation the dashpot may make it attractive, as in PKDGRAV (SSDEM.md sec. 2).
  const double c_n = m.damping_n_per_sqrt_kg * sqrt_mu;
  const double f_n = -m.k_n * x + c_n * u_n;
  out.force = f_n * nhat;
  out.torque_p.setZero();
  out.torque_n.setZero();
  sliding = false;
  if (m.frictionless()) return overlap_fraction;

  const double normal_force = std::abs(f_n);  // N = |F_N| including damping (PKDGRAV)
  const Vec3 u_t = u - u_n * nhat;
  Vec3 shear = Vec3::Zero(), roll = Vec3::Zero();
  double twist = 0.0;
  if (old) {
    shear = old->shear;
    roll = old->roll;
    twist = old->twist;
    // Carry the springs with the contact frame (SSDEM.md sec. 3): twist about the
    // mid-step normal by the mean half-step spin, then the rotation n_old -> n.
    const Vec3& n_old = old->normal_prev;
    Vec3 axis = n_old + nhat;
    const double axis_norm = axis.norm();
    if (axis_norm > 0.0) {
      axis /= axis_norm;
      const double angle = h * 0.5 * (in.whp + in.whn).dot(axis);
      if (angle != 0.0) {
        double c, s;
        small_angle_cos_sin(angle, c, s);
        shear = rotate(shear, axis, c, s);
        roll = rotate(roll, axis, c, s);
      }
    }
    Vec3 tilt = n_old.cross(nhat);
    const double sin_tilt = tilt.norm();
    if (sin_tilt > 0.0) {
      tilt /= sin_tilt;
      const double cos_tilt = n_old.dot(nhat);
      shear = rotate(shear, tilt, cos_tilt, sin_tilt);
      roll = rotate(roll, tilt, cos_tilt, sin_tilt);
    }
  }
  state.normal_prev = nhat;

  const double c_t = m.damping_t_per_sqrt_kg * sqrt_mu;
  if (m.mu_s > 0.0) {
    // Tangential spring-dashpot, Schwartz et al. 2012 eq. 17: F_T = k_t S + C_t u_t on p.
    shear += h * u_t;
    Vec3 f_t = m.k_t * shear + c_t * u_t;
    const double cap = m.mu_s * normal_force;
    const double f_t_norm = f_t.norm();
    if (f_t_norm > cap) {  // slider (SSDEM.md sec. 3)
      sliding = true;
      if (m.slip_rule == SlipRule::pkdgrav) {
        // PKDGRAV: spring reset, the dashpot force capped at mu_s N.
        shear.setZero();
        const double speed = u_t.norm();
        if (speed > 0.0)
          f_t = (std::min(cap, c_t * speed) / speed) * u_t;
        else
          f_t.setZero();
      } else {
        // Strict Coulomb: |F_T| = mu_s N along the trial force; spring made consistent.
        f_t *= cap / f_t_norm;
        shear = (f_t - c_t * u_t) / m.k_t;
      }
    }
    out.force += f_t;
    out.torque_p = lp * nhat.cross(f_t);
    out.torque_n = ln * nhat.cross(f_t);
  }
  const double r_star = in.sp * in.sn / (in.sp + in.sn);
  const double lever = m.beta * r_star;  // beta R* (Zhang et al. 2017; Jiang et al. 2015)
  const Vec3 w_rel = in.wn - in.wp;
  const double w_twist = w_rel.dot(nhat);
  if (m.mu_r > 0.0) {
    // Rolling spring-dashpot-slider: k_r = k_n L^2, C_r = C_n L^2, cap mu_r L N (SSDEM.md sec. 4).
    const Vec3 w_roll = w_rel - w_twist * nhat + ((ln - lp) / (2.0 * lp * ln)) * nhat.cross(u);
    const Vec3 increment = h * w_roll;
    roll += increment;
    const double l2 = lever * lever;
    Vec3 moment = (m.k_n * l2) * roll;
    const double cap = m.mu_r * lever * normal_force;
    const double moment_norm = moment.norm();
    if (moment_norm > cap) {
      moment *= cap / moment_norm;
      roll -= increment;  // the slider: this step's increment undone, no damping
    } else {
      moment += (c_n * l2) * w_roll;
    }
    out.torque_p += moment;
    out.torque_n -= moment;
  }
  if (m.mu_t > 0.0 && m.mu_s > 0.0) {
    // Twisting: k_q = 2 k_t L^2, C_q = 2 C_t L^2, cap mu_t L mu_s N (SSDEM.md sec. 4).
    const double increment = h * w_twist;
    twist += increment;
    const double l2 = lever * lever;
    double moment = 2.0 * m.k_t * l2 * twist;
    const double cap = m.mu_t * lever * m.mu_s * normal_force;
    if (std::abs(moment) > cap) {
      moment = std::copysign(cap, moment);
      twist -= increment;
    } else {
      moment += 2.0 * c_t * l2 * w_twist;
    }
    out.torque_p += moment * nhat;
    out.torque_n -= moment * nhat;
  }
  state.shear = shear;
  state.roll = roll;
  state.twist = twist;
  return overlap_fraction;
}

// (i, j) as one integer with the same order as the pair.
inline std::uint64_t pair_key(const IndexPair& ij) {
  return (static_cast<std::uint64_t>(ij.first) << 32) | ij.second;
}

std::string fmt(double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.4g", v);
  return buf;
}

}  // namespace

struct ContactSolver::Impl {
  ContactModel model;
  ContactSearchBuffers search;
  std::vector<IndexPair> pairs, prev_pairs;
  std::vector<PairState> state, prev_state;
  std::vector<std::int64_t> match;       // index into prev_state, or -1
  std::vector<std::uint64_t> prev_ids;   // particle ids the prev_pairs indices refer to
  bool have_prev = false;
  std::optional<ContactHistory> pending;  // from set_history, bound on the next step
  std::vector<Vec3> force, torque_p, torque_n;  // per pair (torques only with friction)
  std::vector<double> overlap_fraction;
  std::vector<std::uint8_t> flags;  // bit 0 sliding, bit 1 p is the pair's second index
  // Per particle: its pairs as first index (contiguous in the sorted list) and as second.
  std::vector<std::uint32_t> first_start, second_start, second_fill, second_pairs;

  ContactHistory id_history() const;
  void bind_history(const ContactHistory& h, const Particles& p);
};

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

ContactSolver::ContactSolver(const ContactModel& model) : impl_(new Impl) { impl_->model = model; }
ContactSolver::~ContactSolver() { delete impl_; }
ContactSolver::ContactSolver(ContactSolver&& o) noexcept : impl_(o.impl_) { o.impl_ = nullptr; }
ContactSolver& ContactSolver::operator=(ContactSolver&& o) noexcept {
  if (this != &o) {
    delete impl_;
    impl_ = o.impl_;
    o.impl_ = nullptr;
  }
  return *this;
}

const ContactModel& ContactSolver::model() const { return impl_->model; }

ContactHistory ContactSolver::history() const {
  if (impl_->model.frictionless()) return {};
  return impl_->id_history();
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
}

void ContactSolver::add_forces(const Particles& p, std::span<const Vec3> v_pred,
                               std::span<const Vec3> w_pred, std::span<const Vec3> w_half,
                               double dt, std::uint64_t step, std::span<Vec3> acc,
                               std::span<Vec3> ang_acc, ContactStepStats& stats) {
  Impl& s = *impl_;
  const ContactModel& m = s.model;
  const std::size_t n = p.size();
  if (v_pred.size() != n || w_pred.size() != n || w_half.size() != n || acc.size() != n ||
      ang_acc.size() != n || p.position_m.size() != n || p.radius_m.size() != n ||
      p.mass_kg.size() != n)
    throw Error("ContactSolver::add_forces: array sizes differ from the particle count " +
                std::to_string(n));
  const bool friction = !m.frictionless();
  using clock = std::chrono::steady_clock;
  const auto t0 = clock::now();
  find_overlapping_pairs(p.position_m, p.radius_m, s.search, s.pairs);
  const auto t1 = clock::now();
  const std::size_t n_pairs = s.pairs.size();

  // Find each pair's history: a linear merge of the sorted (i, j) lists when the
  // particle order is unchanged, else bind the id-keyed history first.
  if (friction) {
    if (s.pending) {
      const ContactHistory h = *s.pending;
      s.pending.reset();
      s.bind_history(h, p);
    } else if (s.have_prev && s.prev_ids != p.id) {
      const ContactHistory h = s.id_history();
      s.bind_history(h, p);
    }
    s.match.resize(n_pairs);
    const std::size_t n_prev = s.have_prev ? s.prev_pairs.size() : 0;
    std::size_t q = 0;
    for (std::size_t k = 0; k < n_pairs; ++k) {
      const std::uint64_t key = pair_key(s.pairs[k]);
      while (q < n_prev && pair_key(s.prev_pairs[q]) < key) ++q;
      s.match[k] = (q < n_prev && pair_key(s.prev_pairs[q]) == key) ? static_cast<std::int64_t>(q) : -1;
    }
    s.state.resize(n_pairs);
  }
  s.force.resize(n_pairs);
  if (friction) {
    s.torque_p.resize(n_pairs);
    s.torque_n.resize(n_pairs);
  }
  s.overlap_fraction.resize(n_pairs);
  s.flags.resize(n_pairs);

  const std::int64_t n_pairs_i = static_cast<std::int64_t>(n_pairs);
#ifdef _OPENMP
#pragma omp parallel for schedule(static) if (n_pairs_i >= kParallelMinItems)
#endif
  for (std::int64_t kk = 0; kk < n_pairs_i; ++kk) {
    const std::size_t k = static_cast<std::size_t>(kk);
    const auto [i, j] = s.pairs[k];
    const bool flip = p.id[i] > p.id[j];
    const std::uint32_t a = flip ? j : i, b = flip ? i : j;
    const PairInput in{p.position_m[a], p.position_m[b], v_pred[a], v_pred[b], w_pred[a],
                       w_pred[b],       w_half[a],       w_half[b], p.radius_m[a], p.radius_m[b],
                       p.mass_kg[a],    p.mass_kg[b]};
    const PairState* old = nullptr;
    if (friction && s.match[k] >= 0) old = &s.prev_state[static_cast<std::size_t>(s.match[k])];
    PairState dummy;
    PairResult result;
    bool sliding = false;
    s.overlap_fraction[k] =
        pair_law(m, in, dt, old, friction ? s.state[k] : dummy, result, sliding);
    s.force[k] = result.force;
    if (friction) {
      s.torque_p[k] = result.torque_p;
      s.torque_n[k] = result.torque_n;
    }
    s.flags[k] = static_cast<std::uint8_t>((sliding ? 1 : 0) | (flip ? 2 : 0));
  }

  // Diagnostics, in pair order (deterministic).
  stats = ContactStepStats{};
  stats.n_contacts = n_pairs;
  stats.overlap_histogram.assign(kOverlapHistogramBins + 1, 0);
  std::int64_t worst = -1, stop = -1;
  for (std::size_t k = 0; k < n_pairs; ++k) {
    const double f = s.overlap_fraction[k];
    const std::size_t bin =
        std::min<std::size_t>(static_cast<std::size_t>(f / 0.01), kOverlapHistogramBins);
    ++stats.overlap_histogram[bin];
    if (f > m.overlap_warn_fraction) ++stats.n_past_warn;
    if (s.flags[k] & 1) ++stats.n_sliding;
    if (worst < 0 || f > s.overlap_fraction[static_cast<std::size_t>(worst)])
      worst = static_cast<std::int64_t>(k);
    if (stop < 0 && !(f <= m.overlap_stop_fraction)) stop = static_cast<std::int64_t>(k);
  }
  if (worst >= 0) {
    const auto [i, j] = s.pairs[static_cast<std::size_t>(worst)];
    stats.max_overlap_fraction = s.overlap_fraction[static_cast<std::size_t>(worst)];
    stats.max_overlap_id_a = std::min(p.id[i], p.id[j]);
    stats.max_overlap_id_b = std::max(p.id[i], p.id[j]);
  }
  if (stop >= 0) {
    const auto [i, j] = s.pairs[static_cast<std::size_t>(stop)];
    throw Error("contact overlap " + fmt(s.overlap_fraction[static_cast<std::size_t>(stop)]) +
                " of the smaller radius between particles id " +
                std::to_string(std::min(p.id[i], p.id[j])) + " and id " +
                std::to_string(std::max(p.id[i], p.id[j])) + " at step " + std::to_string(step) +
                " exceeds [contacts] overlap_stop_fraction = " + fmt(m.overlap_stop_fraction) +
                "; the springs are too soft for these speeds (raise k_n or lower max_overlap, "
                "and dt with it)");
  }

  // Each particle sums its pair terms in a fixed order (pairs where it is the first
  // index, by j; then where it is the second, by i): independent of the thread count.
  s.first_start.assign(n + 1, 0);
  s.second_start.assign(n + 1, 0);
  for (const auto& [i, j] : s.pairs) {
    ++s.first_start[i + 1];
    ++s.second_start[j + 1];
  }
  for (std::size_t i = 0; i < n; ++i) {
    s.first_start[i + 1] += s.first_start[i];
    s.second_start[i + 1] += s.second_start[i];
  }
  s.second_fill.assign(s.second_start.begin(), s.second_start.end() - 1);
  s.second_pairs.resize(n_pairs);
  for (std::size_t k = 0; k < n_pairs; ++k)
    s.second_pairs[s.second_fill[s.pairs[k].second]++] = static_cast<std::uint32_t>(k);

  const std::int64_t n_i = static_cast<std::int64_t>(n);
#ifdef _OPENMP
#pragma omp parallel for schedule(static) if (n_i >= kParallelMinItems)
#endif
  for (std::int64_t ii = 0; ii < n_i; ++ii) {
    const std::size_t i = static_cast<std::size_t>(ii);
    Vec3 f = Vec3::Zero(), t = Vec3::Zero();
    // Particle p of a pair gets +force and torque_p; n gets -force and torque_n.
    for (std::uint32_t k = s.first_start[i]; k < s.first_start[i + 1]; ++k) {
      const bool i_is_p = !(s.flags[k] & 2);
      if (i_is_p) f += s.force[k]; else f -= s.force[k];
      if (friction) t += i_is_p ? s.torque_p[k] : s.torque_n[k];
    }
    for (std::uint32_t q = s.second_start[i]; q < s.second_start[i + 1]; ++q) {
      const std::uint32_t k = s.second_pairs[q];
      const bool i_is_p = (s.flags[k] & 2) != 0;
      if (i_is_p) f += s.force[k]; else f -= s.force[k];
      if (friction) t += i_is_p ? s.torque_p[k] : s.torque_n[k];
    }
    if (s.first_start[i] == s.first_start[i + 1] && s.second_start[i] == s.second_start[i + 1])
      continue;
    acc[i] += f / p.mass_kg[i];
    if (friction) {
      const double inertia = sphere_inertia_kg_m2(p.mass_kg[i], p.radius_m[i]);
      ang_acc[i] += t / inertia;
    }
  }

  if (friction) {
    std::swap(s.prev_pairs, s.pairs);
    std::swap(s.prev_state, s.state);
    if (!s.have_prev || s.prev_ids != p.id) s.prev_ids = p.id;
    s.have_prev = true;
  }
  const auto t2 = clock::now();
  stats.search_s = std::chrono::duration<double>(t1 - t0).count();
  stats.forces_s = std::chrono::duration<double>(t2 - t1).count();
}

}  // namespace cairn
