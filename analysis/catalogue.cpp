#include "analysis/catalogue.hpp"

#include <algorithm>
#include <cmath>
#include <exception>
#include <functional>
#include <string>
#include <utility>

#include "analysis/aggregate_shape.hpp"
#include "core/error.hpp"
#include "core/text.hpp"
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

const char* hill_cut_name(HillCut c) {
  static constexpr std::pair<HillCut, const char*> names[] = {
      {HillCut::if_tides, "if-tides"}, {HillCut::always, "always"}, {HillCut::never, "never"}};
  return enum_name(c, names);
}

const char* planetesimal_criterion_name(PlanetesimalCriterion c) {
  static constexpr std::pair<PlanetesimalCriterion, const char*> names[] = {
      {PlanetesimalCriterion::particles, "particles"}, {PlanetesimalCriterion::mass, "mass"},
      {PlanetesimalCriterion::both, "both"}};
  return enum_name(c, names);
}

bool is_planetesimal(std::size_t n_particles, double mass_kg, const AnalysisParams& params) {
  const bool by_count = n_particles >= params.aggregates.min_particles;
  const bool by_mass = n_particles > 0 && mass_kg >= params.planetesimal_min_mass_kg;
  switch (params.planetesimal_criterion) {
    case PlanetesimalCriterion::particles: return by_count;
    case PlanetesimalCriterion::mass: return by_mass;
    case PlanetesimalCriterion::both: return by_count && by_mass;
  }
  return by_count;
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
  if (!(params.planetesimal_min_mass_kg > 0.0) || !std::isfinite(params.planetesimal_min_mass_kg))
    throw Error("planetesimal_min_mass_kg must be > 0 (got " + std::to_string(params.planetesimal_min_mass_kg) + ")");
  validate(params.persistence);
}

constexpr double kRadToDeg = 180.0 / units::pi;

}  // namespace

namespace {

// Spin and shape of every planetesimal (aggregates are independent: filled in parallel,
// each one's result depends only on its own members, so the thread count does not matter).
void fill_planetesimals(const Particles& P, const Aggregates& agg, const AnalysisParams& params, Catalogue& cat) {
  std::vector<std::uint32_t> planetesimal_ids;
  for (std::uint32_t k = 0; k < agg.size(); ++k)
    if (is_planetesimal(agg.members[k].size(), agg.mass_kg[k], params)) planetesimal_ids.push_back(k);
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

// The hierarchy of this snapshot: the single-snapshot one (recorded for later snapshots)
// and, when earlier snapshots are given, the one that keeps only persistent pairs.
void build_catalogue_hierarchy(const Snapshot& snapshot, const CloudReference& cloud, const AnalysisParams& params,
                               const Particles& P, const Aggregates& agg, const std::vector<Body>& bodies,
                               std::span<const BindingRecord> previous, Catalogue& cat) {
  HierarchyParams hp;
  hp.G = snapshot.G;
  hp.a_sun_m = cloud.a_sun_m;
  hp.pair_order = params.pair_order;
  // The Hill cut belongs to a cloud in the solar tide (paper Sec. 2.2); without tides
  // nothing in the run limits a binary to its Hill sphere.
  cat.hill_cut_applied = params.hill_cut == HillCut::always ||
                         (params.hill_cut == HillCut::if_tides && snapshot.frame.has_value());
  hp.apply_hill_cut = cat.hill_cut_applied;
  hp.hill_factor = params.hill_factor;
  hp.max_multiplicity = params.max_multiplicity;
  hp.check_stability = params.check_stability;
  hp.reference_axis = cloud.reference_axis;
  // Single-snapshot hierarchy first: it is what later snapshots check against.
  const Hierarchy single = build_hierarchy(bodies, hp);
  cat.single_snapshot_system_of_aggregate.assign(agg.size(), -1);
  for (std::size_t s = 0; s < single.roots.size(); ++s)
    for (std::uint32_t b : single.nodes[single.roots[s]].bodies)
      cat.single_snapshot_system_of_aggregate[bodies[b].id] = static_cast<int>(s);
  cat.persistence = persistence_basis(previous.size(), params.persistence);
  if (snapshots_checked(previous.size(), params.persistence) == 0) {
    cat.hierarchy = single;
  } else {
    std::vector<std::vector<std::uint64_t>> body_particles(bodies.size());
    for (std::size_t j = 0; j < bodies.size(); ++j)
      for (std::uint32_t i : agg.members[bodies[j].id]) body_particles[j].push_back(P.id[i]);
    hp.history_check = make_history_check(previous, std::move(body_particles), params.persistence);
    cat.hierarchy = build_hierarchy(bodies, hp);
  }
}

// Nested pairs of aggregate ids, space-separated, "((0 1) 2)"; a bouncing group flat in
// brackets, "[3 7]".
std::string structure_of(const Hierarchy& H, const std::vector<Body>& bodies, int node) {
  const HierarchyNode& N = H.nodes[node];
  if (N.is_leaf()) return std::to_string(N.key);
  std::string out(1, N.bouncing ? '[' : '(');
  if (N.bouncing) {
    for (std::size_t k = 0; k < N.bodies.size(); ++k) {
      if (k) out.push_back(' ');
      out.append(std::to_string(bodies[N.bodies[k]].id));
    }
    return out + "]";
  }
  out.append(structure_of(H, bodies, N.primary));
  out.push_back(' ');
  out.append(structure_of(H, bodies, N.secondary));
  out.push_back(')');
  return out;
}

int root_of(const Hierarchy& H, int node) {
  while (H.nodes[node].parent >= 0) node = H.nodes[node].parent;
  return node;
}

// Systems (one per root, decreasing mass), their mutual orbits top down, the binary of each
// multiple system (the orbit between its two largest members), then the bouncing pairs.
// Returns the system of every root node.
std::vector<int> list_systems(const Hierarchy& H, const std::vector<Body>& bodies, const CloudReference& cloud,
                              const AnalysisParams& params, Catalogue& cat) {
  // Members: leaves and bouncing groups (the top-most bouncing node of a group).
  auto is_member = [&](int node) { return H.nodes[node].is_leaf() || H.nodes[node].bouncing; };
  auto structure = [&](int node) { return structure_of(H, bodies, node); };
  // The orbit of node's primary and secondary about each other, in system `system_id`.
  auto orbit_row = [&](int node, int system_id, int level) {
    const HierarchyNode& N = H.nodes[node];
    const HierarchyNode& A = H.nodes[N.primary];
    const HierarchyNode& B = H.nodes[N.secondary];
    OrbitRecord o;
    o.system_id = system_id;
    o.node = level < 0 ? -1 : node;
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
    o.category = binary_category(o.m1_kg, o.m2_kg, cloud.mass_kg, params.categories);
    return o;
  };
  // A pairing inside a bouncing group (no level: not a mutual orbit of the system).
  auto bouncing_row = [&](int node, int system_id) {
    OrbitRecord o = orbit_row(node, system_id, -1);
    o.bouncing = true;
    return o;
  };
  std::vector<OrbitRecord> bouncing_rows;
  std::vector<int> system_of_root(H.nodes.size(), -1);
  for (std::size_t s = 0; s < H.roots.size(); ++s) {
    const int root = H.roots[s];
    system_of_root[root] = static_cast<int>(s);
    const HierarchyNode& R = H.nodes[root];
    SystemRecord sys;
    sys.system_id = static_cast<int>(s);
    sys.root_node = root;
    sys.multiplicity = R.multiplicity;
    for (std::uint32_t b : R.bodies) sys.member_ids.push_back(bodies[b].id);  // ids ascending = mass descending
    sys.primary_id = sys.member_ids.front();
    sys.total_mass_kg = R.mass_kg;
    if (!is_member(root)) {
      const int a = H.nodes[R.primary].multiplicity, b = H.nodes[R.secondary].multiplicity;
      sys.architecture = std::to_string(std::max(a, b)) + "+" + std::to_string(std::min(a, b));
    }
    sys.structure = structure(root);
    for (std::uint32_t b : R.bodies) cat.planetesimals[b].system_id = sys.system_id;
    // Mutual orbits, top down, primary side first; members (bodies, bouncing groups) end the walk.
    std::vector<int> members;
    std::function<void(int, int)> walk = [&](int node, int level) {
      const HierarchyNode& N = H.nodes[node];
      if (is_member(node)) {
        members.push_back(node);
        if (N.bouncing) {
          std::vector<std::uint32_t> group;
          for (std::uint32_t b : N.bodies) group.push_back(bodies[b].id);
          sys.bouncing_groups.push_back(std::move(group));
          std::function<void(int)> rows = [&](int k) {  // every bouncing pairing inside the group
            if (!H.nodes[k].bouncing) return;
            bouncing_rows.push_back(bouncing_row(k, sys.system_id));
            rows(H.nodes[k].primary);
            rows(H.nodes[k].secondary);
          };
          rows(node);
        }
        return;
      }
      OrbitRecord o = orbit_row(node, sys.system_id, level);
      if (N.parent >= 0)
        o.mutual_inclination_deg =
            angle_between_rad(N.orbit.h_m2_s, H.nodes[N.parent].orbit.h_m2_s) * kRadToDeg;
      cat.orbits.push_back(o);
      walk(N.primary, level + 1);
      walk(N.secondary, level + 1);
    };
    walk(root, 0);
    // The most massive member (a bouncing group weighs its whole mass); ties: lower key.
    std::sort(members.begin(), members.end(), [&](int x, int y) {
      if (H.nodes[x].mass_kg != H.nodes[y].mass_kg) return H.nodes[x].mass_kg > H.nodes[y].mass_kg;
      return H.nodes[x].key < H.nodes[y].key;
    });
    sys.primary_mass_fraction = H.nodes[members.front()].mass_kg / cloud.mass_kg;
    // The binary of a multiple system: the orbit that separates its two largest members
    // (their lowest common ancestor), so a triple or quadruple counts once.
    if (members.size() >= 2) {
      int node = members[1];
      auto contains = [&](int anc, int x) {
        while (x >= 0 && x != anc) x = H.nodes[x].parent;
        return x == anc;
      };
      while (!contains(node, members[0])) node = H.nodes[node].parent;
      for (const OrbitRecord& o : cat.orbits)
        if (o.node == node) cat.binaries.push_back(o);
    }
    cat.systems.push_back(std::move(sys));
  }
  // Bouncing pairs: listed (bouncing = 1) after the binaries.
  cat.binaries.insert(cat.binaries.end(), bouncing_rows.begin(), bouncing_rows.end());
  return system_of_root;
}

// Every rejected pair, under each system that holds one of its two sides.
void list_rejections(const Hierarchy& H, const std::vector<Body>& bodies, const std::vector<int>& system_of_root,
                     Catalogue& cat) {
  // Rejections, under every system that holds one of the two sides.
  for (const RejectedPair& r : H.rejected) {
    std::string line = structure_of(H, bodies, r.primary) + "/" + structure_of(H, bodies, r.secondary) + " " +
                       pair_verdict_name(r.verdict) +
                       " " + pair_criterion_name(r.verdict) + ": " + r.detail;
    const int sa = system_of_root[root_of(H, r.primary)], sb = system_of_root[root_of(H, r.secondary)];
    cat.systems[static_cast<std::size_t>(sa)].rejections.push_back(line);
    if (sb != sa) cat.systems[static_cast<std::size_t>(sb)].rejections.push_back(line);
  }
}

}  // namespace

Catalogue analyze_snapshot(const Snapshot& snapshot, const CloudReference& cloud,
                           const AnalysisParams& params,
                           std::optional<std::span<const IndexPair>> contacts) {
  return analyze_snapshot(snapshot, cloud, params, contacts, {});
}

BindingRecord binding_record(const Catalogue& c) {
  return make_binding_record(c.time_s, c.particle_id, c.particle_aggregate, c.single_snapshot_system_of_aggregate);
}

Catalogue analyze_snapshot(const Snapshot& snapshot, const CloudReference& cloud,
                           const AnalysisParams& params,
                           std::optional<std::span<const IndexPair>> contacts,
                           std::span<const BindingRecord> previous) {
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
  build_catalogue_hierarchy(snapshot, cloud, params, P, agg, bodies, previous, cat);
  const std::vector<int> system_of_root = list_systems(cat.hierarchy, bodies, cloud, params, cat);
  list_rejections(cat.hierarchy, bodies, system_of_root, cat);
  return cat;
}

}  // namespace cairn
