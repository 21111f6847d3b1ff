// `cairn shape --beta B --gamma G --omega W [--json]`: Holsapple (2001) stresses and the
// least Mohr-Coulomb friction angle for a spinning cohesionless ellipsoid. Each value may
// be a range START:STOP:STEP; then one CSV row per (beta, gamma, Omega).
#include <cmath>
#include <cstdio>
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include "analysis/csv_writer.hpp"
#include "cli/commands.hpp"
#include "core/atomic_file.hpp"
#include "core/error.hpp"
#include "shapes/shapes.hpp"
#include "stats/csv_table.hpp"

namespace cairn::cli {

namespace {

struct ShapeOptions {
  std::string beta, gamma, omega;  // a number or START:STOP:STEP
  bool json = false;
  std::string csv;                 // CSV file to write (default: standard output)
};

constexpr std::size_t max_values_per_range = 1000000;

double parse_number(const std::string& flag, const std::string& text, const std::string& whole) {
  try {
    std::size_t used = 0;
    const double x = std::stod(text, &used);
    if (used == text.size() && std::isfinite(x)) return x;
  } catch (const std::exception&) {
  }
  throw Error(flag + " " + whole + ": cannot read '" + text + "' as a number (give a number or START:STOP:STEP)");
}

// "0.2" -> {0.2}; "0:0.9:0.1" -> 0, 0.1, ..., 0.9 (both ends included when STOP is on the
// grid). Each value START + k STEP is rounded to 12 significant digits, so 0 + 3 * 0.1 is
// the 0.3 a single call `--beta 0.3` reads and the rows equal single calls.
std::vector<double> parse_values(const std::string& flag, const std::string& text) {
  std::vector<std::string> parts;
  std::size_t begin = 0;
  for (std::size_t colon; (colon = text.find(':', begin)) != std::string::npos; begin = colon + 1)
    parts.push_back(text.substr(begin, colon - begin));
  parts.push_back(text.substr(begin));
  if (parts.size() == 1) return {parse_number(flag, parts[0], text)};
  if (parts.size() != 3)
    throw Error(flag + " " + text + ": a range is START:STOP:STEP (three numbers), got " +
                std::to_string(parts.size()) + " parts");
  const double start = parse_number(flag, parts[0], text), stop = parse_number(flag, parts[1], text),
               step = parse_number(flag, parts[2], text);
  if (!(step > 0.0)) throw Error(flag + " " + text + ": STEP must be > 0");
  if (stop < start) throw Error(flag + " " + text + ": STOP must not be below START");
  // The last node STOP is kept when it is within 1e-9 steps of the grid.
  const double n_steps = std::floor((stop - start) / step + 1e-9);
  if (n_steps + 1 > static_cast<double>(max_values_per_range))
    throw Error(flag + " " + text + ": more than " + std::to_string(max_values_per_range) + " values");
  std::vector<double> values;
  for (std::size_t k = 0; k <= static_cast<std::size_t>(n_steps); ++k) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.12g", start + static_cast<double>(k) * step);
    values.push_back(std::stod(buf));
  }
  return values;
}

std::string csv_header() {
  return csv_line({"beta", "gamma", "Omega", "E_a", "E_b", "E_c", "sigma_a_sigma0", "sigma_b_sigma0", "sigma_c_sigma0",
                   "phi_min_deg"});
}

std::string csv_row(double beta, double gamma, double omega, const EllipsoidStress& s) {
  using stats::format_number;  // shortest text that reads back to the same double
  return csv_line({format_number(beta), format_number(gamma), format_number(omega), format_number(s.E_a),
                   format_number(s.E_b), format_number(s.E_c), format_number(s.sigma_a), format_number(s.sigma_b),
                   format_number(s.sigma_c), format_number(s.phi_min_deg)});
}

void shape(const ShapeOptions& o) {
  const auto betas = parse_values("--beta", o.beta), gammas = parse_values("--gamma", o.gamma),
             omegas = parse_values("--omega", o.omega);
  const bool single = (o.beta + o.gamma + o.omega).find(':') == std::string::npos;
  if (single && o.csv.empty()) {
    const EllipsoidStress s = ellipsoid_stress(betas[0], gammas[0], omegas[0]);  // throws on bad range
    std::cout << (o.json ? format_ellipsoid_stress_json(s)
                         : format_ellipsoid_stress_text(betas[0], gammas[0], omegas[0], s));
    return;
  }
  if (o.json) throw Error("cairn shape: --json takes single values; ranges (or --csv) give CSV");
  std::string text = csv_header();
  std::size_t n_rows = 0, n_skipped = 0;
  for (const double beta : betas)
    for (const double gamma : gammas) {
      if (beta > gamma) {  // not an ellipsoid with a >= b >= c: skipped in a grid
        n_skipped += omegas.size();
        continue;
      }
      for (const double omega : omegas) {
        text += csv_row(beta, gamma, omega, ellipsoid_stress(beta, gamma, omega));  // throws on bad range
        ++n_rows;
      }
    }
  if (n_rows == 0) throw Error("cairn shape: no (beta, gamma) pair with beta <= gamma in the ranges given");
  if (o.csv.empty())
    std::cout << text;
  else
    write_text_file_atomically(o.csv, text);
  if (n_skipped > 0 || !o.csv.empty())
    std::cerr << "cairn shape: " << n_rows << " rows" << (o.csv.empty() ? "" : " written to " + o.csv)
              << (n_skipped ? "; " + std::to_string(n_skipped) + " with beta > gamma skipped" : "") << "\n";
}

}  // namespace

void add_shape_command(CLI::App& app) {
  auto opt = std::make_shared<ShapeOptions>();
  auto* sub = app.add_subcommand(
      "shape", R"help(Stresses in a uniform ellipsoid spinning about its short axis, and the least friction angle
(Mohr-Coulomb, zero cohesion) that holds it. Needs 0 <= beta <= gamma < 1 and Omega >= 0.
Each value may be a range START:STOP:STEP (`--beta 0:0.9:0.1`): then CSV, one row per
(beta, gamma, Omega), Omega fastest, pairs with beta > gamma skipped; columns beta, gamma,
Omega, E_a, E_b, E_c, sigma_a_sigma0, sigma_b_sigma0, sigma_c_sigma0 (stresses in units of
sigma_0), phi_min_deg (empty when no cohesionless state holds).)help");
  sub->add_option("--beta", opt->beta, "prolateness 1 - b/a, or START:STOP:STEP")->required();
  sub->add_option("--gamma", opt->gamma, "oblateness 1 - c/a, or START:STOP:STEP")->required();
  sub->add_option("--omega", opt->omega, "scaled spin Omega = omega / sqrt(4 pi G rho / 3), or START:STOP:STEP")
      ->required();
  sub->add_flag("--json", opt->json,
                "print one JSON object: E_a, E_b, E_c, sigma_a, sigma_b, sigma_c, phi_min_deg (null if "
                "no cohesionless state holds); single values only");
  sub->add_option("--csv", opt->csv, "write the CSV to this file (atomically) instead of standard output");
  sub->callback([opt] { shape(*opt); });
}

}  // namespace cairn::cli
