// Interaction-list kernels: portable scalar forms and AVX-512 forms.
// The AVX-512 functions carry a function-level target attribute and are only
// called after a runtime CPU check, so the library builds for x86-64-v2.
#include "integrator/gravity_lists.hpp"

#include <algorithm>
#include <cmath>

#include "integrator/gravity_kernel.hpp"

#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
#define CAIRN_GRAVITY_HAVE_AVX512_PATH 1
#include <immintrin.h>
#endif

namespace cairn::gravity_lists {

void ParticleList::grow() {
  const std::size_t cap = std::max<std::size_t>(256, 2 * x_m.size());
  for (std::vector<double>* v : {&x_m, &y_m, &z_m, &mass_kg, &radius_m}) v->resize(cap);
  index.resize(cap);
}

std::size_t ParticleList::bytes() const {
  return 5 * x_m.capacity() * sizeof(double) + index.capacity() * sizeof(std::int64_t);
}

void CellList::grow() {
  const std::size_t cap = std::max<std::size_t>(256, 2 * x_m.size());
  for (std::vector<double>* v : {&x_m, &y_m, &z_m, &mass_kg, &qxx, &qxy, &qxz, &qyy, &qyz, &qzz})
    v->resize(cap);
}

std::size_t CellList::bytes() const { return 10 * x_m.capacity() * sizeof(double); }

// ---------------------------------------------------------------- scalar forms

namespace {

struct Separation {
  double dx, dy, dz, r2;  // s = x_source - x_target (m) and |s|^2 (m^2)
};

Separation separation(const SourceColumns& list, std::size_t j, const Target& target) {
  const double dx = list.x_m[j] - target.x_m;
  const double dy = list.y_m[j] - target.y_m;
  const double dz = list.z_m[j] - target.z_m;
  return {dx, dy, dz, dx * dx + dy * dy + dz * dz};
}

}  // namespace

Sums sum_particles_scalar(const ParticleList& list, const Target& target, bool want_potential) {
  Sums s;
  const std::size_t n = list.size();
  for (std::size_t j = 0; j < n; ++j) {
    const auto [dx, dy, dz, r2] = separation(list, j, target);
    const double h = target.radius_m + list.radius_m[j];
    double g, phi;
    if (r2 <= h * h) {
      // Overlapping (or the target itself): exact spline kernel, gravity_kernel.hpp.
      if (list.index[j] == target.index) continue;
      const gravity_kernel::PairTerms t = gravity_kernel::pair_terms(r2, h);
      g = list.mass_kg[j] * t.g_per_m3;
      phi = list.mass_kg[j] * t.phi_per_m;
    } else {
      // Newton: a = G m s / r^3, Phi = -G m / r.
      const double inv_r = 1.0 / std::sqrt(r2);
      phi = list.mass_kg[j] * inv_r;
      g = phi * inv_r * inv_r;
    }
    s.ax += g * dx;
    s.ay += g * dy;
    s.az += g * dz;
    if (want_potential) s.phi += phi;
  }
  return s;
}

void Reactions::zero(std::size_t n) {
  for (std::vector<double>* v : {&ax, &ay, &az, &phi}) v->assign(n, 0.0);
}

Sums sum_particles_mutual_scalar(const ParticleList& list, std::size_t begin, const Target& target,
                                 double target_mass_kg, Reactions& re, bool want_potential) {
  Sums s;
  const std::size_t n = list.size();
  for (std::size_t j = begin; j < n; ++j) {
    const auto [dx, dy, dz, r2] = separation(list, j, target);
    const double h = target.radius_m + list.radius_m[j];
    double g, phi;  // without either mass
    if (r2 <= h * h) {
      const gravity_kernel::PairTerms t = gravity_kernel::pair_terms(r2, h);
      g = t.g_per_m3;
      phi = t.phi_per_m;
    } else {
      phi = 1.0 / std::sqrt(r2);
      g = phi * phi * phi;
    }
    const double g_target = list.mass_kg[j] * g, g_entry = target_mass_kg * g;
    s.ax += g_target * dx;
    s.ay += g_target * dy;
    s.az += g_target * dz;
    re.ax[j] -= g_entry * dx;
    re.ay[j] -= g_entry * dy;
    re.az[j] -= g_entry * dz;
    if (want_potential) {
      s.phi += list.mass_kg[j] * phi;
      re.phi[j] += target_mass_kg * phi;
    }
  }
  return s;
}

Sums sum_cells_scalar(const CellList& list, const Target& target, bool want_potential) {
  Sums s;
  const std::size_t n = list.size();
  for (std::size_t j = 0; j < n; ++j) {
    // s = com - x_target. Quadrupole expansion (GRAVITY.md section 2):
    // a = G [M s/r^3 - Q s/r^5 + (5/2)(s.Q.s) s/r^7],  Phi = -G [M/r + (s.Q.s)/(2 r^5)].
    const auto [dx, dy, dz, r2] = separation(list, j, target);
    const double inv_r = 1.0 / std::sqrt(r2);
    const double inv_r2 = inv_r * inv_r;
    const double inv_r3 = inv_r * inv_r2;
    const double inv_r5 = inv_r3 * inv_r2;
    const double qx = list.qxx[j] * dx + list.qxy[j] * dy + list.qxz[j] * dz;
    const double qy = list.qxy[j] * dx + list.qyy[j] * dy + list.qyz[j] * dz;
    const double qz = list.qxz[j] * dx + list.qyz[j] * dy + list.qzz[j] * dz;
    const double sqs = dx * qx + dy * qy + dz * qz;
    const double radial = list.mass_kg[j] * inv_r3 + 2.5 * sqs * inv_r5 * inv_r2;
    s.ax += radial * dx - inv_r5 * qx;
    s.ay += radial * dy - inv_r5 * qy;
    s.az += radial * dz - inv_r5 * qz;
    if (want_potential) s.phi += list.mass_kg[j] * inv_r + 0.5 * sqs * inv_r5;
  }
  return s;
}

// ---------------------------------------------------------------- AVX-512 forms

#ifdef CAIRN_GRAVITY_HAVE_AVX512_PATH

// GCC 12's own intrinsics (_mm512_undefined_pd inside rsqrt14 and the reductions)
// trip -Wuninitialized false positives; silence them for this section only.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wuninitialized"
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"

bool cpu_has_avx512() {
  return __builtin_cpu_supports("avx512f") && __builtin_cpu_supports("fma");
}

namespace {

// Explicit FMA instructions are ordinary, deterministic code (not compiler contraction).
// 1/sqrt(x): hardware estimate (relative error < 2^-14) refined by two Newton
// steps y <- y (3/2 - x y^2 / 2), each squaring the error (PERFORMANCE.md).
__attribute__((target("avx512f,fma"))) inline __m512d rsqrt_newton2(__m512d x) {
  const __m512d half = _mm512_set1_pd(0.5);
  const __m512d three_halves = _mm512_set1_pd(1.5);
  const __m512d half_x = _mm512_mul_pd(half, x);
  __m512d y = _mm512_rsqrt14_pd(x);
  y = _mm512_mul_pd(y, _mm512_fnmadd_pd(half_x, _mm512_mul_pd(y, y), three_halves));
  y = _mm512_mul_pd(y, _mm512_fnmadd_pd(half_x, _mm512_mul_pd(y, y), three_halves));
  return y;
}

// The sums over the eight lanes of each accumulator.
template <bool kPotential>
__attribute__((target("avx512f,fma"))) inline Sums lane_sums(__m512d ax, __m512d ay, __m512d az, __m512d phi) {
  Sums s;
  s.ax = _mm512_reduce_add_pd(ax);
  s.ay = _mm512_reduce_add_pd(ay);
  s.az = _mm512_reduce_add_pd(az);
  if constexpr (kPotential) s.phi = _mm512_reduce_add_pd(phi);
  return s;
}

__attribute__((target("avx512f,fma"))) inline __mmask8 tail_mask(std::size_t remaining) {
  return remaining >= 8 ? static_cast<__mmask8>(0xFF)
                        : static_cast<__mmask8>((1u << remaining) - 1u);
}

// Eight list entries [j, j + 8) (the active lanes) against a target: the separation, the
// entries' masses, and the pair terms without either mass (Newton 1/r^3 and 1/r; the exact
// scalar spline, gravity_kernel.hpp, where the spheres overlap). With kSkipSelf an entry
// whose index is the target's gets zero terms.
struct PairChunk {
  __m512d dx, dy, dz, m, g, phi;
};
template <bool kSkipSelf>
__attribute__((target("avx512f,fma"))) inline PairChunk pair_chunk(const ParticleList& list, std::size_t j,
                                                                   __mmask8 active, __m512d xi, __m512d yi,
                                                                   __m512d zi, __m512d ri, std::int64_t self) {
  PairChunk c;
  c.dx = _mm512_sub_pd(_mm512_maskz_loadu_pd(active, &list.x_m[j]), xi);
  c.dy = _mm512_sub_pd(_mm512_maskz_loadu_pd(active, &list.y_m[j]), yi);
  c.dz = _mm512_sub_pd(_mm512_maskz_loadu_pd(active, &list.z_m[j]), zi);
  c.m = _mm512_maskz_loadu_pd(active, &list.mass_kg[j]);
  const __m512d h = _mm512_add_pd(ri, _mm512_maskz_loadu_pd(active, &list.radius_m[j]));
  const __m512d r2 = _mm512_fmadd_pd(c.dz, c.dz, _mm512_fmadd_pd(c.dy, c.dy, _mm512_mul_pd(c.dx, c.dx)));
  const __mmask8 special = _mm512_mask_cmp_pd_mask(active, r2, _mm512_mul_pd(h, h), _CMP_LE_OQ);
  c.phi = rsqrt_newton2(r2);
  c.g = _mm512_mul_pd(c.phi, _mm512_mul_pd(c.phi, c.phi));
  if (special) {  // overlapping pairs (and the target itself)
    alignas(64) double r2_lane[8], h_lane[8], g_lane[8], phi_lane[8];
    _mm512_store_pd(r2_lane, r2);
    _mm512_store_pd(h_lane, h);
    _mm512_store_pd(g_lane, c.g);
    _mm512_store_pd(phi_lane, c.phi);
    for (unsigned lane = 0; lane < 8; ++lane) {
      if (!((special >> lane) & 1u)) continue;
      if (kSkipSelf && list.index[j + lane] == self) {
        g_lane[lane] = 0.0;
        phi_lane[lane] = 0.0;
      } else {
        const gravity_kernel::PairTerms t = gravity_kernel::pair_terms(r2_lane[lane], h_lane[lane]);
        g_lane[lane] = t.g_per_m3;
        phi_lane[lane] = t.phi_per_m;
      }
    }
    c.g = _mm512_load_pd(g_lane);
    c.phi = _mm512_load_pd(phi_lane);
  }
  return c;
}

template <bool kPotential>
__attribute__((target("avx512f,fma"))) Sums particles_avx512(const ParticleList& list,
                                                         const Target& target) {
  const std::size_t n = list.size();
  const __m512d xi = _mm512_set1_pd(target.x_m);
  const __m512d yi = _mm512_set1_pd(target.y_m);
  const __m512d zi = _mm512_set1_pd(target.z_m);
  const __m512d ri = _mm512_set1_pd(target.radius_m);
  __m512d ax = _mm512_setzero_pd(), ay = _mm512_setzero_pd(), az = _mm512_setzero_pd();
  __m512d phi_sum = _mm512_setzero_pd();
  for (std::size_t j = 0; j < n; j += 8) {
    const __mmask8 active = tail_mask(n - j);
    const PairChunk c = pair_chunk<true>(list, j, active, xi, yi, zi, ri, target.index);
    const __m512d g = _mm512_mul_pd(c.m, c.g);  // a += G m g s, Phi -= G m phi
    ax = _mm512_mask3_fmadd_pd(g, c.dx, ax, active);
    ay = _mm512_mask3_fmadd_pd(g, c.dy, ay, active);
    az = _mm512_mask3_fmadd_pd(g, c.dz, az, active);
    if constexpr (kPotential) phi_sum = _mm512_mask3_fmadd_pd(c.m, c.phi, phi_sum, active);
  }
  return lane_sums<kPotential>(ax, ay, az, phi_sum);
}

// Loads 8 list entries; a masked (tail) load zeroes the lanes beyond the list end.
template <bool kMasked>
__attribute__((target("avx512f,fma"))) inline __m512d load8(__mmask8 active, const double* p) {
  if constexpr (kMasked) return _mm512_maskz_loadu_pd(active, p);
  else return _mm512_loadu_pd(p);
}

// One chunk of 8 cells. kMasked only for the last, partial chunk.
template <bool kPotential, bool kMasked>
__attribute__((target("avx512f,fma"))) inline void cells_chunk(
    const CellList& list, std::size_t j, __mmask8 active, __m512d xi, __m512d yi, __m512d zi,
    __m512d& ax, __m512d& ay, __m512d& az, __m512d& phi_sum) {
  const __m512d dx = _mm512_sub_pd(load8<kMasked>(active, &list.x_m[j]), xi);
  const __m512d dy = _mm512_sub_pd(load8<kMasked>(active, &list.y_m[j]), yi);
  const __m512d dz = _mm512_sub_pd(load8<kMasked>(active, &list.z_m[j]), zi);
  const __m512d m = load8<kMasked>(active, &list.mass_kg[j]);
  const __m512d qxx = load8<kMasked>(active, &list.qxx[j]);
  const __m512d qxy = load8<kMasked>(active, &list.qxy[j]);
  const __m512d qxz = load8<kMasked>(active, &list.qxz[j]);
  const __m512d qyy = load8<kMasked>(active, &list.qyy[j]);
  const __m512d qyz = load8<kMasked>(active, &list.qyz[j]);
  const __m512d qzz = load8<kMasked>(active, &list.qzz[j]);
  const __m512d r2 = _mm512_fmadd_pd(dz, dz, _mm512_fmadd_pd(dy, dy, _mm512_mul_pd(dx, dx)));
  // Same expansion as sum_cells_scalar (GRAVITY.md section 2).
  const __m512d inv_r = rsqrt_newton2(r2);
  const __m512d inv_r2 = _mm512_mul_pd(inv_r, inv_r);
  const __m512d inv_r3 = _mm512_mul_pd(inv_r, inv_r2);
  const __m512d inv_r5 = _mm512_mul_pd(inv_r3, inv_r2);
  const __m512d qx = _mm512_fmadd_pd(qxz, dz, _mm512_fmadd_pd(qxy, dy, _mm512_mul_pd(qxx, dx)));
  const __m512d qy = _mm512_fmadd_pd(qyz, dz, _mm512_fmadd_pd(qyy, dy, _mm512_mul_pd(qxy, dx)));
  const __m512d qz = _mm512_fmadd_pd(qzz, dz, _mm512_fmadd_pd(qyz, dy, _mm512_mul_pd(qxz, dx)));
  const __m512d sqs = _mm512_fmadd_pd(dz, qz, _mm512_fmadd_pd(dy, qy, _mm512_mul_pd(dx, qx)));
  const __m512d radial = _mm512_fmadd_pd(
      m, inv_r3,
      _mm512_mul_pd(_mm512_mul_pd(_mm512_set1_pd(2.5), sqs), _mm512_mul_pd(inv_r5, inv_r2)));
  // a += radial s - Q s / r^5; in the tail, lanes beyond the list end are left unchanged.
  const __m512d new_ax = _mm512_fnmadd_pd(inv_r5, qx, _mm512_fmadd_pd(radial, dx, ax));
  const __m512d new_ay = _mm512_fnmadd_pd(inv_r5, qy, _mm512_fmadd_pd(radial, dy, ay));
  const __m512d new_az = _mm512_fnmadd_pd(inv_r5, qz, _mm512_fmadd_pd(radial, dz, az));
  if constexpr (kMasked) {
    ax = _mm512_mask_mov_pd(ax, active, new_ax);
    ay = _mm512_mask_mov_pd(ay, active, new_ay);
    az = _mm512_mask_mov_pd(az, active, new_az);
  } else {
    ax = new_ax;
    ay = new_ay;
    az = new_az;
  }
  if constexpr (kPotential) {
    const __m512d phi = _mm512_fmadd_pd(
        m, inv_r, _mm512_mul_pd(_mm512_mul_pd(_mm512_set1_pd(0.5), sqs), inv_r5));
    if constexpr (kMasked) phi_sum = _mm512_mask_add_pd(phi_sum, active, phi_sum, phi);
    else phi_sum = _mm512_add_pd(phi_sum, phi);
  }
}

template <bool kPotential>
__attribute__((target("avx512f,fma"))) Sums cells_avx512(const CellList& list, const Target& target) {
  const std::size_t n = list.size();
  const __m512d xi = _mm512_set1_pd(target.x_m);
  const __m512d yi = _mm512_set1_pd(target.y_m);
  const __m512d zi = _mm512_set1_pd(target.z_m);
  __m512d ax = _mm512_setzero_pd(), ay = _mm512_setzero_pd(), az = _mm512_setzero_pd();
  __m512d phi_sum = _mm512_setzero_pd();
  std::size_t j = 0;
  for (; j + 8 <= n; j += 8)
    cells_chunk<kPotential, false>(list, j, 0xFF, xi, yi, zi, ax, ay, az, phi_sum);
  if (j < n)
    cells_chunk<kPotential, true>(list, j, tail_mask(n - j), xi, yi, zi, ax, ay, az, phi_sum);
  return lane_sums<kPotential>(ax, ay, az, phi_sum);
}

// The mutual form: the pair terms of pair_chunk applied to the target (times the entry's
// mass) and to the entry (times the target's, opposite sign), the entry's in its reaction
// columns (read, added, written back).
template <bool kPotential>
__attribute__((target("avx512f,fma"))) Sums particles_mutual_avx512(const ParticleList& list, std::size_t begin,
                                                                const Target& target, double target_mass_kg,
                                                                Reactions& re) {
  const std::size_t n = list.size();
  const __m512d xi = _mm512_set1_pd(target.x_m);
  const __m512d yi = _mm512_set1_pd(target.y_m);
  const __m512d zi = _mm512_set1_pd(target.z_m);
  const __m512d ri = _mm512_set1_pd(target.radius_m);
  const __m512d mi = _mm512_set1_pd(target_mass_kg);
  __m512d ax = _mm512_setzero_pd(), ay = _mm512_setzero_pd(), az = _mm512_setzero_pd();
  __m512d phi_sum = _mm512_setzero_pd();
  for (std::size_t j = begin; j < n; j += 8) {
    const __mmask8 active = tail_mask(n - j);
    const PairChunk c = pair_chunk<false>(list, j, active, xi, yi, zi, ri, 0);
    const __m512d g_target = _mm512_mul_pd(c.m, c.g), g_entry = _mm512_mul_pd(mi, c.g);
    ax = _mm512_mask3_fmadd_pd(g_target, c.dx, ax, active);
    ay = _mm512_mask3_fmadd_pd(g_target, c.dy, ay, active);
    az = _mm512_mask3_fmadd_pd(g_target, c.dz, az, active);
    _mm512_mask_storeu_pd(&re.ax[j], active, _mm512_fnmadd_pd(g_entry, c.dx, _mm512_maskz_loadu_pd(active, &re.ax[j])));
    _mm512_mask_storeu_pd(&re.ay[j], active, _mm512_fnmadd_pd(g_entry, c.dy, _mm512_maskz_loadu_pd(active, &re.ay[j])));
    _mm512_mask_storeu_pd(&re.az[j], active, _mm512_fnmadd_pd(g_entry, c.dz, _mm512_maskz_loadu_pd(active, &re.az[j])));
    if constexpr (kPotential) {
      phi_sum = _mm512_mask3_fmadd_pd(c.m, c.phi, phi_sum, active);
      _mm512_mask_storeu_pd(&re.phi[j], active, _mm512_fmadd_pd(mi, c.phi, _mm512_maskz_loadu_pd(active, &re.phi[j])));
    }
  }
  return lane_sums<kPotential>(ax, ay, az, phi_sum);
}

}  // namespace

Sums sum_particles_mutual_avx512(const ParticleList& list, std::size_t begin, const Target& target,
                                 double target_mass_kg, Reactions& reactions, bool want_potential) {
  return want_potential ? particles_mutual_avx512<true>(list, begin, target, target_mass_kg, reactions)
                        : particles_mutual_avx512<false>(list, begin, target, target_mass_kg, reactions);
}

Sums sum_particles_avx512(const ParticleList& list, const Target& target, bool want_potential) {
  return want_potential ? particles_avx512<true>(list, target)
                        : particles_avx512<false>(list, target);
}

Sums sum_cells_avx512(const CellList& list, const Target& target, bool want_potential) {
  return want_potential ? cells_avx512<true>(list, target) : cells_avx512<false>(list, target);
}

#pragma GCC diagnostic pop

#else  // no AVX-512 path on this compiler/architecture: the scalar forms stand in.

bool cpu_has_avx512() { return false; }

Sums sum_particles_avx512(const ParticleList& list, const Target& target, bool want_potential) {
  return sum_particles_scalar(list, target, want_potential);
}

Sums sum_cells_avx512(const CellList& list, const Target& target, bool want_potential) {
  return sum_cells_scalar(list, target, want_potential);
}

Sums sum_particles_mutual_avx512(const ParticleList& list, std::size_t begin, const Target& target,
                                 double target_mass_kg, Reactions& reactions, bool want_potential) {
  return sum_particles_mutual_scalar(list, begin, target, target_mass_kg, reactions, want_potential);
}

#endif

}  // namespace cairn::gravity_lists
