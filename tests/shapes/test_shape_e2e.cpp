// End to end: the `cairn shape` subcommand's output, exit codes and range messages.
#include <array>
#include <cstdio>
#include <string>

#include <sys/wait.h>

#include <gtest/gtest.h>

#include "shapes/shapes.hpp"

namespace {

struct CommandResult {
  int exit_code = -1;
  std::string out;  // stdout and stderr together
};

CommandResult run_cairn(const std::string& args) {
  const std::string cmd = std::string(CAIRN_BINARY) + " " + args + " 2>&1";
  CommandResult r;
  FILE* pipe = popen(cmd.c_str(), "r");
  if (pipe == nullptr) return r;
  std::array<char, 4096> buf{};
  std::size_t n = 0;
  while ((n = fread(buf.data(), 1, buf.size(), pipe)) > 0) r.out.append(buf.data(), n);
  const int status = pclose(pipe);
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

TEST(ShapeCommand, JsonMatchesTheLibrary) {
  const CommandResult r = run_cairn("shape --beta 0.2 --gamma 0.4 --omega 0.3 --json");
  ASSERT_EQ(r.exit_code, 0) << r.out;
  EXPECT_EQ(r.out, cairn::format_ellipsoid_stress_json(cairn::ellipsoid_stress(0.2, 0.4, 0.3)));
}

TEST(ShapeCommand, UnsupportedIsNullNotNaN) {
  const CommandResult r = run_cairn("shape --beta 0 --gamma 0 --omega 1.2 --json");
  ASSERT_EQ(r.exit_code, 0) << r.out;
  EXPECT_NE(r.out.find("\"phi_min_deg\": null"), std::string::npos) << r.out;
  EXPECT_EQ(r.out.find("nan"), std::string::npos) << r.out;
}

TEST(ShapeCommand, TextNamesEveryQuantity) {
  const CommandResult r = run_cairn("shape --beta 0.1 --gamma 0.3 --omega 0.2");
  ASSERT_EQ(r.exit_code, 0) << r.out;
  for (const char* key : {"E_a", "E_b", "E_c", "sigma_a", "sigma_b", "sigma_c", "phi_min"}) {
    EXPECT_NE(r.out.find(key), std::string::npos) << key;
  }
}

TEST(ShapeCommand, OutOfRangeIsRejectedNamingTheRange) {
  for (const char* args : {"shape --beta 0.5 --gamma 0.3 --omega 0", "shape --beta 0 --gamma 1 --omega 0",
                           "shape --beta 0 --gamma 0.3 --omega -1", "shape --beta -0.1 --gamma 0.3 --omega 0"}) {
    const CommandResult r = run_cairn(args);
    EXPECT_NE(r.exit_code, 0) << args;
    EXPECT_NE(r.out.find("0 <= beta <= gamma < 1 and Omega >= 0"), std::string::npos) << args << ": " << r.out;
  }
}

}  // namespace
