#pragma once
// Shape columns of a planetesimal from shapes/: inertia ellipsoid rescaled to the
// bulk density, beta, gamma, Omega = |omega| / omega_d, phi_min, the shape class, and
// the convex hull's volume and packing fraction.
// Kept in its own translation unit so the rest of analysis/ links without shapes/.
#include <cstdint>
#include <span>

#include "analysis/catalogue.hpp"

namespace cairn {

// Reads rec.spin (omega) and fills a_m, b_m, c_m, beta, gamma, Omega, phi_min_deg, shape_class,
// hull_volume_m3 and packing_fraction. Called for planetesimals only (the hull is the costly part).
void fill_shape(const Particles& p, std::span<const std::uint32_t> members,
                double bulk_density_kg_m3, AggregateRecord& rec);

}  // namespace cairn
