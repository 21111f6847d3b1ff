#pragma once
// Shape columns of a planetesimal from shapes/: inertia ellipsoid rescaled to the
// bulk density, beta, gamma, Omega = |omega| / omega_d, phi_min and the shape class.
// Kept in its own translation unit so the rest of analysis/ links without shapes/.
#include <cstdint>
#include <span>

#include "analysis/catalogue.hpp"

namespace cairn {

// Reads rec.spin (omega) and fills a_m, b_m, c_m, beta, gamma, Omega, phi_min_deg, shape_class.
void fill_shape(const Particles& p, std::span<const std::uint32_t> members,
                double bulk_density_kg_m3, AggregateRecord& rec);

}  // namespace cairn
