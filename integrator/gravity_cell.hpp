#pragma once
// The multipoles of one cell of the two gravity trees (gravity_tree.cpp's Node and
// gravity_fmm.cpp's Cell; internal to integrator/, public for the trees): mass, centre of
// mass, box of the particle centres, largest radius, traceless quadrupole about the centre
// of mass and a bound b_max on |x - com|, from the cell's own particles (a leaf) or from its
// finished children (GRAVITY.md section 2).
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <span>
#include <utility>
#include <vector>

#include "core/particles.hpp"

namespace cairn::gravity_cell {

inline constexpr int kMortonBits = 21;  // bits per axis of the Morton key (63 in all)

// The trees' buffers of the sorted particles (kept at their capacity between builds).
struct MortonBuffers {
  std::vector<std::pair<std::uint64_t, std::uint32_t>>& keyed;  // (Morton key, original index), sorted
  std::vector<std::uint32_t>& original;                          // sorted -> original index
  std::vector<double>& x;                                        // sorted positions in the tree frame, m
  std::vector<double>& y;
  std::vector<double>& z;
  std::vector<double>& m;  // sorted masses, kg
  std::vector<double>& r;  // sorted radii, m
};

// The (Morton key, index) pairs of the particles along the Morton curve (kMortonBits per
// axis) of the root cube, the box of the centres with its largest side slightly widened,
// sorted; returns the cube's centre. Throws Error naming the first particle with a
// non-finite position. The order does not depend on the thread count.
Vec3 sort_keys_morton(std::span<const Vec3> position_m,
                      std::vector<std::pair<std::uint64_t, std::uint32_t>>& keyed);

// Sorts the particles along the Morton curve (kMortonBits per axis) of the root cube, the box
// of the centres with its largest side slightly widened, and writes them in that order,
// positions relative to the cube's centre (the tree frame). Throws Error naming the first
// particle with a non-finite position. The order does not depend on the thread count.
void sort_morton(std::span<const Vec3> position_m, std::span<const double> mass_kg,
                 std::span<const double> radius_m, const MortonBuffers& out);

// The particles in the trees' sorted order: positions in the tree frame (m), mass (kg), radius (m).
struct Sources {
  const std::vector<double>& x;
  const std::vector<double>& y;
  const std::vector<double>& z;
  const std::vector<double>& m;
  const std::vector<double>& r;
};

// Fills c from particles [c.begin, c.end) when it has no children, else from its children
// cells[c.first_child ...], which must be finished. clamp_com pulls the centre of mass into
// the box where rounding put it a hair outside (the tree walk's opening test relies on it);
// the FMM keeps it unclamped, since its dipole about the centre must vanish for exact momentum.
template <class Cell>
void finish(Cell& c, const std::vector<Cell>& cells, const Sources& p, bool clamp_com) {
  for (int a = 0; a < 3; ++a) {
    c.lo[a] = INFINITY;
    c.hi[a] = -INFINITY;
  }
  c.mass = 0.0;
  c.r_max = 0.0;
  double mx = 0.0, my = 0.0, mz = 0.0;
  if (c.n_children == 0) {
    for (std::uint32_t k = c.begin; k < c.end; ++k) {
      c.mass += p.m[k];
      mx += p.m[k] * p.x[k];
      my += p.m[k] * p.y[k];
      mz += p.m[k] * p.z[k];
      const double x[3] = {p.x[k], p.y[k], p.z[k]};
      for (int a = 0; a < 3; ++a) {
        c.lo[a] = std::min(c.lo[a], x[a]);
        c.hi[a] = std::max(c.hi[a], x[a]);
      }
      c.r_max = std::max(c.r_max, p.r[k]);
    }
  } else {
    for (std::uint32_t q = c.first_child; q < c.first_child + c.n_children; ++q) {
      const Cell& ch = cells[q];
      c.mass += ch.mass;
      mx += ch.mass * ch.com[0];
      my += ch.mass * ch.com[1];
      mz += ch.mass * ch.com[2];
      for (int a = 0; a < 3; ++a) {
        c.lo[a] = std::min(c.lo[a], ch.lo[a]);
        c.hi[a] = std::max(c.hi[a], ch.hi[a]);
      }
      c.r_max = std::max(c.r_max, ch.r_max);
    }
  }
  // The expansion centre is the centre of mass (no dipole term); massless cells use the box centre.
  if (c.mass > 0.0) {
    c.com[0] = mx / c.mass;
    c.com[1] = my / c.mass;
    c.com[2] = mz / c.mass;
  } else {
    for (int a = 0; a < 3; ++a) c.com[a] = 0.5 * (c.lo[a] + c.hi[a]);
  }
  if (clamp_com)
    for (int a = 0; a < 3; ++a) c.com[a] = std::clamp(c.com[a], c.lo[a], c.hi[a]);

  // Traceless quadrupole about com: Q_ab = sum m (3 y_a y_b - y^2 delta_ab) over particles,
  // or, by the parallel-axis theorem, sum over children of Q_child + M_child (3 s_a s_b -
  // s^2 delta_ab), s = com_child - com (GRAVITY.md section 2).
  for (double& q : c.quad) q = 0.0;
  auto add_point = [&c](double mass, double sx, double sy, double sz) {
    const double s2 = sx * sx + sy * sy + sz * sz;
    c.quad[0] += mass * (3.0 * sx * sx - s2);
    c.quad[1] += mass * (3.0 * sx * sy);
    c.quad[2] += mass * (3.0 * sx * sz);
    c.quad[3] += mass * (3.0 * sy * sy - s2);
    c.quad[4] += mass * (3.0 * sy * sz);
    c.quad[5] += mass * (3.0 * sz * sz - s2);
  };
  double b_max = 0.0;
  if (c.n_children == 0) {
    for (std::uint32_t k = c.begin; k < c.end; ++k) {
      const double sx = p.x[k] - c.com[0], sy = p.y[k] - c.com[1], sz = p.z[k] - c.com[2];
      add_point(p.m[k], sx, sy, sz);
      b_max = std::max(b_max, std::sqrt(sx * sx + sy * sy + sz * sz));
    }
  } else {
    for (std::uint32_t q = c.first_child; q < c.first_child + c.n_children; ++q) {
      const Cell& ch = cells[q];
      const double sx = ch.com[0] - c.com[0], sy = ch.com[1] - c.com[1], sz = ch.com[2] - c.com[2];
      add_point(ch.mass, sx, sy, sz);
      for (int k = 0; k < 6; ++k) c.quad[k] += ch.quad[k];
      b_max = std::max(b_max, std::sqrt(sx * sx + sy * sy + sz * sz) + ch.b_max);
    }
    double corner2 = 0.0;  // the farthest corner of the box is a second valid bound
    for (int a = 0; a < 3; ++a) {
      const double d = std::max(std::abs(c.com[a] - c.lo[a]), std::abs(c.hi[a] - c.com[a]));
      corner2 += d * d;
    }
    b_max = std::min(b_max, std::sqrt(corner2));
  }
  // Guard the bound against rounding in the sums above (relative 1e-12 of the box size).
  double extent = 0.0;
  for (int a = 0; a < 3; ++a) extent = std::max(extent, c.hi[a] - c.lo[a]);
  c.b_max = b_max * (1.0 + 1e-12) + 1e-12 * extent;
}

}  // namespace cairn::gravity_cell
