#pragma once
// Interaction-list kernels of the tree walk (internal to integrator/, public
// for tests): one target summed over a list of particles (softened pair kernel)
// or of cells (monopole + traceless quadrupole). Each kernel has a portable
// scalar form and an AVX-512 form (hardware 1/sqrt estimate + two Newton steps);
// both sum the list in a fixed order, so results are deterministic, and they
// agree to round-off. G is applied by the caller.
#include <cstddef>
#include <cstdint>
#include <vector>

namespace cairn::gravity_lists {

// The columns both lists hold: source positions (tree frame, m) and masses (kg). The
// arrays are kept at their capacity; entries [0, size()) are valid.
struct SourceColumns {
  std::vector<double> x_m, y_m, z_m, mass_kg;
  void clear() { n = 0; }
  std::size_t size() const { return n; }

 protected:
  // Entry n's position and mass (the caller has grown the columns and fills its own).
  void put(double x, double y, double z, double m) {
    x_m[n] = x;
    y_m[n] = y;
    z_m[n] = z;
    mass_kg[n] = m;
  }
  std::size_t n = 0;
};

// Structure-of-arrays list of source particles.
struct ParticleList : SourceColumns {
  std::vector<double> radius_m;
  std::vector<std::int64_t> index;  // the source's index (compared with the target's own)
  void push(double x, double y, double z, double m, double r, std::int64_t i) {
    if (n == x_m.size()) grow();
    put(x, y, z, m);
    radius_m[n] = r;
    index[n] = i;
    ++n;
  }
  std::size_t bytes() const;

 private:
  void grow();
};

// Structure-of-arrays list of accepted cells: centre of mass, mass and the
// traceless quadrupole Q_ab = sum m (3 y_a y_b - |y|^2 delta_ab), y = x - com.
struct CellList : SourceColumns {
  std::vector<double> qxx, qxy, qxz, qyy, qyz, qzz;  // kg m^2
  void push(double x, double y, double z, double m, const double q[6]) {
    if (n == x_m.size()) grow();
    put(x, y, z, m);
    qxx[n] = q[0];
    qxy[n] = q[1];
    qxz[n] = q[2];
    qyy[n] = q[3];
    qyz[n] = q[4];
    qzz[n] = q[5];
    ++n;
  }
  std::size_t bytes() const;

 private:
  void grow();
};

// Unit-free sums: acceleration = G * (ax, ay, az); potential = -G * phi.
struct Sums {
  double ax = 0.0, ay = 0.0, az = 0.0, phi = 0.0;
};

struct Target {
  double x_m, y_m, z_m, radius_m;
  std::int64_t index;  // entries of the particle list with this index are skipped
};

// Particle sources: Newtonian beyond r_i + r_j, spline kernel inside (gravity_kernel.hpp).
Sums sum_particles_scalar(const ParticleList& list, const Target& target, bool want_potential);

// The list entries' own sums in the mutual form below, one per entry (unit-free, as Sums).
struct Reactions {
  std::vector<double> ax, ay, az, phi;
  void zero(std::size_t n);  // n entries, all zero (capacity kept)
};
// Mutual form (the fmm's near field, GRAVITY.md 7.4): a target of mass target_mass_kg
// against entries [begin, size()) of the list, each pair's kernel evaluated once. Returns
// the target's sums (as sum_particles_scalar, no entry skipped) and adds each entry's
// reaction, the same terms with the target's mass and the opposite separation, to
// `reactions` (sized like the list). phi is summed only when want_potential.
Sums sum_particles_mutual_scalar(const ParticleList& list, std::size_t begin, const Target& target,
                                 double target_mass_kg, Reactions& reactions, bool want_potential);
// Cell sources, quadrupole order: GRAVITY.md section 2.
Sums sum_cells_scalar(const CellList& list, const Target& target, bool want_potential);

// True when this CPU runs the AVX-512F kernels below.
bool cpu_has_avx512();
// Same contracts as the scalar forms; call only when cpu_has_avx512().
Sums sum_particles_avx512(const ParticleList& list, const Target& target, bool want_potential);
Sums sum_cells_avx512(const CellList& list, const Target& target, bool want_potential);
Sums sum_particles_mutual_avx512(const ParticleList& list, std::size_t begin, const Target& target,
                                 double target_mass_kg, Reactions& reactions, bool want_potential);

}  // namespace cairn::gravity_lists
