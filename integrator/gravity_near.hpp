#pragma once
// The near part of sphere gravity, for multi-rate stepping (GRAVITY.md sec. 8.2): the
// gravity between close spheres changes as fast as their contacts vibrate, so a multi-rate
// step that holds it for k steps feeds energy into the contact network. The pair force is
// split by a switch S of x = d / (r_i + r_j),
//   near = S(x) G m_j g(d) (x_j - x_i),   S = 1 for x <= x_in, 0 for x >= x_out,
//   S = t^2 (3 - 2 t), t = (x_out - x) / (x_out - x_in) between (C^1),
// g the softened kernel of gravity_kernel.hpp. Each part is a central pair force that
// depends on d alone, so each is conservative and conserves momentum: the splitting stays
// a splitting of one Hamiltonian. The stepper takes near every step and gravity - near on
// the outer step.
//
// Pairs are found by a Verlet list over the spheres with radii x_out r (contact_search.hpp);
// a particle's sum runs over its partners in index order, each skipped unless x < x_out, so
// the result depends neither on the list's state (restarts are exact) nor on the threads.
#include <cstdint>
#include <span>
#include <vector>

#include "core/particles.hpp"
#include "integrator/contact_search.hpp"

namespace cairn {

class NearGravity {
 public:
  // x_out = reach in units of r_i + r_j; x_in = x_out - taper (> 0; GRAVITY.md sec. 8.2).
  NearGravity(double G, double reach, double taper);

  // acc_i += sign * sum_j near_ij, for every particle of p (positions, masses, radii).
  void add(const Particles& p, double sign, std::span<Vec3> acc);

  // The switch S(x) (for tests and docs).
  double weight(double x) const;
  std::uint64_t pairs_in_list() const { return buffers_.candidates.size(); }

 private:
  void index_partners(std::size_t n);

  double G_, x_in_, x_out_;
  ContactSearchBuffers buffers_;
  std::vector<double> reach_radius_m_;  // x_out r_i: the list's pairs are within x_out (r_i + r_j) + skin
  std::uint64_t indexed_rebuild_ = ~std::uint64_t{0};
  std::vector<std::uint32_t> start_, partner_;  // particle i's partners: partner_[start_[i] .. start_[i+1])
};

}  // namespace cairn
