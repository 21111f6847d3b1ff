#pragma once
// Bound hierarchies among planetesimals: repeatedly merge the eligible bound pair of
// nodes (point masses at the centres of mass) with the shortest orbital period into a
// centre-of-mass node, so inner orbits (a moon about a binary member) form before the
// orbits around them. Eligibility, tie-breaks, bouncing pairs: ANALYSIS.md H.
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <span>
#include <vector>

#include "analysis/orbits.hpp"
#include "core/particles.hpp"
#include "core/astro.hpp"
#include "core/units.hpp"

namespace cairn {

// A leaf: one planetesimal, in an inertial frame.
struct Body {
  std::uint32_t id = 0;          // unique; ties are broken by it (lower id wins)
  double mass_kg = 0.0;
  Vec3 position_m = Vec3::Zero();
  Vec3 velocity_m_s = Vec3::Zero();
  double radius_m = 0.0;         // radius for the bouncing test (the aggregate's bounding radius)
};

// Which bound pair is merged first (ANALYSIS.md H2).
enum class PairOrder {
  shortest_period,  // default: innermost orbits first (PKDGRAV companion -H, REBOUND)
  most_bound,       // lowest pair energy E (Bate 2009); loses moons of binary members
};
const char* pair_order_name(PairOrder o);  // "shortest-period", "most-bound"

// Optional veto from earlier snapshots (analysis/persistence.hpp): called with the input
// indices of the largest body on each side of a pair that passed every other test, and
// whether the pair is bouncing; returns why the pair is not bound throughout, or nullopt.
using PairHistoryCheck =
    std::function<std::optional<std::string>(std::uint32_t primary_body, std::uint32_t secondary_body,
                                             bool bouncing)>;

struct HierarchyParams {
  double G = units::G_SI;                  // m^3 kg^-1 s^-2
  double a_sun_m = units::AU_m;            // heliocentric distance for the Hill radius
  double M_sun_kg = units::M_sun_kg;
  PairOrder pair_order = PairOrder::shortest_period;
  bool apply_hill_cut = true;              // the analysis sets it from the scene's tides (ANALYSIS.md H3)
  double hill_factor = 1.0;                // eligible when a < hill_factor R_Hill, default 1
  std::optional<int> max_multiplicity;     // a merge giving more members is skipped; default none
  bool check_stability = true;             // Mardling-Aarseth test when a system gains a member
  double ma_coefficient = 2.8;             // Mardling & Aarseth (2001) C in R_p/a_in > C [...]^(2/5)
  double ma_inclination_factor = 0.3;      // Mardling & Aarseth (2001) (1 - 0.3 i/pi)
  Vec3 reference_axis = Vec3::UnitZ();     // inclinations are measured against it
  PairHistoryCheck history_check;          // empty: one snapshot only
};
// Throws cairn::Error naming the field (G, a_sun_m, M_sun_kg, hill_factor > 0, cap >= 2).
void validate(const HierarchyParams& params);

// Mardling & Aarseth (2001) stability of an outer orbit about an inner binary:
// a_out (1 - e_out) / a_in > C [(1 + q_out)(1 + e_out)/sqrt(1 - e_out)]^(2/5) (1 - k i/pi),
// q_out = m_out / m_in. False for e_out >= 1 or a non-positive a.
bool mardling_aarseth_stable(double a_in_m, double a_out_m, double e_out, double q_out,
                             double mutual_inclination_rad, double coefficient = 2.8,
                             double inclination_factor = 0.3);

struct HierarchyNode {
  int primary = -1, secondary = -1;  // children (node indices); -1 for a leaf
  int parent = -1;
  std::uint32_t key = 0;             // smallest body id below (unique among live nodes)
  int multiplicity = 1;              // members below: bodies, a bouncing group counting once
  int n_bodies = 1;                  // bodies below
  bool bouncing = false;             // a bouncing pair (or group): one member, not a binary
  double radius_m = 0.0;             // bouncing test radius: the body's, or a bouncing group's extent
  double mass_kg = 0.0;
  Vec3 position_m = Vec3::Zero();    // centre of mass
  Vec3 velocity_m_s = Vec3::Zero();
  std::vector<std::uint32_t> bodies; // body indices (into the input span) below, by increasing id
  // For an internal node: the secondary's orbit about the primary, the pair energy
  // E = mu (v^2/2 - G M / r) (J) and the pair's Hill radius.
  OrbitalElements orbit;
  double energy_J = 0.0;
  double r_hill_m = 0.0;
  bool is_leaf() const { return primary < 0; }
};

// `bouncing` is no longer a rejection (a bouncing pair merges into one member) and is
// kept for the enum's stability; `transient` = not bound in every earlier snapshot checked.
enum class PairVerdict { merged, coincident, outside_hill, bouncing, over_cap, unstable, transient };
const char* pair_verdict_name(PairVerdict v);
// The criterion behind a verdict: "two-body", "hill", "contact", "max-multiplicity",
// "mardling-aarseth-2001", "persistence".
const char* pair_criterion_name(PairVerdict v);

// A bound pair (E < 0) that was the first candidate once and was not merged. Its nodes
// stay free: each may still pair with other nodes (and the same bodies may meet again
// inside larger nodes).
struct RejectedPair {
  int primary = -1, secondary = -1;  // node indices
  PairVerdict verdict = PairVerdict::merged;
  double energy_J = 0.0;
  double r_hill_m = 0.0;
  OrbitalElements orbit;
  double measured = 0.0;             // the tested quantity (a/R_Hill, R_p/a_in, members), NaN if none
  double limit = 0.0;                // its limit, NaN if none
  std::string detail;                // one line: what was tested and how it failed
};

struct Hierarchy {
  std::vector<HierarchyNode> nodes;   // bodies first (node k = body k), then merges in order
  std::vector<int> roots;             // live nodes at the end, by decreasing mass then key
  std::vector<RejectedPair> rejected; // in the order they were met
};

// O(n^2) pair energies once plus O(n) per merge; only bound pairs enter the queue.
// A bound leaf-leaf pair (or pair of bouncing groups) with periapsis below the sum of
// the radii merges into one bouncing member (multiplicity 1, `bouncing` set).
// Throws cairn::Error for duplicate ids or non-finite input.
Hierarchy build_hierarchy(std::span<const Body> bodies, const HierarchyParams& params);

}  // namespace cairn
