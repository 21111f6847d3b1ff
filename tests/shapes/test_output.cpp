// Output of the shape stage: `cairn shape` JSON/text and the Fig. 15 grid CSVs.
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "core/error.hpp"
#include "shapes/shapes.hpp"
#include "testing/csv_file.hpp"
#include "testing/temp_dir.hpp"

namespace {

// The JSON object's members in order: (key, value as JSON text).
std::vector<std::pair<std::string, std::string>> parse_flat_json(const std::string& s) {
  std::vector<std::pair<std::string, std::string>> kv;
  const auto j = nlohmann::ordered_json::parse(s);  // throws (test fails) when not JSON
  EXPECT_TRUE(j.is_object());
  for (const auto& [key, value] : j.items()) kv.emplace_back(key, value.dump());
  return kv;
}

TEST(ShapeOutput, JsonHasExactlyTheContractKeys) {
  const cairn::EllipsoidStress s = cairn::ellipsoid_stress(0.2, 0.4, 0.3);
  const auto kv = parse_flat_json(cairn::format_ellipsoid_stress_json(s));
  const std::vector<std::string> keys = {"E_a", "E_b", "E_c", "sigma_a", "sigma_b", "sigma_c", "phi_min_deg"};
  ASSERT_EQ(kv.size(), keys.size());
  for (std::size_t i = 0; i < keys.size(); ++i) EXPECT_EQ(kv[i].first, keys[i]);
  // Values round-trip at full precision.
  EXPECT_EQ(std::stod(kv[0].second), s.E_a);
  EXPECT_EQ(std::stod(kv[5].second), s.sigma_c);
  ASSERT_TRUE(s.phi_min_deg.has_value());
  EXPECT_EQ(std::stod(kv[6].second), *s.phi_min_deg);
}

TEST(ShapeOutput, JsonSaysNullWhenUnsupported) {
  const cairn::EllipsoidStress s = cairn::ellipsoid_stress(0.0, 0.0, 1.5);
  ASSERT_FALSE(s.phi_min_deg.has_value());
  const auto kv = parse_flat_json(cairn::format_ellipsoid_stress_json(s));
  EXPECT_EQ(kv.back().first, "phi_min_deg");
  EXPECT_EQ(kv.back().second, "null");
  const std::string text = cairn::format_ellipsoid_stress_text(0.0, 0.0, 1.5, s);
  EXPECT_NE(text.find("tensile"), std::string::npos);
  EXPECT_EQ(text.find("nan"), std::string::npos);
}

TEST(ShapeOutput, OmegaGammaGridMatchesPointwiseCalls) {
  const double beta = 0.1;
  const int n_omega = 6, n_gamma = 5;
  const std::string csv = cairn::phi_grid_omega_gamma_csv(beta, n_omega, n_gamma);
  std::istringstream in(csv);
  std::string line;
  std::getline(in, line);
  EXPECT_EQ(line, "Omega,beta,gamma,phi_min_deg");
  int rows = 0, empty = 0;
  while (std::getline(in, line)) {
    const auto f = cairn::testing::split_csv_line(line);
    ASSERT_EQ(f.size(), 4u) << line;
    const double Omega = std::stod(f[0]), b = std::stod(f[1]), gamma = std::stod(f[2]);
    EXPECT_EQ(b, beta);
    EXPECT_GE(gamma, beta);
    EXPECT_LE(gamma, cairn::phi_grid_gamma_max);
    EXPECT_GE(Omega, 0.0);
    EXPECT_LE(Omega, cairn::phi_grid_omega_max);
    const cairn::EllipsoidStress s = cairn::ellipsoid_stress(b, gamma, Omega);
    if (f[3].empty()) {
      EXPECT_FALSE(s.phi_min_deg.has_value()) << line;
      ++empty;
    } else {
      ASSERT_TRUE(s.phi_min_deg.has_value()) << line;
      EXPECT_NEAR(std::stod(f[3]), *s.phi_min_deg, 1e-8);  // printed with 10 significant digits
    }
    ++rows;
  }
  EXPECT_EQ(rows, n_omega * n_gamma);
  EXPECT_GT(empty, 0);  // Omega = 1 is beyond every non-spherical shape's limit
}

TEST(ShapeOutput, OmegaBetaGridFileIsWritten) {
  const cairn::testing::TempDir dir("test_shapes_grid");
  const std::string path = dir.file("phi_omega_beta.csv");
  cairn::write_phi_grid_omega_beta_csv(path, 0.3, 4, 3);
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  const std::string text = ss.str();
  EXPECT_EQ(text, cairn::phi_grid_omega_beta_csv(0.3, 4, 3));
  EXPECT_EQ(std::count(text.begin(), text.end(), '\n'), 1 + 4 * 3);
  EXPECT_THROW(cairn::phi_grid_omega_beta_csv(1.0, 4, 3), cairn::Error);
  EXPECT_THROW(cairn::phi_grid_omega_gamma_csv(0.1, 1, 3), cairn::Error);
}

}  // namespace
