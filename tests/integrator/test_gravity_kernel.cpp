// Pair kernel (gravity_kernel.hpp) and interaction-list kernels (gravity_lists.hpp):
// closed forms, continuity, force = -dPhi/dr, scalar vs AVX-512, multipole order.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <random>
#include <utility>
#include <vector>

#include "integrator/gravity_kernel.hpp"
#include "integrator/gravity_lists.hpp"

namespace {

using cairn::gravity_kernel::pair_terms;
using cairn::gravity_kernel::spline_terms;
namespace gl = cairn::gravity_lists;

// A few ulps: Newtonian terms are computed as 1/sqrt(r^2) cubed, the reference as 1/r^3.
constexpr double kUlpRel = 1e-15;

TEST(GravityKernel, ExactlyNewtonianAtAndBeyondContact) {
  const double h = 0.7;
  for (double r : {0.7, 0.7 * (1.0 + 1e-12), 0.75, 1.3, 10.0, 1e4}) {
    const auto t = pair_terms(r * r, h);
    EXPECT_NEAR(t.g_per_m3 * r * r * r, 1.0, kUlpRel * 4) << "r = " << r;
    EXPECT_NEAR(t.phi_per_m * r, 1.0, kUlpRel * 4) << "r = " << r;
  }
}

TEST(GravityKernel, SplineMeetsNewtonAtSupportAndKnot) {
  const double h = 2.5;
  // At r = h (u = 2) the outer polynomials sum to exactly 1: g = 1/h^3, phi = 1/h.
  // Cancellation in the polynomial costs about one digit.
  constexpr double kPolyRel = 1e-14;
  const auto at_h = spline_terms(h, h);
  EXPECT_NEAR(at_h.g_per_m3 * h * h * h, 1.0, kPolyRel);
  EXPECT_NEAR(at_h.phi_per_m * h, 1.0, kPolyRel);
  // Just inside and just outside r = h agree to first order in the step.
  const double step = 1e-9 * h;
  const auto inside = pair_terms((h - step) * (h - step), h);
  const auto outside = pair_terms((h + step) * (h + step), h);
  constexpr double kJumpRel = 1e-7;  // 3 * step / h from the slope of 1/r^3, plus round-off
  EXPECT_NEAR(inside.g_per_m3 / outside.g_per_m3, 1.0, kJumpRel);
  EXPECT_NEAR(inside.phi_per_m / outside.phi_per_m, 1.0, kJumpRel);
  // At the inner knot r = h/2 (u = 1) both branches give the same value.
  const auto below = spline_terms(0.5 * h * (1.0 - 1e-12), h);
  const auto above = spline_terms(0.5 * h, h);
  EXPECT_NEAR(below.g_per_m3 / above.g_per_m3, 1.0, 1e-10);
  EXPECT_NEAR(below.phi_per_m / above.phi_per_m, 1.0, 1e-10);
}

TEST(GravityKernel, FiniteAtZeroSeparationWithClosedForm) {
  const double h = 3.0, eps = h / 2;
  const auto t = pair_terms(0.0, h);
  // u = 0: g = 4/(3 eps^3), phi = 7/(5 eps)  (GRAVITY.md section 1).
  EXPECT_DOUBLE_EQ(t.g_per_m3, 4.0 / (3.0 * eps * eps * eps));
  EXPECT_DOUBLE_EQ(t.phi_per_m, 7.0 / (5.0 * eps));
  // Coincident point masses (h = 0) are singular: the kernel returns zeros, not NaN.
  const auto point = pair_terms(0.0, 0.0);
  EXPECT_EQ(point.g_per_m3, 0.0);
  EXPECT_EQ(point.phi_per_m, 0.0);
}

TEST(GravityKernel, ForceIsMinusGradientOfPotential) {
  // a_r = -dPhi/dr with Phi = -G m phi and a_r = -G m g r, so g r = -dphi/dr.
  // Central difference with step d: truncation ~ d^2 phi''' / 6, relative ~1e-10 here.
  const double h = 1.0, d = 1e-5;
  constexpr double kFdRel = 1e-7;
  int checked = 0;
  for (double r = 0.01; r < 1.6; r += 0.0137) {
    const double dphi =
        (pair_terms((r + d) * (r + d), h).phi_per_m - pair_terms((r - d) * (r - d), h).phi_per_m) /
        (2 * d);
    const double g_r = pair_terms(r * r, h).g_per_m3 * r;
    EXPECT_NEAR(g_r, -dphi, kFdRel * std::abs(dphi)) << "r/h = " << r;
    ++checked;
  }
  EXPECT_GT(checked, 100);
}

TEST(GravityKernel, EnclosedMassFractionMonotoneAndMatchesSpec) {
  // g r^3 is the fraction of the smoothed source mass inside r: rises from 0 to 1.
  const double h = 1.0;
  double last = 0.0;
  for (double r = 1e-3; r <= 1.0; r += 1e-3) {
    const double f = pair_terms(r * r, h).g_per_m3 * r * r * r;
    EXPECT_GE(f, last - 1e-15);
    EXPECT_LE(f, 1.0 + 1e-14);
    last = f;
  }
  // specs/ssdem.md A10: force over Newton for equal spheres of radius s at overlap x:
  // 0.982 at x = 0.4 s and 0.960 at x = 0.5 s (three printed digits).
  const double s = 0.5;  // h = 2 s = 1
  constexpr double kPrintedDigits = 5e-4;
  for (auto [x, ratio] : {std::pair{0.4, 0.982}, std::pair{0.5, 0.960}, std::pair{0.2, 0.999}}) {
    const double r = 2 * s - x * s;
    EXPECT_NEAR(pair_terms(r * r, 2 * s).g_per_m3 * r * r * r, ratio, kPrintedDigits) << x;
  }
}

// Random particle list around a target, including the target itself and overlaps.
gl::ParticleList random_list(std::mt19937_64& rng, std::size_t n, std::int64_t self) {
  std::uniform_real_distribution<double> u(-1.0, 1.0), mass(0.5, 2.0), rad(0.01, 0.08);
  gl::ParticleList list;
  for (std::size_t j = 0; j < n; ++j) {
    const std::int64_t index = static_cast<std::int64_t>(j);
    if (index == self) list.push(0.1, 0.2, 0.3, 1.0, 0.05, index);  // the target
    else list.push(u(rng), u(rng), u(rng), mass(rng), rad(rng), index);
  }
  return list;
}

// Round-off of a sum of n terms, relative to the sum of |terms|.
constexpr double kSumRel = 1e-13;

TEST(GravityLists, Avx512AgreesWithScalarOnParticles) {
  if (!gl::cpu_has_avx512()) GTEST_SKIP() << "no AVX-512 on this CPU";
  std::mt19937_64 rng(3);
  for (std::size_t n : {1u, 7u, 8u, 9u, 100u, 1001u}) {
    const std::int64_t self = static_cast<std::int64_t>(n / 2);
    const gl::ParticleList list = random_list(rng, n, self);
    const gl::Target target{0.1, 0.2, 0.3, 0.05, self};
    const gl::Sums a = gl::sum_particles_scalar(list, target, true);
    const gl::Sums b = gl::sum_particles_avx512(list, target, true);
    // Scale: sum over sources of |m g s| and m phi, from the pair kernel directly.
    double scale_a = 0.0, scale_phi = 0.0;
    int n_overlap = 0;
    for (std::size_t j = 0; j < n; ++j) {
      if (list.index[j] == self) continue;
      const double dx = list.x_m[j] - 0.1, dy = list.y_m[j] - 0.2, dz = list.z_m[j] - 0.3;
      const double r2 = dx * dx + dy * dy + dz * dz;
      const double h = 0.05 + list.radius_m[j];
      if (r2 < h * h) ++n_overlap;
      const auto t = pair_terms(r2, h);
      scale_a += list.mass_kg[j] * t.g_per_m3 * std::sqrt(r2);
      scale_phi += list.mass_kg[j] * t.phi_per_m;
    }
    if (n == 1) {
      EXPECT_EQ(b.ax, 0.0);  // only the target itself
      EXPECT_EQ(b.phi, 0.0);
      continue;
    }
    EXPECT_NEAR(a.ax, b.ax, kSumRel * scale_a) << n;
    EXPECT_NEAR(a.ay, b.ay, kSumRel * scale_a) << n;
    EXPECT_NEAR(a.az, b.az, kSumRel * scale_a) << n;
    EXPECT_NEAR(a.phi, b.phi, kSumRel * scale_phi) << n;
    if (n == 1001) {
      EXPECT_GT(n_overlap, 0) << "the list should exercise the spline path";
    }
  }
}

// The mutual form (the fmm's near field): the target's sums equal the one-sided kernel's
// over the same entries, and each entry's reaction equals what the one-sided kernel gives
// that entry from a list holding only the target (equal and opposite pair forces); scalar
// and AVX-512 agree. Entries before `begin` are untouched.
TEST(GravityLists, MutualFormGivesBothSidesOfEveryPair) {
  std::mt19937_64 rng(11);
  const double target_mass = 1.7;
  for (std::size_t n : {1u, 7u, 8u, 9u, 100u, 1001u}) {
    for (std::size_t begin : {std::size_t{0}, std::size_t{3}}) {
      if (begin >= n) continue;
      const gl::ParticleList list = random_list(rng, n, -1);
      const gl::Target target{0.1, 0.2, 0.3, 0.05, -1};
      gl::ParticleList tail;  // entries [begin, n) for the one-sided reference
      for (std::size_t j = begin; j < n; ++j)
        tail.push(list.x_m[j], list.y_m[j], list.z_m[j], list.mass_kg[j], list.radius_m[j], list.index[j]);
      const gl::Sums ref = gl::sum_particles_scalar(tail, target, true);
      gl::ParticleList only_target;
      only_target.push(target.x_m, target.y_m, target.z_m, target_mass, target.radius_m, -1);
      for (const bool simd : {false, true}) {
        if (simd && !gl::cpu_has_avx512()) continue;
        gl::Reactions re;
        re.zero(n);
        const gl::Sums s = simd ? gl::sum_particles_mutual_avx512(list, begin, target, target_mass, re, true)
                                : gl::sum_particles_mutual_scalar(list, begin, target, target_mass, re, true);
        const double scale = std::abs(ref.ax) + std::abs(ref.ay) + std::abs(ref.az) + 1e-300;
        EXPECT_NEAR(s.ax, ref.ax, 1e-12 * scale) << n << " simd " << simd;
        EXPECT_NEAR(s.ay, ref.ay, 1e-12 * scale) << n << " simd " << simd;
        EXPECT_NEAR(s.az, ref.az, 1e-12 * scale) << n << " simd " << simd;
        EXPECT_NEAR(s.phi, ref.phi, 1e-12 * std::abs(ref.phi)) << n << " simd " << simd;
        double momentum[3] = {target_mass * s.ax, target_mass * s.ay, target_mass * s.az}, size = 0.0;
        for (std::size_t j = 0; j < n; ++j) {
          if (j < begin) {
            EXPECT_EQ(re.ax[j], 0.0);
            EXPECT_EQ(re.phi[j], 0.0);
            continue;
          }
          const gl::Target entry{list.x_m[j], list.y_m[j], list.z_m[j], list.radius_m[j], -2};
          const gl::Sums e = gl::sum_particles_scalar(only_target, entry, true);
          const double mag = std::abs(e.ax) + std::abs(e.ay) + std::abs(e.az);
          EXPECT_NEAR(re.ax[j], e.ax, 1e-13 * mag) << n << " entry " << j;
          EXPECT_NEAR(re.ay[j], e.ay, 1e-13 * mag) << n << " entry " << j;
          EXPECT_NEAR(re.az[j], e.az, 1e-13 * mag) << n << " entry " << j;
          EXPECT_NEAR(re.phi[j], e.phi, 1e-13 * e.phi) << n << " entry " << j;
          momentum[0] += list.mass_kg[j] * re.ax[j];
          momentum[1] += list.mass_kg[j] * re.ay[j];
          momentum[2] += list.mass_kg[j] * re.az[j];
          size += list.mass_kg[j] * mag;
        }
        for (double p : momentum) EXPECT_NEAR(p, 0.0, 1e-13 * size) << n << " simd " << simd;
      }
    }
  }
}

// Monopole and traceless quadrupole of a point set about its centre of mass.
struct Multipole {
  double com[3] = {0, 0, 0}, mass = 0, q[6] = {0, 0, 0, 0, 0, 0};
};
Multipole multipole_of(const std::vector<std::array<double, 4>>& pts) {
  Multipole mp;
  for (const auto& p : pts) {
    mp.mass += p[3];
    for (int a = 0; a < 3; ++a) mp.com[a] += p[3] * p[a];
  }
  for (int a = 0; a < 3; ++a) mp.com[a] /= mp.mass;
  for (const auto& p : pts) {
    const double y[3] = {p[0] - mp.com[0], p[1] - mp.com[1], p[2] - mp.com[2]};
    const double y2 = y[0] * y[0] + y[1] * y[1] + y[2] * y[2];
    // Q_ab = sum m (3 y_a y_b - y^2 delta_ab), order xx xy xz yy yz zz.
    mp.q[0] += p[3] * (3 * y[0] * y[0] - y2);
    mp.q[1] += p[3] * (3 * y[0] * y[1]);
    mp.q[2] += p[3] * (3 * y[0] * y[2]);
    mp.q[3] += p[3] * (3 * y[1] * y[1] - y2);
    mp.q[4] += p[3] * (3 * y[1] * y[2]);
    mp.q[5] += p[3] * (3 * y[2] * y[2] - y2);
  }
  return mp;
}

TEST(GravityLists, QuadrupoleErrorFallsAsThirdPowerOfDistance) {
  // A lumpy cluster of radius b; the quadrupole expansion's error relative to the
  // exact sum is of octupole order, ~ (b/d)^3: doubling d divides it by ~8
  // (by ~4 if the quadrupole were wrong, leaving a monopole-order error).
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> u(-1.0, 1.0), mass(0.1, 3.0);
  std::vector<std::array<double, 4>> pts;
  while (pts.size() < 60) {
    std::array<double, 4> p{u(rng), 0.5 * u(rng), 0.3 * u(rng), mass(rng)};
    if (p[0] * p[0] + p[1] * p[1] + p[2] * p[2] <= 1.0) pts.push_back(p);
  }
  const Multipole mp = multipole_of(pts);
  gl::CellList cells;
  cells.push(mp.com[0], mp.com[1], mp.com[2], mp.mass, mp.q);
  gl::CellList monopole;
  const double no_q[6] = {0, 0, 0, 0, 0, 0};
  monopole.push(mp.com[0], mp.com[1], mp.com[2], mp.mass, no_q);
  gl::ParticleList exact_list;
  for (std::size_t j = 0; j < pts.size(); ++j)
    exact_list.push(pts[j][0], pts[j][1], pts[j][2], pts[j][3], 0.0, static_cast<std::int64_t>(j));
  // Mean errors over 64 directions, so that no unlucky direction (a small octupole
  // factor) sets the scaling. Returns {force with Q, force monopole only, potential with Q}.
  std::vector<std::array<double, 3>> dirs;
  std::normal_distribution<double> gauss;
  for (int k = 0; k < 64; ++k) {
    const double v[3] = {gauss(rng), gauss(rng), gauss(rng)};
    const double nv = std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
    dirs.push_back({v[0] / nv, v[1] / nv, v[2] / nv});
  }
  auto errors = [&](double d, bool simd) {
    std::array<double, 3> sum{0, 0, 0};
    for (const auto& dir : dirs) {
      const gl::Target t{mp.com[0] + d * dir[0], mp.com[1] + d * dir[1], mp.com[2] + d * dir[2], 0.0, -1};
      const gl::Sums ex = gl::sum_particles_scalar(exact_list, t, true);
      const gl::Sums qu = simd ? gl::sum_cells_avx512(cells, t, true) : gl::sum_cells_scalar(cells, t, true);
      const gl::Sums mo = gl::sum_cells_scalar(monopole, t, true);
      const double a_ex = std::sqrt(ex.ax * ex.ax + ex.ay * ex.ay + ex.az * ex.az);
      sum[0] += std::hypot(qu.ax - ex.ax, qu.ay - ex.ay, qu.az - ex.az) / a_ex;
      sum[1] += std::hypot(mo.ax - ex.ax, mo.ay - ex.ay, mo.az - ex.az) / a_ex;
      sum[2] += std::abs(qu.phi - ex.phi) / ex.phi;
    }
    return sum;
  };
  for (bool simd : {false, true}) {
    if (simd && !gl::cpu_has_avx512()) continue;
    const auto e1 = errors(25.0, simd), e2 = errors(50.0, simd), e4 = errors(100.0, simd);
    std::printf("d = 25, 50, 100: force %.3e %.3e %.3e, monopole %.3e %.3e %.3e, potential %.3e %.3e %.3e\n",
                e1[0] / 64, e2[0] / 64, e4[0] / 64, e1[1] / 64, e2[1] / 64, e4[1] / 64, e1[2] / 64,
                e2[2] / 64, e4[2] / 64);
    // Octupole order: ratio 8 per doubling asymptotically, O(b/d) corrections.
    constexpr double kOctLo = 6.5, kOctHi = 9.5;
    EXPECT_GT(e2[0] / e4[0], kOctLo);
    EXPECT_LT(e2[0] / e4[0], kOctHi);
    EXPECT_GT(e2[2] / e4[2], kOctLo);
    EXPECT_LT(e2[2] / e4[2], kOctHi);
    // Monopole alone: quadrupole order, ratio 4, and far larger than with Q.
    EXPECT_GT(e2[1] / e4[1], 3.3);
    EXPECT_LT(e2[1] / e4[1], 4.7);
    EXPECT_LT(e4[0], 0.1 * e4[1]);
    EXPECT_GT(e1[0], e2[0]);
  }
}

TEST(GravityLists, Avx512AgreesWithScalarOnCells) {
  if (!gl::cpu_has_avx512()) GTEST_SKIP() << "no AVX-512 on this CPU";
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(-10.0, 10.0), mass(0.5, 2.0), q(-0.5, 0.5);
  for (std::size_t n : {1u, 5u, 8u, 17u, 500u}) {
    gl::CellList cells;
    double scale = 0.0, scale_phi = 0.0;
    for (std::size_t j = 0; j < n; ++j) {
      const double qq[6] = {q(rng), q(rng), q(rng), q(rng), q(rng), 0.0};
      const double x = u(rng) + 30.0, y = u(rng), z = u(rng), m = mass(rng);
      cells.push(x, y, z, m, qq);
      const double r2 = x * x + y * y + z * z;
      scale += m / r2;
      scale_phi += m / std::sqrt(r2);
    }
    const gl::Target t{0.0, 0.0, 0.0, 0.0, -1};
    const gl::Sums a = gl::sum_cells_scalar(cells, t, true);
    const gl::Sums b = gl::sum_cells_avx512(cells, t, true);
    EXPECT_NEAR(a.ax, b.ax, kSumRel * scale) << n;
    EXPECT_NEAR(a.ay, b.ay, kSumRel * scale) << n;
    EXPECT_NEAR(a.az, b.az, kSumRel * scale) << n;
    EXPECT_NEAR(a.phi, b.phi, kSumRel * scale_phi) << n;
    const gl::Sums c = gl::sum_cells_avx512(cells, t, false);  // no potential: same force
    EXPECT_EQ(b.ax, c.ax);
    EXPECT_EQ(c.phi, 0.0);
  }
}

}  // namespace
