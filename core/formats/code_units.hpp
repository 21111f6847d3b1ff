#pragma once
// Unit systems of foreign files (G = G_code systems such as PKDGRAV's AU, M_sun,
// yr/2pi) and their conversion to SI. core/FORMATS.md "Units".
#include <string>
#include <vector>

#include "core/formats.hpp"
#include "core/particles.hpp"

namespace cairn::formats {

// Multipliers from code units to SI, all derived from one CodeUnits so that the
// reader (x_SI = x_code * scale) and the ss writer use identical doubles.
struct UnitScales {
  double length_m, mass_kg, time_s, velocity_m_s, spin_rad_s;
};
UnitScales unit_scales(const CodeUnits& u);

struct ResolvedUnits {
  CodeUnits units;
  double G_SI = 0.0;          // G for the SI snapshot: G_code L^3 / (M T^2)
  bool time_derived = true;   // T chosen so that G_SI is exactly units::G_SI
};

// Length and mass: the user's override, else the given defaults (what the file
// implies). Time: the user's override, else derived so that G_code maps onto
// units::G_SI, T = sqrt(G_code L^3 / (G_SI M)). Appends a note stating every
// constant used and where it came from.
ResolvedUnits resolve_units(double G_code, double default_length_m, const std::string& length_source,
                            double default_mass_kg, const std::string& mass_source,
                            const LoadOptions& options, std::vector<std::string>& notes);

// Code units -> SI in place for every field of p (ids untouched).
void scale_particles_to_si(Particles& p, const CodeUnits& u);

// SI -> code value x_code with fl(x_code * scale) == x_si whenever such a double
// exists next to x_si / scale (so a Cairn file read from ss writes the same ss bytes).
double si_to_code(double x_si, double scale);

// "1.4959787069999999e+11": every digit needed to reproduce the double.
std::string exact_number(double v);

}  // namespace cairn::formats
