#pragma once
// Self-gravity of spheres: Barnes-Hut tree with quadrupoles, and the direct sum.
// Derivations, acceptance rule and determinism: integrator/GRAVITY.md.
// Pairs are exactly Newtonian beyond r_i + r_j and softened only while they
// overlap (spline kernel of support r_i + r_j, as PKDGRAV).
#include <cstddef>
#include <cstdint>
#include <memory>
#include <span>

#include "core/particles.hpp"
#include "core/scene.hpp"
#include "core/units.hpp"

namespace cairn {

struct GravityOptions {
  double G = units::G_SI;
  double theta = GravityParams{}.theta;  // opening angle, in scene_range::theta: accept a cell if b_max / d < theta (GRAVITY.md 3);
                             // a cell containing or touching a target is never accepted
  bool direct = false;       // exact O(N^2) sum instead of the tree
  int leaf_size = 16;        // a tree cell with more particles than this is split
  int group_size = 64;       // targets sharing one tree walk (runs of sibling cells, at most this many)
  bool simd = true;          // AVX-512 list kernels where the CPU has them (else portable scalar)
  bool fmm = false;          // dual-tree mutual interactions (falcON-like, momentum exact; GRAVITY.md 7)
  int fmm_leaf_size = 32;    // fmm: a cell with more particles than this is split
  // Multi-rate stepping (Stepper, leapfrog.hpp; GRAVITY.md 8): gravity once every this many
  // steps, in scene_range::every_steps; 1 = every step. Gravity::compute ignores it.
  int every_steps = 1;
  MultirateScheme multirate = GravityParams{}.multirate;  // how an outer step applies gravity (k > 1)
  // k > 1: pairs closer than near_reach (r_i + r_j) take their gravity every step, tapered
  // over the last near_taper of it (gravity_near.hpp); near_reach = 0: none.
  double near_reach = GravityParams{}.near_reach;
  double near_taper = GravityParams{}.near_taper;
};

struct GravityCounters {
  std::uint64_t evaluations = 0;
  std::uint64_t tree_builds = 0;
  double build_s = 0.0;      // wall time spent building trees
  double walk_s = 0.0;       // wall time spent in force evaluation
  std::uint64_t particle_interactions = 0;  // target-particle pairs summed by the tree walk
  std::uint64_t cell_interactions = 0;      // target-cell (quadrupole) terms summed
  std::uint64_t cells_tested = 0;           // opening tests made by the group walks
  std::uint64_t groups = 0;                 // target groups walked
};

// Exact pairwise sum. acc_out has N entries (overwritten). potential_out is
// either empty or N entries: the specific potential (J/kg) at each particle,
// consistent with the softened force. Independent of the thread count.
void gravity_direct(std::span<const Vec3> position_m, std::span<const double> mass_kg,
                    std::span<const double> radius_m, double G, std::span<Vec3> acc_out,
                    std::span<double> potential_out = {});

// The exact sum for a subset of targets (indices into the arrays): acc_out and
// (optionally) potential_out have targets.size() entries. Same kernel and
// summation order as gravity_direct, so the results equal its entries bitwise.
void gravity_direct_targets(std::span<const Vec3> position_m, std::span<const double> mass_kg,
                            std::span<const double> radius_m, double G,
                            std::span<const std::size_t> targets, std::span<Vec3> acc_out,
                            std::span<double> potential_out = {});

// Throws cairn::Error unless theta is in scene_range::theta, G > 0, leaf_size and group_size >= 1.
void validate(const GravityOptions& options);

// Keeps its buffers between calls; the tree is rebuilt on every compute().
class Gravity {
 public:
  explicit Gravity(const GravityOptions& options);
  ~Gravity();
  Gravity(Gravity&&) noexcept;
  Gravity& operator=(Gravity&&) noexcept;

  // Same contract as gravity_direct (tree or direct per the options).
  void compute(std::span<const Vec3> position_m, std::span<const double> mass_kg,
               std::span<const double> radius_m, std::span<Vec3> acc_out,
               std::span<double> potential_out = {});

  const GravityOptions& options() const;
  const GravityCounters& counters() const;
  // Bytes held by the tree and its work buffers after the last compute().
  std::size_t memory_bytes() const;
  // True when compute() uses the AVX-512 list kernels (options().simd and CPU support).
  bool uses_avx512() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace cairn
