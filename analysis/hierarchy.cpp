#include "analysis/hierarchy.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <queue>
#include <string>
#include <unordered_set>
#include <utility>

#include "core/error.hpp"
#include "core/text.hpp"

namespace cairn {

namespace {

struct Candidate {
  double order;  // period (s) or energy (J): smaller first
  std::uint32_t key_lo, key_hi;
  int a, b;
};
// Min-heap on (order, smaller key, larger key); keys are unique among live nodes, so
// the order is total and independent of input order.
struct LaterCandidate {
  bool operator()(const Candidate& x, const Candidate& y) const {
    if (x.order != y.order) return x.order > y.order;
    if (x.key_lo != y.key_lo) return x.key_lo > y.key_lo;
    return x.key_hi > y.key_hi;
  }
};

// Primary = heavier node, the lower key on equal masses.
bool is_primary(const HierarchyNode& x, const HierarchyNode& y) {
  if (x.mass_kg != y.mass_kg) return x.mass_kg > y.mass_kg;
  return x.key < y.key;
}

// Position and velocity of y relative to x, and the pair's total mass.
struct Relative {
  Vec3 dr_m, dv_m_s;
  double mass_kg;
};
Relative relative(const HierarchyNode& x, const HierarchyNode& y) {
  return {y.position_m - x.position_m, y.velocity_m_s - x.velocity_m_s, x.mass_kg + y.mass_kg};
}

// Point-mass two-body energy E = mu_red (|dv|^2/2 - G M/|dr|) (Bate 2009; spec hierarchy.md 0.2).
double pair_energy_J(const HierarchyNode& x, const HierarchyNode& y, double G) {
  const Relative d = relative(x, y);
  const double mu_red = x.mass_kg * y.mass_kg / d.mass_kg;
  const double r = d.dr_m.norm();
  if (r == 0.0) return -std::numeric_limits<double>::infinity();
  return mu_red * (0.5 * d.dv_m_s.squaredNorm() - G * d.mass_kg / r);
}

}  // namespace

const char* pair_order_name(PairOrder o) {
  static constexpr std::pair<PairOrder, const char*> names[] = {
      {PairOrder::shortest_period, "shortest-period"}, {PairOrder::most_bound, "most-bound"}};
  return enum_name(o, names);
}

namespace {

// Each verdict's name and the criterion that gave it (empty for a merge).
struct VerdictNames {
  PairVerdict value;
  const char* name;
  const char* criterion;
};
constexpr VerdictNames kVerdictNames[] = {
    {PairVerdict::merged, "merged", ""},
    {PairVerdict::coincident, "coincident", "two-body"},
    {PairVerdict::outside_hill, "outside-hill", "hill"},
    {PairVerdict::bouncing, "bouncing", "contact"},
    {PairVerdict::over_cap, "over-cap", "max-multiplicity"},
    {PairVerdict::unstable, "unstable", "mardling-aarseth-2001"},
    {PairVerdict::transient, "transient", "persistence"},
};

}  // namespace

const char* pair_criterion_name(PairVerdict v) { return enum_name(v, kVerdictNames, &VerdictNames::criterion); }

const char* pair_verdict_name(PairVerdict v) { return enum_name(v, kVerdictNames, &VerdictNames::name); }

void validate(const HierarchyParams& p) {
  auto positive = [](double x, const char* name) {
    if (!(x > 0.0) || !std::isfinite(x))
      throw Error(std::string(name) + " must be finite and > 0 (got " + std::to_string(x) + ")");
  };
  positive(p.G, "G");
  positive(p.a_sun_m, "a_sun_m");
  positive(p.M_sun_kg, "M_sun_kg");
  positive(p.hill_factor, "hill_factor");
  positive(p.ma_coefficient, "ma_coefficient");
  if (p.max_multiplicity && *p.max_multiplicity < 2)
    throw Error("max_multiplicity must be >= 2 (got " + std::to_string(*p.max_multiplicity) + ")");
  if (!(p.reference_axis.norm() > 0.0) || !p.reference_axis.allFinite())
    throw Error("reference_axis must be a finite nonzero vector");
}

bool mardling_aarseth_stable(double a_in, double a_out, double e_out, double q_out, double i_mut,
                             double coefficient, double inclination_factor) {
  if (!(a_in > 0.0) || !(a_out > 0.0) || !(e_out < 1.0)) return false;
  // Mardling & Aarseth (2001) eq. 90, with their empirical inclination factor.
  const double x = (1.0 + q_out) * (1.0 + e_out) / std::sqrt(1.0 - e_out);
  const double critical = coefficient * std::pow(x, 0.4) *
                          (1.0 - inclination_factor * i_mut / units::pi);
  return a_out * (1.0 - e_out) / a_in > critical;
}

namespace {

std::string fmt(double x) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.4g", x);
  return buf;
}

// Index (into the input span) of the most massive body below a node; ties: lower id.
std::uint32_t largest_body(const HierarchyNode& n, std::span<const Body> bodies) {
  std::uint32_t best = n.bodies.front();
  for (std::uint32_t b : n.bodies)
    if (bodies[b].mass_kg > bodies[best].mass_kg) best = b;
  return best;
}

// A side that acts as one body: a leaf or a bouncing group.
bool is_body(const HierarchyNode& n) { return n.is_leaf() || n.bouncing; }

// The leaves, one per body in input order. Throws Error on a duplicate id, a mass that is not
// finite and > 0, or a non-finite position, velocity or radius.
std::vector<HierarchyNode> leaf_nodes(std::span<const Body> bodies) {
  std::vector<HierarchyNode> leaves;
  std::unordered_set<std::uint32_t> seen;
  for (std::size_t k = 0; k < bodies.size(); ++k) {
    const Body& b = bodies[k];
    if (!seen.insert(b.id).second) throw Error("build_hierarchy: duplicate body id " + std::to_string(b.id));
    if (!(b.mass_kg > 0.0) || !std::isfinite(b.mass_kg) || !b.position_m.allFinite() ||
        !b.velocity_m_s.allFinite() || !std::isfinite(b.radius_m))
      throw Error("build_hierarchy: body " + std::to_string(b.id) +
                  " has a non-positive mass or a non-finite state");
    HierarchyNode leaf;
    leaf.key = b.id;
    leaf.mass_kg = b.mass_kg;
    leaf.position_m = b.position_m;
    leaf.velocity_m_s = b.velocity_m_s;
    leaf.radius_m = b.radius_m;
    leaf.bodies = {static_cast<std::uint32_t>(k)};
    leaves.push_back(std::move(leaf));
  }
  return leaves;
}

struct StabilityMiss {
  bool stable = true;
  double ratio, limit;  // a_out (1 - e_out) / a_in and its Mardling-Aarseth limit, where unstable
};

// The Mardling-Aarseth (2001) test of the new outer orbit `outer` (total mass m) against the
// inner orbit of each side that is already a system; the last side that fails it.
StabilityMiss unstable_inner_orbit(const HierarchyNode& P, const HierarchyNode& S, double m,
                                   const OrbitalElements& outer, const HierarchyParams& params) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  StabilityMiss miss{true, nan, nan};
  for (const HierarchyNode* inner : {&P, &S}) {
    const HierarchyNode& I = *inner;
    if (is_body(I)) continue;
    const double other_mass = m - I.mass_kg;
    const double i_mut = angle_between_rad(I.orbit.h_m2_s, outer.h_m2_s);
    if (!mardling_aarseth_stable(I.orbit.a_m, outer.a_m, outer.e, other_mass / I.mass_kg, i_mut,
                                 params.ma_coefficient, params.ma_inclination_factor)) {
      const double e = outer.e;
      miss.stable = false;
      miss.ratio = outer.a_m * (1.0 - e) / I.orbit.a_m;
      miss.limit = e < 1.0 ? params.ma_coefficient *
                                 std::pow((1.0 + other_mass / I.mass_kg) * (1.0 + e) / std::sqrt(1.0 - e), 0.4) *
                                 (1.0 - params.ma_inclination_factor * i_mut / units::pi)
                           : nan;
    }
  }
  return miss;
}

// The centre-of-mass node of primary P (node p) and secondary S (node s), bound on rec's orbit.
HierarchyNode merged_node(int p, int s, const HierarchyNode& P, const HierarchyNode& S, const RejectedPair& rec,
                          int members, bool bouncing, std::span<const Body> bodies) {
  const auto [dr, dv, m] = relative(P, S);
  HierarchyNode node;
  node.primary = p;
  node.secondary = s;
  node.key = std::min(P.key, S.key);
  node.multiplicity = members;
  node.n_bodies = P.n_bodies + S.n_bodies;
  node.bouncing = bouncing;
  if (bouncing) {
    // Extent of the group: each side's radius plus its distance from the centre of
    // mass at apoapsis, (m_other/M) Q.
    const double Q = rec.orbit.apoapsis_m;
    node.radius_m = std::max(P.radius_m + (S.mass_kg / m) * Q, S.radius_m + (P.mass_kg / m) * Q);
  }
  node.mass_kg = m;
  node.position_m = P.position_m + (S.mass_kg / m) * dr;
  node.velocity_m_s = P.velocity_m_s + (S.mass_kg / m) * dv;
  node.bodies = P.bodies;
  node.bodies.insert(node.bodies.end(), S.bodies.begin(), S.bodies.end());
  std::sort(node.bodies.begin(), node.bodies.end(),
            [&](std::uint32_t x, std::uint32_t y) { return bodies[x].id < bodies[y].id; });
  node.orbit = rec.orbit;
  node.energy_J = rec.energy_J;
  node.r_hill_m = rec.r_hill_m;
  return node;
}

}  // namespace

Hierarchy build_hierarchy(std::span<const Body> bodies, const HierarchyParams& params) {
  validate(params);
  Hierarchy h;
  const std::size_t n = bodies.size();
  h.nodes = leaf_nodes(bodies);
  h.nodes.reserve(2 * n);
  std::vector<char> alive(n, 1);
  std::priority_queue<Candidate, std::vector<Candidate>, LaterCandidate> queue;
  auto consider = [&](int a, int b) {
    const HierarchyNode& A = h.nodes[a];
    const HierarchyNode& B = h.nodes[b];
    const double E = pair_energy_J(A, B, params.G);
    if (!(E < 0.0)) return;  // bound: strictly negative energy
    double order = E;
    if (params.pair_order == PairOrder::shortest_period) {
      // a = G m1 m2 / (-2E) from E = -G m1 m2/(2a); P = 2 pi sqrt(a^3 / (G M)) (Kepler III).
      const double M = A.mass_kg + B.mass_kg;
      const double sma = std::isinf(E) ? 0.0 : params.G * A.mass_kg * B.mass_kg / (-2.0 * E);
      order = 2.0 * units::pi * std::sqrt(sma * sma * sma / (params.G * M));
    }
    const std::uint32_t ka = A.key, kb = B.key;
    queue.push({order, std::min(ka, kb), std::max(ka, kb), a, b});
  };
  for (std::size_t a = 0; a < n; ++a)
    for (std::size_t b = a + 1; b < n; ++b) consider(static_cast<int>(a), static_cast<int>(b));

  const double nan = std::numeric_limits<double>::quiet_NaN();
  while (!queue.empty()) {
    const Candidate c = queue.top();
    queue.pop();
    if (!alive[c.a] || !alive[c.b]) continue;  // stale: one side has merged since
    int p = c.a, s = c.b;
    if (!is_primary(h.nodes[p], h.nodes[s])) std::swap(p, s);
    const HierarchyNode& P = h.nodes[p];
    const HierarchyNode& S = h.nodes[s];
    const auto [dr, dv, m] = relative(P, S);
    RejectedPair rec;
    rec.primary = p;
    rec.secondary = s;
    rec.energy_J = pair_energy_J(P, S, params.G);
    rec.orbit = orbital_elements(params.G * m, dr, dv, params.reference_axis);
    rec.r_hill_m = hill_radius_m(m, params.a_sun_m, params.M_sun_kg);
    auto reject = [&](PairVerdict v, double measured, double limit, std::string detail) {
      rec.verdict = v;
      rec.measured = measured;
      rec.limit = limit;
      rec.detail = std::move(detail);
      h.rejected.push_back(rec);
    };
    if (rec.orbit.status != OrbitStatus::ok) {
      reject(PairVerdict::coincident, nan, nan, "no orbit (coincident centres of mass)");
      continue;
    }
    if (params.apply_hill_cut && !(rec.orbit.a_m < params.hill_factor * rec.r_hill_m)) {
      const double x = rec.orbit.a_m / rec.r_hill_m;
      reject(PairVerdict::outside_hill, x, params.hill_factor,
             "a/R_Hill = " + fmt(x) + " >= " + fmt(params.hill_factor));
      continue;
    }
    // Contact (spec hierarchy.md 1.4, companion -q 0): a bound pair of bodies whose
    // periapsis is below the sum of their radii bounces; it is one member (paper Sec. 3.3).
    const bool bouncing = is_body(P) && is_body(S) && rec.orbit.periapsis_m < P.radius_m + S.radius_m;
    const int members = bouncing ? 1 : P.multiplicity + S.multiplicity;
    if (params.max_multiplicity && members > *params.max_multiplicity) {
      reject(PairVerdict::over_cap, members, *params.max_multiplicity,
             std::to_string(members) + " members > " + std::to_string(*params.max_multiplicity));
      continue;
    }
    if (params.check_stability && !bouncing) {
      const StabilityMiss miss = unstable_inner_orbit(P, S, m, rec.orbit, params);
      if (!miss.stable) {
        reject(PairVerdict::unstable, miss.ratio, miss.limit,
               "a_out(1-e_out)/a_in = " + fmt(miss.ratio) + " <= " + fmt(miss.limit) +
                   (rec.orbit.e >= 1.0 ? " (e_out >= 1)" : ""));
        continue;
      }
    }
    if (params.history_check) {
      if (auto why = params.history_check(largest_body(P, bodies), largest_body(S, bodies), bouncing)) {
        reject(PairVerdict::transient, nan, nan, *why);
        continue;
      }
    }
    HierarchyNode node = merged_node(p, s, P, S, rec, members, bouncing, bodies);
    const int id = static_cast<int>(h.nodes.size());
    h.nodes[p].parent = id;
    h.nodes[s].parent = id;
    alive[p] = alive[s] = 0;
    h.nodes.push_back(std::move(node));
    alive.push_back(1);
    for (int other = 0; other < id; ++other)
      if (alive[other]) consider(other, id);
  }
  for (std::size_t k = 0; k < h.nodes.size(); ++k)
    if (alive[k]) h.roots.push_back(static_cast<int>(k));
  std::sort(h.roots.begin(), h.roots.end(), [&](int x, int y) {
    return is_primary(h.nodes[x], h.nodes[y]);
  });
  return h;
}

}  // namespace cairn
