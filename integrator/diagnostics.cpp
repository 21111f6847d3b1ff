#include "integrator/diagnostics.hpp"

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>
#include <vector>

#include "core/error.hpp"
#include "core/units.hpp"
#include "integrator/tides.hpp"

namespace cairn {

Diagnostics compute_diagnostics(const Particles& p, std::span<const double> potential_J_kg,
                                std::optional<double> hill_frequency_rad_s) {
  Diagnostics d;
  double potential_sum = 0.0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    const double m = p.mass_kg[i];
    const double inertia = units::sphere_inertia_factor * m * p.radius_m[i] * p.radius_m[i];
    const Vec3& x = p.position_m[i];
    const Vec3& v = p.velocity_m_s[i];
    const Vec3& w = p.spin_rad_s[i];
    d.kinetic_J += 0.5 * m * v.squaredNorm();
    d.spin_J += 0.5 * inertia * w.squaredNorm();
    d.momentum_kg_m_s += m * v;
    const Vec3 orbital = m * x.cross(v);
    d.angular_momentum_kg_m2_s += orbital + inertia * w;
    d.momentum_scale_kg_m_s += m * v.norm();
    d.angular_momentum_scale_kg_m2_s += orbital.norm() + inertia * w.norm();
    // Pair energy counted once from both ends: U = 1/2 sum m_i phi_i.
    if (!potential_J_kg.empty()) potential_sum += 0.5 * m * potential_J_kg[i];
    if (hill_frequency_rad_s) potential_sum += m * hill_tidal_potential_J_kg(*hill_frequency_rad_s, x);
  }
  d.potential_J = potential_sum;
  d.total_J = d.kinetic_J + d.spin_J + d.potential_J;
  return d;
}

std::string diagnostics_csv_header() {
  return "time_s,step,wall_s,kinetic_J,spin_J,potential_J,total_J,momentum_x_kg_m_s,"
         "momentum_y_kg_m_s,momentum_z_kg_m_s,angular_momentum_x_kg_m2_s,"
         "angular_momentum_y_kg_m2_s,angular_momentum_z_kg_m2_s,n_contacts,"
         "max_overlap_fraction,momentum_scale_kg_m_s,angular_momentum_scale_kg_m2_s,"
         "contact_elastic_J,dissipated_normal_J,dissipated_tangential_J,dissipated_rolling_J,"
         "dissipated_twisting_J,dissipated_J,running_max_overlap_fraction";
}

std::string diagnostics_csv_row(const Diagnostics& d) {
  // %.17g round-trips every double exactly.
  char buf[1024];
  std::snprintf(buf, sizeof buf,
                "%.17g,%llu,%.6f,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%llu,"
                "%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g",
                d.time_s, static_cast<unsigned long long>(d.step), d.wall_s, d.kinetic_J, d.spin_J,
                d.potential_J, d.total_J, d.momentum_kg_m_s.x(), d.momentum_kg_m_s.y(),
                d.momentum_kg_m_s.z(), d.angular_momentum_kg_m2_s.x(),
                d.angular_momentum_kg_m2_s.y(), d.angular_momentum_kg_m2_s.z(),
                static_cast<unsigned long long>(d.n_contacts), d.max_overlap_fraction,
                d.momentum_scale_kg_m_s, d.angular_momentum_scale_kg_m2_s, d.contact_elastic_J,
                d.dissipated_normal_J, d.dissipated_tangential_J, d.dissipated_rolling_J,
                d.dissipated_twisting_J, d.dissipated_J, d.running_max_overlap_fraction);
  return buf;
}

Diagnostics parse_diagnostics_csv_row(const std::string& line) {
  std::vector<double> f;
  std::stringstream ss(line);
  std::string cell;
  while (std::getline(ss, cell, ',')) {
    char* end = nullptr;
    const double value = std::strtod(cell.c_str(), &end);
    if (cell.empty() || end != cell.c_str() + cell.size())
      throw Error("diagnostics.csv: malformed value '" + cell + "' in row: " + line);
    f.push_back(value);
  }
  if (f.size() < 17) throw Error("diagnostics.csv: row has too few columns: " + line);
  Diagnostics d;
  d.time_s = f[0];
  d.step = static_cast<std::uint64_t>(f[1]);
  d.wall_s = f[2];
  d.kinetic_J = f[3];
  d.spin_J = f[4];
  d.potential_J = f[5];
  d.total_J = f[6];
  d.momentum_kg_m_s = Vec3(f[7], f[8], f[9]);
  d.angular_momentum_kg_m2_s = Vec3(f[10], f[11], f[12]);
  d.n_contacts = static_cast<std::uint64_t>(f[13]);
  d.max_overlap_fraction = f[14];
  d.momentum_scale_kg_m_s = f[15];
  d.angular_momentum_scale_kg_m2_s = f[16];
  if (f.size() >= 24) {  // the contact energy columns (absent in older files)
    d.contact_elastic_J = f[17];
    d.dissipated_normal_J = f[18];
    d.dissipated_tangential_J = f[19];
    d.dissipated_rolling_J = f[20];
    d.dissipated_twisting_J = f[21];
    d.dissipated_J = f[22];
    d.running_max_overlap_fraction = f[23];
  }
  return d;
}

ConservationErrors conservation_errors(const Diagnostics& start, const Diagnostics& now) {
  ConservationErrors e;
  const double e0 = std::abs(start.total_J);
  e.energy = e0 > 0.0 ? std::abs(now.total_J - start.total_J) / e0 : 0.0;
  const double p_scale = start.momentum_scale_kg_m_s;
  e.momentum = p_scale > 0.0 ? (now.momentum_kg_m_s - start.momentum_kg_m_s).norm() / p_scale : 0.0;
  const double l0 = start.angular_momentum_kg_m2_s.norm();
  const double l_scale = l0 > 0.0 ? l0 : start.angular_momentum_scale_kg_m2_s;
  e.angular_momentum =
      l_scale > 0.0 ? (now.angular_momentum_kg_m2_s - start.angular_momentum_kg_m2_s).norm() / l_scale
                    : 0.0;
  e.momentum_abs_kg_m_s = (now.momentum_kg_m_s - start.momentum_kg_m_s).norm();
  e.angular_momentum_abs_kg_m2_s = (now.angular_momentum_kg_m2_s - start.angular_momentum_kg_m2_s).norm();
  // E + elastic + dissipated against its start (integrator/SSDEM.md sec. 8).
  const double with0 = start.total_J + start.contact_elastic_J + start.dissipated_J;
  const double with1 = now.total_J + now.contact_elastic_J + now.dissipated_J;
  const double scale = std::max(e0, now.dissipated_J - start.dissipated_J);
  e.energy_with_dissipation = scale > 0.0 ? std::abs(with1 - with0) / scale : 0.0;
  return e;
}

}  // namespace cairn
