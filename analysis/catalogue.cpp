#include "analysis/catalogue.hpp"

#include <algorithm>
#include <cmath>
#include <exception>
#include <functional>
#include <string>

#include "analysis/aggregate_shape.hpp"
#include "core/error.hpp"
#include "core/units.hpp"

namespace cairn {

std::string binary_category(double m1, double m2, double cloud_mass,
                            const BinaryCategoryParams& c) {
  const double fraction = (m1 + m2) / cloud_mass;  // accretion efficiency
  const double ratio = m2 / m1;                    // mass ratio (m2 <= m1)
  if (fraction >= c.observable_min_mass_fraction && ratio >= c.observable_min_mass_ratio)
    return "observable";
  if (ratio > c.satellite_min_mass_ratio && ratio < c.satellite_max_mass_ratio) return "satellite";
  if (fraction < c.atomistic_max_mass_fraction) return "atomistic";
  return "other";
}

Particles inertial_particles(const Snapshot& snapshot) {
  Particles p = snapshot.particles;
  if (!snapshot.frame) return p;
  const double w = snapshot.frame->orbital_frequency_rad_s;
  const Vec3 Omega(0.0, 0.0, w);
  for (std::size_t i = 0; i < p.size(); ++i) {
    p.velocity_m_s[i] += Omega.cross(p.position_m[i]);  // v_in = v_rot + Omega x r
    p.spin_rad_s[i] += Omega;                            // w_in = w_rot + Omega
  }
  return p;
}

namespace {

void validate_inputs(const CloudReference& cloud, const AnalysisParams& params) {
  validate(params.aggregates);
  if (!(cloud.mass_kg > 0.0) || !std::isfinite(cloud.mass_kg))
    throw Error("cloud mass must be > 0 (give --cloud-mass-kg or a /cloud group); got " +
                std::to_string(cloud.mass_kg));
  if (!(cloud.a_sun_m > 0.0) || !std::isfinite(cloud.a_sun_m))
    throw Error("heliocentric distance a_sun must be > 0 (give --a-sun-au or a /cloud group); got " +
                std::to_string(cloud.a_sun_m));
  if (!(cloud.reference_axis.norm() > 0.0) || !cloud.reference_axis.allFinite())
    throw Error("reference axis must be a finite nonzero vector");
  if (!(params.bulk_density_kg_m3 > 0.0) || !std::isfinite(params.bulk_density_kg_m3))
    throw Error("bulk_density_kg_m3 must be > 0 (got " + std::to_string(params.bulk_density_kg_m3) + ")");
}

constexpr double kRadToDeg = 180.0 / units::pi;

}  // namespace

namespace {

// Spin and shape of every planetesimal (aggregates are independent: filled in parallel,
// each one's result depends only on its own members, so the thread count does not matter).
void fill_planetesimals(const Particles& P, const Aggregates& agg, const AnalysisParams& params, Catalogue& cat) {
  std::vector<std::uint32_t> planetesimal_ids;
  for (std::uint32_t k = 0; k < agg.size(); ++k)
    if (agg.members[k].size() >= params.aggregates.min_particles) planetesimal_ids.push_back(k);
  cat.planetesimals.resize(planetesimal_ids.size());
  const long n_p = static_cast<long>(planetesimal_ids.size());
  // Exceptions must not leave the parallel region: keep each one, rethrow the first by index.
  std::vector<std::exception_ptr> failure(planetesimal_ids.size());
#pragma omp parallel for schedule(dynamic)
  for (long j = 0; j < n_p; ++j) {
    try {
      const std::uint32_t k = planetesimal_ids[static_cast<std::size_t>(j)];
      AggregateRecord& rec = cat.planetesimals[static_cast<std::size_t>(j)];
      rec.aggregate_id = k;
      rec.spin = rigid_spin(P, agg.members[k], params.spin);
      double r3 = 0.0;
      for (std::uint32_t i : agg.members[k]) r3 += std::pow(P.radius_m[i], 3);
      rec.diameter_m = 2.0 * std::cbrt(r3);  // sphere of the same solid volume
      fill_shape(P, agg.members[k], params.bulk_density_kg_m3, rec);
    } catch (...) {
      failure[static_cast<std::size_t>(j)] = std::current_exception();
    }
  }
  for (std::size_t j = 0; j < failure.size(); ++j) {
    if (!failure[j]) continue;
    try {
      std::rethrow_exception(failure[j]);
    } catch (const std::exception& e) {
      throw Error("aggregate " + std::to_string(planetesimal_ids[j]) + ": " + e.what());
    }
  }

}

// Systems, one per root in root order (decreasing mass), and their mutual orbits top
// down; system_of_node maps every hierarchy node to its system.
void list_systems(const Hierarchy& H, const std::vector<Body>& bodies, const CloudReference& cloud,
                  const AnalysisParams& params, Catalogue& cat, std::vector<int>& system_of_node) {
  system_of_node.assign(H.nodes.size(), -1);
  std::function<std::string(int)> structure = [&](int node) -> std::string {
    const HierarchyNode& N = H.nodes[node];
    if (N.is_leaf()) return std::to_string(N.key);
    std::string out(1, '(');
    out.append(structure(N.primary));
    out.push_back(' ');
    out.append(structure(N.secondary));
    out.push_back(')');
    return out;
  };
  for (std::size_t s = 0; s < H.roots.size(); ++s) {
    const int root = H.roots[s];
    const HierarchyNode& R = H.nodes[root];
    SystemRecord sys;
    sys.system_id = static_cast<int>(s);
    sys.root_node = root;
    sys.multiplicity = R.multiplicity;
    for (std::uint32_t b : R.bodies) sys.member_ids.push_back(bodies[b].id);  // ids ascending = mass descending
    sys.primary_id = sys.member_ids.front();
    sys.total_mass_kg = R.mass_kg;
    sys.primary_mass_fraction = bodies[R.bodies.front()].mass_kg / cloud.mass_kg;
    if (!R.is_leaf()) {
      const int a = H.nodes[R.primary].multiplicity, b = H.nodes[R.secondary].multiplicity;
      sys.architecture = std::to_string(std::max(a, b)) + "+" + std::to_string(std::min(a, b));
    }
    sys.structure = structure(root);
    for (std::uint32_t b : R.bodies) cat.planetesimals[b].system_id = sys.system_id;
    // Mutual orbits, top down, primary side first.
    std::function<void(int, int)> walk = [&](int node, int level) {
      const HierarchyNode& N = H.nodes[node];
      system_of_node[node] = sys.system_id;
      if (N.is_leaf()) return;
      const HierarchyNode& A = H.nodes[N.primary];
      const HierarchyNode& B = H.nodes[N.secondary];
      OrbitRecord o;
      o.system_id = sys.system_id;
      o.node = node;
      o.level = level;
      o.primary_id = A.key;
      o.secondary_id = B.key;
      for (std::uint32_t b : A.bodies) o.primary_members.push_back(bodies[b].id);
      for (std::uint32_t b : B.bodies) o.secondary_members.push_back(bodies[b].id);
      o.m1_kg = A.mass_kg;
      o.m2_kg = B.mass_kg;
      o.orbit = N.orbit;
      o.r_hill_m = N.r_hill_m;
      o.energy_J = N.energy_J;
      if (N.parent >= 0)
        o.mutual_inclination_deg =
            angle_between_rad(N.orbit.h_m2_s, H.nodes[N.parent].orbit.h_m2_s) * kRadToDeg;
      o.category = binary_category(o.m1_kg, o.m2_kg, cloud.mass_kg, params.categories);
      cat.orbits.push_back(o);
      walk(N.primary, level + 1);
      walk(N.secondary, level + 1);
    };
    walk(root, 0);
    cat.systems.push_back(std::move(sys));
  }
}

// The binary of a multiple system: the orbit that separates its two largest members
// (their lowest common ancestor), so a triple or quadruple counts once.
void list_binaries(const Hierarchy& H, const std::vector<Body>& bodies, Catalogue& cat) {
  for (const SystemRecord& sys : cat.systems) {
    if (sys.multiplicity < 2) continue;
    int node = -1;  // leaf of the second-largest member
    for (std::size_t j = 0; j < bodies.size(); ++j)
      if (bodies[j].id == sys.member_ids[1]) node = static_cast<int>(j);
    const std::uint32_t first = sys.member_ids[0];
    auto contains_first = [&](int n) {
      const auto& b = H.nodes[n].bodies;
      return std::any_of(b.begin(), b.end(), [&](std::uint32_t x) { return bodies[x].id == first; });
    };
    while (!contains_first(node)) node = H.nodes[node].parent;
    for (const OrbitRecord& o : cat.orbits)
      if (o.node == node) cat.binaries.push_back(o);
  }
}

// Bouncing pairs: listed (bouncing = 1) under the system of their primary, never merged.
void list_bouncing_pairs(const Hierarchy& H, const CloudReference& cloud, const AnalysisParams& params,
                         const std::vector<int>& system_of_node, Catalogue& cat) {
  for (const RejectedPair& r : H.rejected) {
    if (r.verdict != PairVerdict::bouncing) continue;
    const HierarchyNode& A = H.nodes[r.primary];
    const HierarchyNode& B = H.nodes[r.secondary];
    OrbitRecord o;
    int top = r.primary;
    while (H.nodes[top].parent >= 0) top = H.nodes[top].parent;
    o.system_id = system_of_node[top];
    o.node = -1;
    o.level = -1;
    o.primary_id = A.key;
    o.secondary_id = B.key;
    o.primary_members = {A.key};
    o.secondary_members = {B.key};
    o.m1_kg = A.mass_kg;
    o.m2_kg = B.mass_kg;
    o.orbit = r.orbit;
    o.r_hill_m = r.r_hill_m;
    o.energy_J = r.energy_J;
    o.bouncing = true;
    o.category = binary_category(o.m1_kg, o.m2_kg, cloud.mass_kg, params.categories);
    cat.binaries.push_back(o);
  }
}

}  // namespace

Catalogue analyze_snapshot(const Snapshot& snapshot, const CloudReference& cloud,
                           const AnalysisParams& params,
                           std::optional<std::span<const IndexPair>> contacts) {
  validate_inputs(cloud, params);
  Catalogue cat;
  cat.time_s = snapshot.time_s;
  cat.step = snapshot.step;
  cat.cloud = cloud;
  cat.params = params;
  cat.frame = snapshot.frame ? "hill" : "inertial";
  cat.contacts_source = contacts ? "sidecar" : "geometric";
  const Particles P = inertial_particles(snapshot);
  cat.n_particles = P.size();
  cat.particle_id = P.id;

  const Aggregates agg = contacts ? group_aggregates(P, *contacts) : find_aggregates(P, params.aggregates);
  cat.particle_aggregate = agg.aggregate_of;
  cat.aggregate_mass_kg = agg.mass_kg;
  cat.aggregate_n_particles.reserve(agg.size());
  for (const auto& m : agg.members) cat.aggregate_n_particles.push_back(static_cast<std::uint32_t>(m.size()));

  fill_planetesimals(P, agg, params, cat);

  // Bound hierarchy among planetesimals.
  std::vector<Body> bodies(cat.planetesimals.size());
  for (std::size_t j = 0; j < bodies.size(); ++j) {
    const AggregateRecord& rec = cat.planetesimals[j];
    bodies[j] = Body{rec.aggregate_id, rec.spin.mass_kg, rec.spin.com_m, rec.spin.velocity_m_s,
                     rec.spin.bounding_radius_m};
  }
  HierarchyParams hp;
  hp.G = snapshot.G;
  hp.a_sun_m = cloud.a_sun_m;
  hp.hill_factor = params.hill_factor;
  hp.max_multiplicity = params.max_multiplicity;
  hp.check_stability = params.check_stability;
  hp.reference_axis = cloud.reference_axis;
  cat.hierarchy = build_hierarchy(bodies, hp);
  const Hierarchy& H = cat.hierarchy;

  std::vector<int> system_of_node;
  list_systems(H, bodies, cloud, params, cat, system_of_node);
  list_binaries(H, bodies, cat);
  list_bouncing_pairs(H, cloud, params, system_of_node, cat);
  return cat;
}

}  // namespace cairn
