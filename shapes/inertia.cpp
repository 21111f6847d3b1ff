// Inertia tensor of an aggregate of uniform spheres and its equivalent uniform ellipsoid.
#include <algorithm>
#include <cmath>
#include <string>

#include <Eigen/Eigenvalues>

#include "core/error.hpp"
#include "core/units.hpp"
#include "shapes/shapes.hpp"

namespace cairn {

namespace {

void check_inputs(const char* who, std::span<const Vec3> position_m, std::span<const double> mass_kg,
                  std::span<const double> radius_m) {
  const std::string w(who);
  if (position_m.empty()) throw Error(w + ": no particles");
  if (mass_kg.size() != position_m.size() || radius_m.size() != position_m.size()) {
    throw Error(w + ": position, mass and radius arrays differ in length (" +
                std::to_string(position_m.size()) + ", " + std::to_string(mass_kg.size()) + ", " +
                std::to_string(radius_m.size()) + ")");
  }
  for (std::size_t i = 0; i < position_m.size(); ++i) {
    if (!position_m[i].allFinite() || !std::isfinite(mass_kg[i]) || !std::isfinite(radius_m[i])) {
      throw Error(w + ": particle " + std::to_string(i) + " has a non-finite position, mass or radius");
    }
    if (!(mass_kg[i] > 0.0)) throw Error(w + ": particle " + std::to_string(i) + " has mass <= 0");
    if (radius_m[i] < 0.0) throw Error(w + ": particle " + std::to_string(i) + " has a negative radius");
  }
}

// Sign convention that makes the axes a pure function of the tensor: the component of
// largest magnitude is positive (the first one on ties).
Vec3 canonical_sign(const Vec3& v) {
  int k = 0;
  for (int i = 1; i < 3; ++i)
    if (std::abs(v[i]) > std::abs(v[k])) k = i;
  return v[k] < 0.0 ? Vec3(-v) : v;
}

}  // namespace

InertiaEllipsoid inertia_ellipsoid(std::span<const Vec3> position_m, std::span<const double> mass_kg,
                                   std::span<const double> radius_m) {
  check_inputs("inertia_ellipsoid", position_m, mass_kg, radius_m);
  const std::size_t n = position_m.size();
  InertiaEllipsoid e;

  // Two passes in index order (reproducible): centre of mass, then moments about it.
  double m_total = 0.0;
  Vec3 moment = Vec3::Zero();
  for (std::size_t i = 0; i < n; ++i) {
    m_total += mass_kg[i];
    moment += mass_kg[i] * position_m[i];
  }
  e.mass_kg = m_total;
  e.com_m = moment / m_total;

  // I = sum m_i [ (|d_i|^2 + (2/5) r_i^2) 1 - d_i d_i^T ]  (parallel-axis theorem + own sphere).
  Eigen::Matrix3d inertia = Eigen::Matrix3d::Zero();
  for (std::size_t i = 0; i < n; ++i) {
    const Vec3 d = position_m[i] - e.com_m;
    const double own = units::sphere_inertia_factor * radius_m[i] * radius_m[i];
    const Eigen::Matrix3d outer = d * d.transpose();
    inertia += mass_kg[i] * ((d.squaredNorm() + own) * Eigen::Matrix3d::Identity() - outer);
  }
  e.inertia_world_kg_m2 = inertia;

  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> solver(inertia);
  if (solver.info() != Eigen::Success) {
    throw Error("inertia_ellipsoid: the eigen-solve of the inertia tensor failed (" + std::to_string(n) +
                " particles)");
  }
  // Eigen returns ascending eigenvalues: I_a <= I_b <= I_c belong to the long, middle, short axes.
  const Vec3 moments = solver.eigenvalues();
  e.principal_moments_kg_m2 = moments;
  const Vec3 axis_a = canonical_sign(solver.eigenvectors().col(0).normalized());
  Vec3 axis_b = solver.eigenvectors().col(1);
  axis_b = canonical_sign((axis_b - axis_b.dot(axis_a) * axis_a).normalized());
  e.axes.col(0) = axis_a;
  e.axes.col(1) = axis_b;
  e.axes.col(2) = axis_a.cross(axis_b);  // right-handed by construction

  // Uniform ellipsoid: I_a = M (b^2 + c^2)/5 and cyclic, so a^2 = 5 (I_b + I_c - I_a) / (2M)
  // (uniform ellipsoid moments; DERIVATION.md sec. 1). Round-off can make a
  // degenerate body's smallest square slightly negative: clamp to zero.
  const double k = 5.0 / (2.0 * m_total);
  const double a2 = k * (moments[1] + moments[2] - moments[0]);
  const double b2 = k * (moments[0] + moments[2] - moments[1]);
  const double c2 = k * (moments[0] + moments[1] - moments[2]);
  e.a_m = std::sqrt(std::max(a2, 0.0));
  e.b_m = std::sqrt(std::max(b2, 0.0));
  e.c_m = std::sqrt(std::max(c2, 0.0));
  // Keep a >= b >= c exactly even where rounding in the sums above breaks a tie.
  e.b_m = std::min(e.b_m, e.a_m);
  e.c_m = std::min(e.c_m, e.b_m);
  if (e.a_m > 0.0) {
    e.beta = 1.0 - e.b_m / e.a_m;
    e.gamma = 1.0 - e.c_m / e.a_m;
  }
  return e;
}

Semiaxes rescale_to_density(const InertiaEllipsoid& e, double bulk_density_kg_m3) {
  if (!(bulk_density_kg_m3 > 0.0) || !std::isfinite(bulk_density_kg_m3)) {
    throw Error("rescale_to_density: bulk density must be > 0 and finite (got " +
                std::to_string(bulk_density_kg_m3) + " kg/m^3)");
  }
  if (!(e.mass_kg > 0.0) || !(e.c_m > 0.0)) {
    throw Error("rescale_to_density: the inertia ellipsoid has zero volume (c = 0: particles in a line "
                "or a plane without radius), so it has no size at a finite density");
  }
  // (4/3) pi a b c rho = M fixes the scale of a:b:c.
  const double volume_now = 4.0 / 3.0 * units::pi * e.a_m * e.b_m * e.c_m;
  const double scale = std::cbrt(e.mass_kg / (bulk_density_kg_m3 * volume_now));
  return Semiaxes{e.a_m * scale, e.b_m * scale, e.c_m * scale};
}

}  // namespace cairn
