// `cairn shape --beta B --gamma G --omega W [--json]`: Holsapple (2001) stresses and the
// least Mohr-Coulomb friction angle for a spinning cohesionless ellipsoid.
#include <iostream>
#include <memory>

#include "cli/commands.hpp"
#include "core/error.hpp"
#include "shapes/shapes.hpp"

namespace cairn::cli {

namespace {
struct ShapeOptions {
  double beta = 0.0;
  double gamma = 0.0;
  double omega = 0.0;
  bool json = false;
};
}  // namespace

void add_shape_command(CLI::App& app) {
  auto opt = std::make_shared<ShapeOptions>();
  auto* sub = app.add_subcommand(
      "shape",
      "Stresses in a uniform ellipsoid spinning about its short axis, and the least friction angle\n"
      "(Mohr-Coulomb, zero cohesion) that holds it. Needs 0 <= beta <= gamma < 1 and Omega >= 0.");
  sub->add_option("--beta", opt->beta, "prolateness 1 - b/a")->required();
  sub->add_option("--gamma", opt->gamma, "oblateness 1 - c/a")->required();
  sub->add_option("--omega", opt->omega, "scaled spin Omega = omega / sqrt(4 pi G rho / 3)")->required();
  sub->add_flag("--json", opt->json,
                "print one JSON object: E_a, E_b, E_c, sigma_a, sigma_b, sigma_c, phi_min_deg (null if "
                "no cohesionless state holds)");
  sub->callback([opt] {
    const EllipsoidStress s = ellipsoid_stress(opt->beta, opt->gamma, opt->omega);  // throws on bad range
    if (opt->json) {
      std::cout << format_ellipsoid_stress_json(s);
    } else {
      std::cout << format_ellipsoid_stress_text(opt->beta, opt->gamma, opt->omega, s);
    }
  });
}

}  // namespace cairn::cli
