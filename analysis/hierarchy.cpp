#include "analysis/hierarchy.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <queue>
#include <string>
#include <unordered_set>

#include "core/error.hpp"

namespace cairn {

namespace {

struct Candidate {
  double energy_J;
  std::uint32_t key_lo, key_hi;
  int a, b;
};
// Min-heap on (E, smaller key, larger key): the most bound pair first; keys are
// unique among live nodes, so the order is total and independent of input order.
struct LaterCandidate {
  bool operator()(const Candidate& x, const Candidate& y) const {
    if (x.energy_J != y.energy_J) return x.energy_J > y.energy_J;
    if (x.key_lo != y.key_lo) return x.key_lo > y.key_lo;
    return x.key_hi > y.key_hi;
  }
};

// Primary = heavier node, the lower key on equal masses.
bool is_primary(const HierarchyNode& x, const HierarchyNode& y) {
  if (x.mass_kg != y.mass_kg) return x.mass_kg > y.mass_kg;
  return x.key < y.key;
}

// Point-mass two-body energy E = mu_red (|dv|^2/2 - G M/|dr|) (Bate 2009; spec hierarchy.md 0.2).
double pair_energy_J(const HierarchyNode& x, const HierarchyNode& y, double G) {
  const Vec3 dr = y.position_m - x.position_m;
  const Vec3 dv = y.velocity_m_s - x.velocity_m_s;
  const double m = x.mass_kg + y.mass_kg;
  const double mu_red = x.mass_kg * y.mass_kg / m;
  const double r = dr.norm();
  if (r == 0.0) return -std::numeric_limits<double>::infinity();
  return mu_red * (0.5 * dv.squaredNorm() - G * m / r);
}

}  // namespace

const char* pair_verdict_name(PairVerdict v) {
  switch (v) {
    case PairVerdict::merged: return "merged";
    case PairVerdict::coincident: return "coincident";
    case PairVerdict::outside_hill: return "outside-hill";
    case PairVerdict::bouncing: return "bouncing";
    case PairVerdict::over_cap: return "over-cap";
    case PairVerdict::unstable: return "unstable";
  }
  return "unknown";
}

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

Hierarchy build_hierarchy(std::span<const Body> bodies, const HierarchyParams& params) {
  validate(params);
  Hierarchy h;
  const std::size_t n = bodies.size();
  h.nodes.reserve(2 * n);
  {
    std::unordered_set<std::uint32_t> seen;
    for (std::size_t k = 0; k < n; ++k) {
      const Body& b = bodies[k];
      if (!seen.insert(b.id).second)
        throw Error("build_hierarchy: duplicate body id " + std::to_string(b.id));
      if (!(b.mass_kg > 0.0) || !std::isfinite(b.mass_kg) || !b.position_m.allFinite() ||
          !b.velocity_m_s.allFinite() || !std::isfinite(b.radius_m))
        throw Error("build_hierarchy: body " + std::to_string(b.id) +
                    " has a non-positive mass or a non-finite state");
      HierarchyNode leaf;
      leaf.key = b.id;
      leaf.mass_kg = b.mass_kg;
      leaf.position_m = b.position_m;
      leaf.velocity_m_s = b.velocity_m_s;
      leaf.bodies = {static_cast<std::uint32_t>(k)};
      h.nodes.push_back(std::move(leaf));
    }
  }
  std::vector<char> alive(n, 1);
  std::priority_queue<Candidate, std::vector<Candidate>, LaterCandidate> queue;
  auto consider = [&](int a, int b) {
    const double E = pair_energy_J(h.nodes[a], h.nodes[b], params.G);
    if (E < 0.0) {  // bound: strictly negative energy
      const std::uint32_t ka = h.nodes[a].key, kb = h.nodes[b].key;
      queue.push({E, std::min(ka, kb), std::max(ka, kb), a, b});
    }
  };
  for (std::size_t a = 0; a < n; ++a)
    for (std::size_t b = a + 1; b < n; ++b) consider(static_cast<int>(a), static_cast<int>(b));

  while (!queue.empty()) {
    const Candidate c = queue.top();
    queue.pop();
    if (!alive[c.a] || !alive[c.b]) continue;  // stale: one side has merged since
    int p = c.a, s = c.b;
    if (!is_primary(h.nodes[p], h.nodes[s])) std::swap(p, s);
    const HierarchyNode& P = h.nodes[p];
    const HierarchyNode& S = h.nodes[s];
    const Vec3 dr = S.position_m - P.position_m;
    const Vec3 dv = S.velocity_m_s - P.velocity_m_s;
    const double m = P.mass_kg + S.mass_kg;
    RejectedPair rec;
    rec.primary = p;
    rec.secondary = s;
    rec.energy_J = c.energy_J;
    rec.orbit = orbital_elements(params.G * m, dr, dv, params.reference_axis);
    rec.r_hill_m = hill_radius_m(m, params.a_sun_m, params.M_sun_kg);
    auto reject = [&](PairVerdict v) {
      rec.verdict = v;
      h.rejected.push_back(rec);
    };
    if (rec.orbit.status != OrbitStatus::ok) { reject(PairVerdict::coincident); continue; }
    if (!(rec.orbit.a_m < params.hill_factor * rec.r_hill_m)) { reject(PairVerdict::outside_hill); continue; }
    if (P.is_leaf() && S.is_leaf() &&
        rec.orbit.periapsis_m < bodies[P.bodies[0]].radius_m + bodies[S.bodies[0]].radius_m) {
      reject(PairVerdict::bouncing);
      continue;
    }
    if (params.max_multiplicity && P.multiplicity + S.multiplicity > *params.max_multiplicity) {
      reject(PairVerdict::over_cap);
      continue;
    }
    if (params.check_stability) {
      // Each side that is already a system is the inner binary of the new outer orbit.
      bool stable = true;
      for (int inner : {p, s}) {
        const HierarchyNode& I = h.nodes[inner];
        if (I.is_leaf()) continue;
        const double other_mass = m - I.mass_kg;
        const double i_mut = angle_between_rad(I.orbit.h_m2_s, rec.orbit.h_m2_s);
        stable = stable && mardling_aarseth_stable(I.orbit.a_m, rec.orbit.a_m, rec.orbit.e,
                                                   other_mass / I.mass_kg, i_mut,
                                                   params.ma_coefficient,
                                                   params.ma_inclination_factor);
      }
      if (!stable) { reject(PairVerdict::unstable); continue; }
    }
    // Merge into a centre-of-mass node.
    HierarchyNode node;
    node.primary = p;
    node.secondary = s;
    node.key = std::min(P.key, S.key);
    node.multiplicity = P.multiplicity + S.multiplicity;
    node.mass_kg = m;
    node.position_m = P.position_m + (S.mass_kg / m) * dr;
    node.velocity_m_s = P.velocity_m_s + (S.mass_kg / m) * dv;
    node.bodies = P.bodies;
    node.bodies.insert(node.bodies.end(), S.bodies.begin(), S.bodies.end());
    std::sort(node.bodies.begin(), node.bodies.end(),
              [&](std::uint32_t x, std::uint32_t y) { return bodies[x].id < bodies[y].id; });
    node.orbit = rec.orbit;
    node.energy_J = c.energy_J;
    node.r_hill_m = rec.r_hill_m;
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
