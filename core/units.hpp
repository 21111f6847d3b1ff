#pragma once
// SI constants shared by every stage (SI; the unit is in every name).
namespace cairn::units {

inline constexpr double G_SI = 6.67430e-11;        // m^3 kg^-1 s^-2 (CODATA 2018)
inline constexpr double AU_m = 1.495978707e11;     // m (IAU 2012, exact)
inline constexpr double M_sun_kg = 1.98847e30;     // kg
inline constexpr double pi = 3.14159265358979323846;
inline constexpr double km_m = 1.0e3;
inline constexpr double hour_s = 3600.0;
inline constexpr double day_s = 86400.0;
inline constexpr double year_s = 365.25 * day_s;   // Julian year

// Moment of inertia of a uniform solid sphere is inertia_factor * m r^2.
inline constexpr double sphere_inertia_factor = 0.4;

}  // namespace cairn::units
