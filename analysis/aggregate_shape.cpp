#include "analysis/aggregate_shape.hpp"

#include <algorithm>
#include <vector>

#include "core/units.hpp"
#include "shapes/shapes.hpp"

namespace cairn {

void fill_shape(const Particles& p, std::span<const std::uint32_t> members,
                double bulk_density_kg_m3, AggregateRecord& rec) {
  std::vector<Vec3> x;
  std::vector<double> m, r;
  x.reserve(members.size());
  m.reserve(members.size());
  r.reserve(members.size());
  for (std::uint32_t i : members) {
    x.push_back(p.position_m[i]);
    m.push_back(p.mass_kg[i]);
    r.push_back(p.radius_m[i]);
  }
  const InertiaEllipsoid e = inertia_ellipsoid(x, m, r);
  const Semiaxes s = rescale_to_density(e, bulk_density_kg_m3);
  rec.a_m = s.a_m;
  rec.b_m = s.b_m;
  rec.c_m = s.c_m;
  rec.beta = e.beta;
  rec.gamma = std::max(e.gamma, e.beta);  // beta <= gamma holds exactly for a >= b >= c; guard round-off
  // Omega = omega / omega_d with omega_d = sqrt(4 pi G rho / 3) (paper Sec. 3.7, Holsapple 2001).
  rec.Omega = scaled_spin(rec.spin.omega_rad_s.norm(), bulk_density_kg_m3);
  rec.phi_min_deg = ellipsoid_stress(rec.beta, rec.gamma, rec.Omega).phi_min_deg;
  rec.shape_class = shape_class_name(classify_shape(e, x, r));
  // Hull measures at the members' own density rho_p = M / sum (4/3) pi r_i^3, so the
  // packing fraction M / (rho_p V_hull) is the solid volume over the hull volume.
  double solid_m3 = 0.0, mass_kg = 0.0;
  for (std::size_t k = 0; k < r.size(); ++k) {
    solid_m3 += 4.0 / 3.0 * units::pi * r[k] * r[k] * r[k];  // sphere volume
    mass_kg += m[k];
  }
  const HullMeasures hull = hull_measures(x, m, r, mass_kg / solid_m3);
  rec.hull_volume_m3 = hull.volume_m3;
  rec.packing_fraction = hull.packing_fraction;
}

}  // namespace cairn
