// What the report's numbers can be compared with (issue 21): the suite's own caveat
// (suite-file key `caveat`, docs/suite.md) above the tables, and the per-row notes of
// table 5 where the set-up cannot produce a binary of that a/R_Hill class.
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <toml.hpp>

#include "core/astro.hpp"
#include "core/scene.hpp"
#include "core/text.hpp"
#include "core/units.hpp"
#include "stats/report_sections.hpp"

namespace cairn::stats::report_detail {

namespace fs = std::filesystem;

void write_caveat(ReportContext& c) {
  const fs::path path = fs::path(c.suite_directory) / "suite.toml";
  if (!fs::exists(path)) return;  // a folder of runs without its suite file: nothing to quote
  std::string caveat;
  try {
    std::ifstream file(path, std::ios::binary);
    std::ostringstream text;
    text << file.rdbuf();
    require_utf8(text.str(), path.string());
    std::istringstream in(text.str());
    const toml::value root = toml::parse(in, path.string());
    if (root.is_table() && root.contains("caveat") && root.at("caveat").is_string())
      caveat = root.at("caveat").as_string().str;
  } catch (const std::exception&) {
    return;  // the suite parser reports a malformed suite file; the report does not repeat it
  }
  c.md += "## What these numbers can be compared with\n\n";
  if (caveat.empty()) {
    c.md += "The suite file states no caveat (suite key `caveat`, docs/suite.md).\n\n";
    return;
  }
  c.md += "> " + caveat + "\n\n";
}

// a/R_Hill of two bodies of n1 and n2 particles touching as solid spheres of the particle
// density: a >= R1 + R2 with R_i = r_p n_i^(1/3) (a body of touching spheres is larger than the
// solid sphere of its mass), R_Hill = a_sun ((m1 + m2) / 3 M_sun)^(1/3) (core/astro.hpp).
// Independent of the particle mass for equal members: 2 (9 M_sun / (8 pi rho))^(1/3) / a_sun.
double contact_a_over_rhill(double n1, double n2, double particle_mass_kg, double density_kg_m3, double a_sun_au) {
  const double r_p = sphere_radius_m(particle_mass_kg, density_kg_m3);
  const double a_m = r_p * (std::cbrt(n1) + std::cbrt(n2));
  return a_m / hill_radius_m((n1 + n2) * particle_mass_kg, a_sun_au * units::AU_m);
}

ResolvableOrbits resolvable_orbits(const std::vector<const RunData*>& runs, long long min_particles) {
  ResolvableOrbits out;
  for (const RunData* r : runs) {
    const RunParameters& p = r->parameters;
    if (!p.n_particles || !p.cloud_mass_kg || *p.n_particles < 2 * min_particles) continue;
    double a_sun_au = CloudParams{}.a_sun_au;
    if (auto it = p.scene_values.find("cloud.a_sun_au"); it != p.scene_values.end()) a_sun_au = std::stod(it->second);
    const double n = static_cast<double>(*p.n_particles), m_p = *p.cloud_mass_kg / n;
    const double n_min = static_cast<double>(min_particles);
    // Smallest over mass ratios: the lightest member with the rest of the cloud (the sum of
    // cube roots over the cube root of the sum falls as the ratio falls).
    const double any = contact_a_over_rhill(n_min, n - n_min, m_p, p.particle_density_kg_m3, a_sun_au);
    const double equal = contact_a_over_rhill(n_min, n_min, m_p, p.particle_density_kg_m3, a_sun_au);
    out.any_pair = out.known ? std::min(out.any_pair, any) : any;
    out.equal_pair = out.known ? std::min(out.equal_pair, equal) : equal;
    out.a_sun_au = out.known ? std::max(out.a_sun_au, a_sun_au) : a_sun_au;
    out.known = true;
  }
  return out;
}

std::string orbit_class_comparability(const ResolvableOrbits& r, double low, double high) {
  if (!r.known) return "–";
  // The paper's own floor (equal members at its a_sun = 1 AU and 1000 kg/m^3): a class is as
  // comparable as the paper's own wherever the floor here is no higher.
  const double paper_equal = contact_a_over_rhill(10.0, 10.0, 1.0, 1000.0, 1.0);
  auto two = [](double v) {
    std::ostringstream s;
    s.precision(3);
    s << v;
    return s.str();
  };
  if (high <= r.any_pair)
    return "**not comparable**: no binary fits below a/R_H = " + two(r.any_pair) +
           " here (members touch; a_sun = " + two(r.a_sun_au) + " AU)";
  if (r.equal_pair > paper_equal * (1.0 + 1e-9) && low < r.equal_pair)
    return "**partly**: equal members touch at a/R_H = " + two(r.equal_pair) + ", only unequal pairs fit below";
  return "yes";
}

std::string orbit_floor_note(const ResolvableOrbits& r) {
  if (!r.known) return "";
  std::ostringstream s;
  s.precision(3);
  s << "\nSmallest a/R_Hill these runs can hold: two members of the planetesimal threshold touching "
       "as solid spheres of the particle density are at a/R_H = "
    << r.equal_pair << " (any equal pair: the ratio does not depend on the members' mass), and no pair at all "
    << "below " << r.any_pair << " (the lightest member beside the rest of the cloud); the paper's own floor "
    << "at 1 AU is " << contact_a_over_rhill(10.0, 10.0, 1.0, 1000.0, 1.0)
    << ". Both scale as 1 / a_sun: a cloud closer to the Sun squeezes the Hill sphere, not the bodies.\n";
  return s.str();
}

}  // namespace cairn::stats::report_detail
