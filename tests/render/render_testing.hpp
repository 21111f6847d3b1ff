#pragma once
// Test helpers for tests/render: small snapshots of sphere clusters, run folders,
// and running an external program.
#include <cmath>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "core/snapshot.hpp"
#include "core/units.hpp"
#include "testing/run_binary.hpp"
#include "testing/temp_dir.hpp"

namespace cairn::testing {

// A fresh empty folder under the system temp dir, removed with everything in it when the
// test program exits (kept when CAIRN_KEEP_TEMP is set; see testing/temp_dir.hpp).
inline std::filesystem::path fresh_dir(const std::string& name) {
  static std::vector<std::unique_ptr<TempDir>> dirs;
  dirs.push_back(std::make_unique<TempDir>("render_" + name));
  return dirs.back()->path();
}

// A straight rod of n touching spheres (centres 1.98 r apart, so they overlap and
// count as in contact) along `axis` through `centre`, spinning rigidly at w.
inline void add_rod(Particles& p, const Vec3& centre, const Vec3& axis, int n, double r, const Vec3& w,
                    std::uint64_t& next_id) {
  const double m = 4.0 / 3.0 * units::pi * r * r * r * 1000.0;
  for (int k = 0; k < n; ++k) {
    const Vec3 d = (k - 0.5 * (n - 1)) * 1.98 * r * axis.normalized();
    p.push_back(next_id++, m, r, centre + d, w.cross(d), w);
  }
}

// Three rods of 24, 16 and 12 spheres (and two loose spheres), each an aggregate,
// with a /cloud so the catalogue can be computed. Positions in metres.
inline Snapshot rods_snapshot(double time_s = 0.0, double spread = 1.0) {
  Snapshot s;
  s.time_s = time_s;
  const double r = 1000.0;
  std::uint64_t id = 1;
  add_rod(s.particles, spread * Vec3(0, 0, 0), Vec3(1, 0.2, 0), 24, r, Vec3(0, 0, 2e-4), id);
  add_rod(s.particles, spread * Vec3(0, 60e3, 0), Vec3(0.3, 1, 0.1), 16, r, Vec3(1e-4, 0, 1e-4), id);
  add_rod(s.particles, spread * Vec3(50e3, -40e3, 10e3), Vec3(0, 0.2, 1), 12, r, Vec3(0, 3e-4, 0), id);
  const double m = 4.0 / 3.0 * units::pi * r * r * r * 1000.0;
  s.particles.push_back(id++, m, r, spread * Vec3(-70e3, 20e3, 0), Vec3(1, 0, 0));
  s.particles.push_back(id++, m, r, spread * Vec3(30e3, 80e3, -20e3), Vec3(0, -1, 0));
  CloudInfo c;
  c.mass_kg = total_mass_kg(s.particles);
  c.radius_m = 150e3;
  c.a_sun_m = 0.2 * units::AU_m;
  s.cloud = c;
  return s;
}

struct Output {
  int exit_code = -1;
  std::string text;   // standard output and standard error
};

inline Output run_program(const std::string& command) {
  Output o;
  o.exit_code = run_shell(command + " 2>&1", o.text);
  return o;
}

inline bool have_program(const std::string& name) {
  return run_program("command -v " + name + " >/dev/null").exit_code == 0;
}

}  // namespace cairn::testing
