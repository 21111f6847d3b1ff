#include "core/formats/code_units.hpp"

#include <cmath>
#include <cstdio>
#include <cstdlib>

#include "core/error.hpp"
#include "core/units.hpp"

namespace cairn::formats {

std::string exact_number(double v) {
  char buf[40];
  for (int digits = 15; digits <= 17; ++digits) {  // shortest form that reads back as v
    std::snprintf(buf, sizeof buf, "%.*g", digits, v);
    if (std::strtod(buf, nullptr) == v) break;
  }
  return buf;
}

UnitScales unit_scales(const CodeUnits& u) {
  return UnitScales{u.length_m, u.mass_kg, u.time_s, u.length_m / u.time_s, 1.0 / u.time_s};
}

namespace {

void check_unit(const char* name, double v) {
  if (!(std::isfinite(v) && v > 0.0))
    throw Error(std::string("unit override ") + name + " = " + exact_number(v) +
                " must be a positive finite number");
}

}  // namespace

ResolvedUnits resolve_units(double G_code, double default_length_m, const std::string& length_source,
                            double default_mass_kg, const std::string& mass_source,
                            const LoadOptions& options, std::vector<std::string>& notes) {
  ResolvedUnits r;
  r.units.G_code = G_code;
  r.units.length_m = options.length_unit_m.value_or(default_length_m);
  r.units.mass_kg = options.mass_unit_kg.value_or(default_mass_kg);
  check_unit("length_unit_m", r.units.length_m);
  check_unit("mass_unit_kg", r.units.mass_kg);
  if (!(std::isfinite(G_code) && G_code > 0.0))
    throw Error("the file's G = " + exact_number(G_code) +
                " is not positive: cannot derive a time unit; pass a time unit override");
  const double L = r.units.length_m;
  const double M = r.units.mass_kg;
  if (options.time_unit_s) {
    r.units.time_s = *options.time_unit_s;
    check_unit("time_unit_s", r.units.time_s);
    r.time_derived = false;
    // G_SI = G_code L^3 / (M T^2): the file's dynamics in SI.
    r.G_SI = G_code * L * L * L / (M * r.units.time_s * r.units.time_s);
  } else {
    // T such that G_code [L^3 M^-1 T^-2] equals G_SI exactly.
    r.units.time_s = std::sqrt(G_code * L * L * L / (units::G_SI * M));
    r.time_derived = true;
    r.G_SI = units::G_SI;
  }
  r.units.length_source = options.length_unit_m ? std::string("user override") : length_source;
  r.units.mass_source = options.mass_unit_kg ? std::string("user override") : mass_source;
  r.units.time_source = r.time_derived ? "derived: sqrt(G_code L^3 / (G M)) with G = " + exact_number(units::G_SI) +
                                             " m^3 kg^-1 s^-2"
                                       : std::string("user override");
  std::string note = "units: G = " + exact_number(G_code) + " in file units; length unit " +
                     exact_number(L) + " m (" +
                     (options.length_unit_m ? std::string("user override") : length_source) +
                     "), mass unit " + exact_number(M) + " kg (" +
                     (options.mass_unit_kg ? std::string("user override") : mass_source) +
                     "), time unit " + exact_number(r.units.time_s) + " s (" +
                     (r.time_derived ? "derived: sqrt(G_code L^3 / (G M)) with G = " +
                                           exact_number(units::G_SI) + " m^3 kg^-1 s^-2"
                                     : std::string("user override")) +
                     ")";
  if (!r.time_derived) note += "; G in SI = " + exact_number(r.G_SI) + " m^3 kg^-1 s^-2";
  notes.push_back(note);
  return r;
}

void scale_particles_to_si(Particles& p, const CodeUnits& u) {
  const UnitScales s = unit_scales(u);
  for (std::size_t i = 0; i < p.size(); ++i) {
    p.mass_kg[i] *= s.mass_kg;
    p.radius_m[i] *= s.length_m;
    p.position_m[i] *= s.length_m;
    p.velocity_m_s[i] *= s.velocity_m_s;
    p.spin_rad_s[i] *= s.spin_rad_s;
  }
}

double si_to_code(double x_si, double scale) {
  const double y = x_si / scale;
  if (!std::isfinite(y) || y * scale == x_si) return y;
  double down = y, up = y;
  for (int k = 0; k < 3; ++k) {
    down = std::nextafter(down, -INFINITY);
    up = std::nextafter(up, INFINITY);
    if (up * scale == x_si) return up;
    if (down * scale == x_si) return down;
  }
  return y;
}

}  // namespace cairn::formats
