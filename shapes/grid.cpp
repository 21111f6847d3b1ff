// Fig. 15 contour data: phi_min over uniform (Omega, gamma) and (Omega, beta) grids.
#include <cmath>
#include <sstream>
#include <string>

#include "core/atomic_file.hpp"
#include "core/error.hpp"
#include "shapes/shapes.hpp"

namespace cairn {

namespace {

// Node i of n uniform nodes from lo to hi, both included (hi exactly at i = n-1).
double node(double lo, double hi, int i, int n) {
  return i == n - 1 ? hi : lo + (hi - lo) * static_cast<double>(i) / static_cast<double>(n - 1);
}

void check_counts(const char* what, int n_omega, int n_other, const char* other) {
  if (n_omega < 2 || n_other < 2) {
    std::ostringstream os;
    os << what << ": need n_omega >= 2 and " << other << " >= 2 (got " << n_omega << ", " << n_other
       << ")";
    throw Error(os.str());
  }
}

void append_row(std::ostringstream& os, double Omega, double beta, double gamma) {
  const EllipsoidStress s = ellipsoid_stress(beta, gamma, Omega);
  os << Omega << ',' << beta << ',' << gamma << ',';
  if (s.phi_min_deg) os << *s.phi_min_deg;
  os << '\n';
}

}  // namespace

std::string phi_grid_omega_gamma_csv(double beta, int n_omega, int n_gamma) {
  check_counts("phi grid (Omega, gamma)", n_omega, n_gamma, "n_gamma");
  if (!(beta >= 0.0 && beta < phi_grid_gamma_max)) {
    std::ostringstream os;
    os << "phi grid (Omega, gamma): fixed beta must be in [0, " << phi_grid_gamma_max << ") (got " << beta
       << ")";
    throw Error(os.str());
  }
  std::ostringstream os;
  os.precision(10);
  os << "Omega,beta,gamma,phi_min_deg\n";
  for (int j = 0; j < n_gamma; ++j) {
    const double gamma = node(beta, phi_grid_gamma_max, j, n_gamma);
    for (int i = 0; i < n_omega; ++i) append_row(os, node(0.0, phi_grid_omega_max, i, n_omega), beta, gamma);
  }
  return os.str();
}

std::string phi_grid_omega_beta_csv(double gamma, int n_omega, int n_beta) {
  check_counts("phi grid (Omega, beta)", n_omega, n_beta, "n_beta");
  if (!(gamma >= 0.0 && gamma < 1.0)) {
    std::ostringstream os;
    os << "phi grid (Omega, beta): fixed gamma must be in [0, 1) (got " << gamma << ")";
    throw Error(os.str());
  }
  std::ostringstream os;
  os.precision(10);
  os << "Omega,beta,gamma,phi_min_deg\n";
  for (int j = 0; j < n_beta; ++j) {
    const double beta = node(0.0, gamma, j, n_beta);
    for (int i = 0; i < n_omega; ++i) append_row(os, node(0.0, phi_grid_omega_max, i, n_omega), beta, gamma);
  }
  return os.str();
}

void write_phi_grid_omega_gamma_csv(const std::string& path, double beta, int n_omega, int n_gamma) {
  write_text_file_atomically(path, phi_grid_omega_gamma_csv(beta, n_omega, n_gamma));
}

void write_phi_grid_omega_beta_csv(const std::string& path, double gamma, int n_omega, int n_beta) {
  write_text_file_atomically(path, phi_grid_omega_beta_csv(gamma, n_omega, n_beta));
}

}  // namespace cairn
