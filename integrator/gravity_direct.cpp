// Exact O(N^2) sphere gravity: the oracle for the tree (always built).
#include <cmath>
#include <string>

#include "core/error.hpp"
#include "integrator/gravity.hpp"
#include "integrator/gravity_kernel.hpp"

namespace cairn {
namespace {

void check_sizes(std::size_t n_pos, std::size_t n_mass, std::size_t n_radius, std::size_t n_acc,
                 std::size_t n_pot, std::size_t n_targets) {
  if (n_mass != n_pos || n_radius != n_pos)
    throw Error("gravity: position, mass and radius arrays differ in length (" +
                std::to_string(n_pos) + ", " + std::to_string(n_mass) + ", " +
                std::to_string(n_radius) + ")");
  if (n_acc != n_targets)
    throw Error("gravity: acceleration output has " + std::to_string(n_acc) +
                " entries, expected " + std::to_string(n_targets));
  if (n_pot != 0 && n_pot != n_targets)
    throw Error("gravity: potential output has " + std::to_string(n_pot) +
                " entries, expected 0 or " + std::to_string(n_targets));
}

// Sum over every source j != i in index order; one thread owns the whole sum.
void sum_one_target(std::span<const Vec3> position_m, std::span<const double> mass_kg,
                    std::span<const double> radius_m, double G, std::size_t i, Vec3& acc,
                    double* potential) {
  const double xi = position_m[i].x(), yi = position_m[i].y(), zi = position_m[i].z();
  const double ri = radius_m[i];
  double ax = 0.0, ay = 0.0, az = 0.0, phi = 0.0;
  const std::size_t n = position_m.size();
  for (std::size_t j = 0; j < n; ++j) {
    if (j == i) continue;
    const double dx = position_m[j].x() - xi;
    const double dy = position_m[j].y() - yi;
    const double dz = position_m[j].z() - zi;
    const double r2 = dx * dx + dy * dy + dz * dz;
    // Pair kernel: gravity_kernel.hpp (Newtonian beyond r_i + r_j, spline inside).
    const gravity_kernel::PairTerms t = gravity_kernel::pair_terms(r2, ri + radius_m[j]);
    const double mg = mass_kg[j] * t.g_per_m3;
    ax += mg * dx;
    ay += mg * dy;
    az += mg * dz;
    phi += mass_kg[j] * t.phi_per_m;
  }
  acc = Vec3(G * ax, G * ay, G * az);
  if (potential) *potential = -G * phi;
}

}  // namespace

void gravity_direct(std::span<const Vec3> position_m, std::span<const double> mass_kg,
                    std::span<const double> radius_m, double G, std::span<Vec3> acc_out,
                    std::span<double> potential_out) {
  const std::size_t n = position_m.size();
  check_sizes(n, mass_kg.size(), radius_m.size(), acc_out.size(), potential_out.size(), n);
  const bool want_potential = !potential_out.empty();
  const long long n_signed = static_cast<long long>(n);
  // Each target costs O(N): below a few hundred bodies a thread team costs more than it saves.
#pragma omp parallel for schedule(dynamic, 16) if (n_signed > 512)
  for (long long k = 0; k < n_signed; ++k) {
    const std::size_t i = static_cast<std::size_t>(k);
    sum_one_target(position_m, mass_kg, radius_m, G, i, acc_out[i],
                   want_potential ? &potential_out[i] : nullptr);
  }
}

void gravity_direct_targets(std::span<const Vec3> position_m, std::span<const double> mass_kg,
                            std::span<const double> radius_m, double G,
                            std::span<const std::size_t> targets, std::span<Vec3> acc_out,
                            std::span<double> potential_out) {
  const std::size_t n = position_m.size();
  check_sizes(n, mass_kg.size(), radius_m.size(), acc_out.size(), potential_out.size(),
              targets.size());
  for (std::size_t t : targets)
    if (t >= n)
      throw Error("gravity: target index " + std::to_string(t) + " out of range (N = " +
                  std::to_string(n) + ")");
  const bool want_potential = !potential_out.empty();
  const long long n_targets = static_cast<long long>(targets.size());
#pragma omp parallel for schedule(dynamic, 4) if (n_targets * static_cast<long long>(n) > 262144)
  for (long long k = 0; k < n_targets; ++k) {
    const std::size_t slot = static_cast<std::size_t>(k);
    sum_one_target(position_m, mass_kg, radius_m, G, targets[slot], acc_out[slot],
                   want_potential ? &potential_out[slot] : nullptr);
  }
}

void validate(const GravityOptions& options) {
  if (!scene_range::theta.contains(options.theta))
    throw Error("gravity: theta = " + std::to_string(options.theta) + " is out of range (allowed " +
                scene_range::theta.describe("theta") + ")");
  if (!(options.G > 0.0 && std::isfinite(options.G)))
    throw Error("gravity: G = " + std::to_string(options.G) + " must be positive and finite");
  if (options.leaf_size < 1 || options.leaf_size > 1024)
    throw Error("gravity: leaf_size = " + std::to_string(options.leaf_size) +
                " is outside [1, 1024]");
  if (options.group_size < 1 || options.group_size > 4096)
    throw Error("gravity: group_size = " + std::to_string(options.group_size) +
                " is outside [1, 4096]");
  if (!scene_range::every_steps.contains(static_cast<double>(options.every_steps)))
    throw Error("gravity: every_steps = " + std::to_string(options.every_steps) + " is out of range (allowed " +
                scene_range::every_steps.describe("every_steps") + ")");
}

}  // namespace cairn
