#pragma once
// The snapshot the `cairn inspect` tests compute their expectations from by hand.
#include "core/snapshot.hpp"

namespace cairn::testing {

// Two spheres 4 m apart (radii 0.5: not touching), 2 kg at x = 1 m and 6 kg at x = 5 m,
// at rest, with a /cloud group; t = 5 s, step 3.
inline Snapshot two_spheres_at_rest() {
  Snapshot s;
  s.time_s = 5.0;
  s.step = 3;
  s.particles.push_back(1, 2.0, 0.5, Vec3(1, 0, 0), Vec3::Zero());
  s.particles.push_back(2, 6.0, 0.5, Vec3(5, 0, 0), Vec3::Zero());
  s.cloud = CloudInfo{8.0, 10.0, 1.5e11, 0.5, Vec3::UnitZ()};
  return s;
}

}  // namespace cairn::testing
