#pragma once
// Bound hierarchies among planetesimals: repeatedly merge the most bound eligible
// pair of nodes (point masses at the centres of mass) into a centre-of-mass node.
// Eligibility, tie-breaks and how bouncing pairs are counted: ANALYSIS.md H.
#include <cstdint>
#include <optional>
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

struct HierarchyParams {
  double G = units::G_SI;                  // m^3 kg^-1 s^-2
  double a_sun_m = units::AU_m;            // heliocentric distance for the Hill radius
  double M_sun_kg = units::M_sun_kg;
  double hill_factor = 1.0;                // eligible when a < hill_factor R_Hill, default 1
  std::optional<int> max_multiplicity;     // a merge giving more members is skipped; default none
  bool check_stability = true;             // Mardling-Aarseth test when a system gains a member
  double ma_coefficient = 2.8;             // Mardling & Aarseth (2001) C in R_p/a_in > C [...]^(2/5)
  double ma_inclination_factor = 0.3;      // Mardling & Aarseth (2001) (1 - 0.3 i/pi)
  Vec3 reference_axis = Vec3::UnitZ();     // inclinations are measured against it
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
  int multiplicity = 1;              // number of bodies below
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

enum class PairVerdict { merged, coincident, outside_hill, bouncing, over_cap, unstable };
const char* pair_verdict_name(PairVerdict v);

// A bound pair (E < 0) that was the most bound candidate once and was not merged.
struct RejectedPair {
  int primary = -1, secondary = -1;  // node indices
  PairVerdict verdict = PairVerdict::merged;
  double energy_J = 0.0;
  double r_hill_m = 0.0;
  OrbitalElements orbit;
};

struct Hierarchy {
  std::vector<HierarchyNode> nodes;   // bodies first (node k = body k), then merges in order
  std::vector<int> roots;             // live nodes at the end, by decreasing mass then key
  std::vector<RejectedPair> rejected; // in the order they were met
};

// O(n^2) pair energies once plus O(n) per merge; only bound pairs enter the queue.
// Throws cairn::Error for duplicate ids or non-finite input.
Hierarchy build_hierarchy(std::span<const Body> bodies, const HierarchyParams& params);

}  // namespace cairn
