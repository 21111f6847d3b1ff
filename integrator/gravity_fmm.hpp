#pragma once
// Momentum-conserving gravity in the manner of Dehnen's falcON (2000, ApJ 536, L39;
// 2002, JCP 179, 27): a dual-tree walk whose cell-cell interactions are mutual (one
// set of expansion coefficients gives both cells' fields, equal and opposite by
// construction), Taylor expansions of the far field at cell centres of mass to third
// order, passed down the tree, and exact softened pair sums between near leaves.
// Selected by GravityOptions::fmm; internal to integrator/ (the public face is the
// Gravity class). Derivation, acceptance rule, why momentum is exact: GRAVITY.md 7.
#include <cstddef>
#include <cstdint>
#include <memory>
#include <span>

#include "core/particles.hpp"
#include "integrator/gravity.hpp"

namespace cairn {

class FmmGravity {
 public:
  explicit FmmGravity(const GravityOptions& options);
  ~FmmGravity();
  FmmGravity(FmmGravity&&) noexcept;
  FmmGravity& operator=(FmmGravity&&) noexcept;

  // Same contract as gravity_direct; arrays already checked by the caller. Adds the
  // build and walk times and the interaction counts to `counters`.
  void compute(std::span<const Vec3> position_m, std::span<const double> mass_kg,
               std::span<const double> radius_m, std::span<Vec3> acc_out,
               std::span<double> potential_out, GravityCounters& counters);

  // Bytes held by the tree, the expansions and the work buffers.
  std::size_t memory_bytes() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace cairn
