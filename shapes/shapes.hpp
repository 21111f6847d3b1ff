#pragma once
// Shapes of aggregates of spheres: inertia ellipsoids, Holsapple (2001) stresses
// in a spinning cohesionless ellipsoid and the Mohr-Coulomb friction angle it
// needs, convex-hull measures, and the paper's six shape classes.
// Derivations: shapes/DERIVATION.md.
#include <optional>
#include <span>
#include <string>

#include <Eigen/Core>

#include "core/particles.hpp"

namespace cairn {

// Inertia of an aggregate about its centre of mass (each sphere adds 2/5 m r^2),
// and the uniform ellipsoid with the same mass and principal moments.
struct InertiaEllipsoid {
  double mass_kg = 0.0;
  Vec3 com_m = Vec3::Zero();
  Eigen::Matrix3d inertia_world_kg_m2 = Eigen::Matrix3d::Zero();
  Vec3 principal_moments_kg_m2 = Vec3::Zero();  // ascending: I_a <= I_b <= I_c
  Eigen::Matrix3d axes = Eigen::Matrix3d::Identity();  // columns: a (long), b, c (short); right-handed
  double a_m = 0.0, b_m = 0.0, c_m = 0.0;       // semi-axes, a >= b >= c
  double beta = 0.0;                            // prolateness 1 - b/a
  double gamma = 0.0;                           // oblateness 1 - c/a
};

// Throws cairn::Error on empty input or a failed eigen-solve, and on mismatched array
// lengths, non-finite values, mass <= 0 or radius < 0 (naming the particle index).
// Point masses on a line give c = 0 (gamma = 1): finite, but see rescale_to_density.
InertiaEllipsoid inertia_ellipsoid(std::span<const Vec3> position_m, std::span<const double> mass_kg,
                                   std::span<const double> radius_m);

struct Semiaxes {
  double a_m = 0.0, b_m = 0.0, c_m = 0.0;
};
// The same shape (a:b:c) with the volume M / rho_bulk (the paper: 660 kg/m^3).
// Throws cairn::Error for rho_bulk <= 0 or a zero-volume ellipsoid (c = 0).
Semiaxes rescale_to_density(const InertiaEllipsoid& e, double bulk_density_kg_m3 = 660.0);

// omega_d = sqrt(4 pi G rho / 3): the spin at which a sphere's surface is unbound.
// Throws cairn::Error unless rho > 0 and finite.
double disruption_spin_rad_s(double bulk_density_kg_m3);
// Omega = omega / omega_d (the scaled spin of ellipsoid_stress).
double scaled_spin(double spin_rad_s, double bulk_density_kg_m3);

// Stress state in a uniform ellipsoid (axes a >= b >= c, beta = 1 - b/a,
// gamma = 1 - c/a) spinning about c at Omega = omega / omega_d. Stresses are in
// units of the common factor sigma_0 = (2 pi / 3) G rho^2 a^2 (1 - x^2/a^2 - y^2/b^2 - z^2/c^2)
// (compression negative), so their ratios hold everywhere in the body.
// E_a, E_b, E_c are the paper's normalisation: E_i = (3/2) (a_i/a)^2 A_i with A_i
// the ellipsoid potential coefficients (sphere: all 1; E_a >= E_b >= E_c).
// Derivation and the two corrected formulas: shapes/DERIVATION.md.
struct EllipsoidStress {
  double E_a = 0.0, E_b = 0.0, E_c = 0.0;
  double sigma_a = 0.0, sigma_b = 0.0, sigma_c = 0.0;
  std::optional<double> phi_min_deg;  // empty: some principal stress is tensile (cannot be supported)
};
// Largest Omega ellipsoid_stress accepts: Omega^2 stays far from overflowing a double
// (real bodies have Omega < ~1; `cairn shape --omega 1e308` would otherwise print inf).
inline constexpr double kMaxScaledSpin = 1.0e150;
// Throws cairn::Error unless 0 <= beta <= gamma < 1 and 0 <= Omega <= kMaxScaledSpin; every
// value returned is finite.
EllipsoidStress ellipsoid_stress(double beta, double gamma, double Omega);

// Convex hull of the aggregate's spheres (see DERIVATION.md for how spheres are
// represented) and the packing measures derived from it.
// Equal radii (the usual case): exact, as the hull of the centres inflated by the
// radius (Steiner's formula V + S r + M r^2 + 4/3 pi r^3, degenerate hulls included).
// Unequal radii: hull of points sampled on every sphere's surface (an inscribed
// polytope, so the volume is a slight underestimate; see DERIVATION.md).
struct HullMeasures {
  double volume_m3 = 0.0;
  double bulk_density_kg_m3 = 0.0;   // M / V_hull
  double packing_fraction = 0.0;     // M / (rho_particle V_hull)
  bool exact = true;                 // true: Steiner (equal radii); false: sampled surfaces
};
// Throws cairn::Error on empty or mismatched input, non-finite values, negative radii,
// non-positive density, or a hull of zero volume (point particles all in one plane).
HullMeasures hull_measures(std::span<const Vec3> position_m, std::span<const double> mass_kg,
                           std::span<const double> radius_m, double particle_density_kg_m3);
// Same, with the number of surface points per sphere used only when radii differ.
HullMeasures hull_measures(std::span<const Vec3> position_m, std::span<const double> mass_kg,
                           std::span<const double> radius_m, double particle_density_kg_m3,
                           int n_samples_per_sphere);
inline constexpr int default_hull_samples_per_sphere = 256;

enum class ShapeClass { spherical, oblate, top_shaped, flattened, egg_shaped, prolate };
const char* shape_class_name(ShapeClass c);  // "spherical", "oblate", "top-shaped", "flattened", "egg-shaped", "prolate"

struct ShapeClassifierParams;  // thresholds, with documented defaults (shapes/classify.hpp)
// Uses the default ShapeClassifierParams; shapes/classify.hpp has the overload taking
// explicit thresholds and the features behind the decision.
ShapeClass classify_shape(const InertiaEllipsoid& e, std::span<const Vec3> position_m,
                          std::span<const double> radius_m);

// Fig. 15 contour grids: phi_min over (Omega, gamma) at fixed beta and over
// (Omega, beta) at fixed gamma, written as CSV (empty cell = cannot be supported).
// Columns: Omega,beta,gamma,phi_min_deg; one row per grid node, Omega varying fastest.
// Grids are uniform and include both ends: Omega in [0, 1]; gamma in [beta, 0.95]
// (omega-gamma grid); beta in [0, gamma] (omega-beta grid). The file is written
// atomically. Throws cairn::Error for n < 2 or an invalid fixed beta / gamma.
void write_phi_grid_omega_gamma_csv(const std::string& path, double beta, int n_omega, int n_gamma);
void write_phi_grid_omega_beta_csv(const std::string& path, double gamma, int n_omega, int n_beta);
inline constexpr double phi_grid_omega_max = 1.0;
inline constexpr double phi_grid_gamma_max = 0.95;
// The same grids as CSV text (what the writers write).
std::string phi_grid_omega_gamma_csv(double beta, int n_omega, int n_gamma);
std::string phi_grid_omega_beta_csv(double gamma, int n_omega, int n_beta);

// `cairn shape` output: a text block, or one JSON object with exactly the keys
// E_a, E_b, E_c, sigma_a, sigma_b, sigma_c, phi_min_deg (null when unsupported; JSON
// never holds inf or NaN: a non-finite value is a cairn::Error, never written).
std::string format_ellipsoid_stress_text(double beta, double gamma, double Omega,
                                         const EllipsoidStress& s);
std::string format_ellipsoid_stress_json(const EllipsoidStress& s);

}  // namespace cairn
