#pragma once
// One snapshot -> the catalogue: aggregates, planetesimal properties (spin, shape),
// bound systems and their mutual orbits. Column meanings: ANALYSIS.md C.
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "analysis/aggregates.hpp"
#include "analysis/hierarchy.hpp"
#include "analysis/persistence.hpp"
#include "analysis/spin.hpp"
#include "core/snapshot.hpp"

namespace cairn {

// Binary categories after Robinson et al. (2020) as the paper uses them; the paper's
// printed inequalities are garbled, this is the reading in ANALYSIS.md H5.
struct BinaryCategoryParams {
  double observable_min_mass_fraction = 0.075;  // (m1 + m2)/M_cloud >= this ...
  double observable_min_mass_ratio = 0.075;     // ... and m2/m1 >= this
  double satellite_min_mass_ratio = 1.0e-3;     // satellite: min < m2/m1 < max
  double satellite_max_mass_ratio = 1.0e-2;
  double atomistic_max_mass_fraction = 3.1622776601683795e-3;  // 10^-2.5: (m1 + m2)/M_cloud < this
};
// "observable", "satellite", "atomistic" (first that applies, in that order) or "other".
std::string binary_category(double m1_kg, double m2_kg, double cloud_mass_kg,
                            const BinaryCategoryParams& params);

// Whether pairs beyond hill_factor R_Hill are rejected (ANALYSIS.md H3).
enum class HillCut {
  if_tides,  // default: only when the snapshot says the solar tide was on (a /frame group)
  always,
  never,
};
const char* hill_cut_name(HillCut c);  // "if-tides", "always", "never"

// Which aggregates are planetesimals (ANALYSIS.md A6).
enum class PlanetesimalCriterion {
  particles,  // default: n >= aggregates.min_particles (the paper's "10 or more")
  mass,       // mass >= planetesimal_min_mass_kg (compare resolutions at equal mass)
  both,       // both of the above
};
const char* planetesimal_criterion_name(PlanetesimalCriterion c);  // "particles", "mass", "both"

// 10 of the paper's particles (4.19e13 kg each, paper Sec. 2.2).
inline constexpr double kPaperPlanetesimalMinMassKg = 4.19e14;

struct AnalysisParams {
  AggregateParams aggregates;
  SpinParams spin;
  double bulk_density_kg_m3 = 660.0;   // ellipsoid semi-axes and omega_d (paper Sec. 3.7)
  double hill_factor = 1.0;
  std::optional<int> max_multiplicity;
  bool check_stability = true;
  BinaryCategoryParams categories;
  HillCut hill_cut = HillCut::if_tides;
  PairOrder pair_order = PairOrder::shortest_period;
  PlanetesimalCriterion planetesimal_criterion = PlanetesimalCriterion::particles;
  double planetesimal_min_mass_kg = kPaperPlanetesimalMinMassKg;  // used by the mass criteria
  PersistenceParams persistence;       // K, used when earlier snapshots are given
};
// Planetesimal test under params (criterion, min_particles, planetesimal_min_mass_kg).
bool is_planetesimal(std::size_t n_particles, double mass_kg, const AnalysisParams& params);

// What the cloud contributes: from /cloud or from the user's flags.
struct CloudReference {
  double mass_kg = 0.0;
  double a_sun_m = 0.0;
  Vec3 reference_axis = Vec3::UnitZ();
};

struct AggregateRecord {
  std::uint32_t aggregate_id = 0;
  RigidSpin spin;                      // mass, COM, velocity, L, omega, period, mode
  double diameter_m = 0.0;             // solid-equivalent: 2 (sum r_i^3)^(1/3)
  double a_m = 0.0, b_m = 0.0, c_m = 0.0;  // inertia ellipsoid rescaled to bulk_density_kg_m3
  double beta = 0.0, gamma = 0.0;
  double Omega = 0.0;                  // |omega| / omega_d(bulk density)
  std::optional<double> phi_min_deg;   // empty: no cohesionless state holds
  std::string shape_class;
  double hull_volume_m3 = 0.0;         // convex hull of the member spheres (shapes/hull.cpp)
  double packing_fraction = 0.0;       // solid volume of the members / hull volume
  int system_id = -1;
};

struct SystemRecord {
  int system_id = 0;
  int root_node = -1;
  int multiplicity = 1;
  std::uint32_t primary_id = 0;
  std::vector<std::uint32_t> member_ids;   // aggregate ids by decreasing mass
  double total_mass_kg = 0.0;
  double primary_mass_fraction = 0.0;      // m1 / M_cloud
  std::string architecture;                // sizes of the top split, "1+1", "2+1", "2+2", "3+1"; "" for singles
  std::string structure;                   // nested pairs of aggregate ids, space-separated (no commas in CSV), e.g. "((0 3) (1 2))"; a bouncing group in brackets "[3 7]"
  std::vector<std::vector<std::uint32_t>> bouncing_groups;  // aggregates that form one bouncing member, by id
  std::vector<std::string> rejections;     // rejected pairs involving the system: "SIDE/SIDE verdict criterion: detail"
};

// One mutual orbit: the secondary node about the primary node.
struct OrbitRecord {
  int system_id = -1;
  int node = -1;                      // hierarchy node (internal), -1 for a bouncing pair
  int level = 0;                      // 0 = top of its system
  std::uint32_t primary_id = 0, secondary_id = 0;  // largest aggregate on each side
  std::vector<std::uint32_t> primary_members, secondary_members;
  double m1_kg = 0.0, m2_kg = 0.0;    // masses of the two sides
  OrbitalElements orbit;
  double r_hill_m = 0.0;
  double energy_J = 0.0;
  std::optional<double> mutual_inclination_deg;  // against the parent orbit (none at the top)
  bool bouncing = false;
  std::string category;
};

struct Catalogue {
  double time_s = 0.0;
  std::uint64_t step = 0;
  CloudReference cloud;
  AnalysisParams params;
  std::string frame = "inertial";             // "hill" when velocities were converted
  std::string contacts_source = "geometric";  // or "sidecar"
  std::size_t n_particles = 0;
  std::vector<std::uint64_t> particle_id;        // input order
  std::vector<std::uint32_t> particle_aggregate; // aggregate id per particle
  std::vector<std::uint32_t> aggregate_n_particles;  // every aggregate
  std::vector<double> aggregate_mass_kg;
  std::vector<AggregateRecord> planetesimals;    // aggregates with >= min_particles, by id
  std::vector<SystemRecord> systems;             // by decreasing total mass
  std::vector<OrbitRecord> binaries;             // one per multiple system (its two largest members), then bouncing pairs
  std::vector<OrbitRecord> orbits;               // every merge of the hierarchy (bouncing groups excluded)
  Hierarchy hierarchy;                           // bodies = planetesimals in id order
  bool hill_cut_applied = true;                  // from params.hill_cut and the snapshot's frame
  std::string persistence = "single-snapshot";   // persistence_basis(): how many snapshots a pair had to be bound in
  std::vector<int> single_snapshot_system_of_aggregate;  // by aggregate id, -1 below the threshold (for BindingRecord)
  double largest_mass_kg() const { return aggregate_mass_kg.empty() ? 0.0 : aggregate_mass_kg[0]; }
};

// Velocities (and particle spins) of a Hill-frame snapshot in the inertial frame:
// v_in = v_rot + Omega z x r, w_in = w_rot + Omega z. Identity without /frame.
Particles inertial_particles(const Snapshot& snapshot);

// Throws cairn::Error for bad parameters or a non-positive cloud mass / a_sun.
// `contacts`: a contact list to use instead of the geometric search (PKDGRAV sidecar).
Catalogue analyze_snapshot(const Snapshot& snapshot, const CloudReference& cloud,
                           const AnalysisParams& params,
                           std::optional<std::span<const IndexPair>> contacts = std::nullopt);
// The same, keeping only pairs bound in each of the last K snapshots: `previous` holds
// binding_record() of earlier snapshots of the same run, oldest first (the last K - 1
// are used; fewer give a shorter check, named in Catalogue::persistence).
Catalogue analyze_snapshot(const Snapshot& snapshot, const CloudReference& cloud,
                           const AnalysisParams& params,
                           std::optional<std::span<const IndexPair>> contacts,
                           std::span<const BindingRecord> previous);
// What this snapshot tells later ones (single-snapshot binding).
BindingRecord binding_record(const Catalogue& catalogue);

}  // namespace cairn
