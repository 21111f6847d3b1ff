// End to end: the `cairn shape` subcommand's output, exit codes and range messages.
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "shapes/shapes.hpp"
#include "testing/run_binary.hpp"

namespace {

using cairn::testing::CommandResult;
using cairn::testing::run_cairn;

TEST(ShapeCommand, JsonMatchesTheLibrary) {
  const CommandResult r = run_cairn("shape --beta 0.2 --gamma 0.4 --omega 0.3 --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(r.out, cairn::format_ellipsoid_stress_json(cairn::ellipsoid_stress(0.2, 0.4, 0.3)));
}

TEST(ShapeCommand, UnsupportedIsNullNotNaN) {
  const CommandResult r = run_cairn("shape --beta 0 --gamma 0 --omega 1.2 --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(nlohmann::json::parse(r.out).at("phi_min_deg").is_null()) << r.out;
  EXPECT_EQ(r.out.find("nan"), std::string::npos) << r.out;
}

TEST(ShapeCommand, TextNamesEveryQuantity) {
  const CommandResult r = run_cairn("shape --beta 0.1 --gamma 0.3 --omega 0.2");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  for (const char* key : {"E_a", "E_b", "E_c", "sigma_a", "sigma_b", "sigma_c", "phi_min"}) {
    EXPECT_NE(r.out.find(key), std::string::npos) << key;
  }
}

TEST(ShapeCommand, OutOfRangeIsRejectedNamingTheRange) {
  for (const char* args : {"shape --beta 0.5 --gamma 0.3 --omega 0", "shape --beta 0 --gamma 1 --omega 0",
                           "shape --beta 0 --gamma 0.3 --omega -1", "shape --beta -0.1 --gamma 0.3 --omega 0"}) {
    const CommandResult r = run_cairn(args);
    EXPECT_NE(r.exit_code, 0) << args;
    EXPECT_NE(r.err.find("0 <= beta <= gamma < 1 and Omega >= 0"), std::string::npos) << args << ": " << r.err;
  }
}

}  // namespace
