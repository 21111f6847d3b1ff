#pragma once
// Checks for numeric command-line values. CLI11's PositiveNumber / NonNegativeNumber let
// NaN through (NaN <= 0 is false) and accept inf; these refuse both, with one short line
// naming the value ("--length-unit-m: must be a finite number > 0, got 'nan'").
#include <cmath>
#include <string>

#include <CLI/CLI.hpp>

namespace cairn::cli {

namespace option_checks_detail {
inline bool read_double(const std::string& text, double& x) {
  try {
    std::size_t used = 0;
    x = std::stod(text, &used);
    return used == text.size();
  } catch (const std::exception&) {
    return false;
  }
}
}  // namespace option_checks_detail

// A finite number > 0.
inline CLI::Validator positive_finite() {
  return CLI::Validator(
      [](std::string& text) -> std::string {
        double x = 0.0;
        if (!option_checks_detail::read_double(text, x) || !std::isfinite(x) || !(x > 0.0))
          return "must be a finite number > 0, got '" + text + "'";
        return {};
      },
      "POSITIVE", "positive_finite");
}

// A finite number >= 0.
inline CLI::Validator non_negative_finite() {
  return CLI::Validator(
      [](std::string& text) -> std::string {
        double x = 0.0;
        if (!option_checks_detail::read_double(text, x) || !std::isfinite(x) || !(x >= 0.0))
          return "must be a finite number >= 0, got '" + text + "'";
        return {};
      },
      "NONNEGATIVE", "non_negative_finite");
}

}  // namespace cairn::cli
