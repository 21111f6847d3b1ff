#pragma once
// Astronomy and sphere geometry used by more than one stage: the one home of each formula.
#include <cmath>

#include "core/units.hpp"

namespace cairn {

// R_Hill = a_sun (M / (3 M_sun))^(1/3)   (Murray & Dermott 1999, eq. 3.75; paper Sec. 2.2).
inline double hill_radius_m(double mass_kg, double a_sun_m, double M_sun_kg = units::M_sun_kg) {
  return a_sun_m * std::cbrt(mass_kg / (3.0 * M_sun_kg));
}

// Omega_circ = sqrt(G M / R^3): circular frequency at the cloud's edge (paper Sec. 2.3).
inline double circular_frequency_rad_s(double G, double mass_kg, double radius_m) {
  return std::sqrt(G * mass_kg / (radius_m * radius_m * radius_m));
}

// Omega_orb = sqrt(G M_sun / a^3): heliocentric Kepler frequency of the cloud's orbit.
inline double orbital_frequency_rad_s(double G, double a_sun_m, double M_sun_kg = units::M_sun_kg) {
  return std::sqrt(G * M_sun_kg / (a_sun_m * a_sun_m * a_sun_m));
}

// Radius of a uniform sphere of mass m and density rho: m = (4/3) pi r^3 rho.
inline double sphere_radius_m(double mass_kg, double density_kg_m3) {
  return std::cbrt(3.0 * mass_kg / (4.0 * units::pi * density_kg_m3));
}

// Moment of inertia of a uniform solid sphere about a diameter: (2/5) m r^2.
inline double sphere_inertia_kg_m2(double mass_kg, double radius_m) {
  return units::sphere_inertia_factor * mass_kg * radius_m * radius_m;
}

}  // namespace cairn
