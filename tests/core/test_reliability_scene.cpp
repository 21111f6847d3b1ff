// Reliability of the scene parser (issue 20): an integer literal past 64 bits (which
// toml11 saturates at INT64_MAX) is reported as out of range, never echoed as
// 9223372036854775807 nor accepted.
#include <string>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "core/error.hpp"
#include "core/scene.hpp"
#include "testing/scene_errors.hpp"

using namespace cairn;
using ::testing::HasSubstr;
using ::testing::Not;

namespace {

std::string error_of(const std::string& text) { return cairn::testing::scene_error_of(text, "huge.toml"); }

TEST(SceneReliability, IntegerBeyond64BitsIsOutOfRange) {
  for (const char* value : {"99999999999999999999", "-99999999999999999999", "9223372036854775807"}) {
    const std::string e = error_of("[run]\nt_end_s = 10.0\ndt_s = 1.0\n[cloud]\nn_particles = " + std::string(value) + "\n");
    EXPECT_THAT(e, HasSubstr("n_particles")) << value;
    EXPECT_THAT(e, HasSubstr("out of range")) << value;
    EXPECT_THAT(e, Not(HasSubstr("9223372036854775807"))) << value;
  }
  // A key whose range would take INT64_MAX: still refused, not silently saturated.
  const std::string seed = error_of("[run]\nt_end_s = 10.0\ndt_s = 1.0\nseed = 99999999999999999999\n");
  EXPECT_THAT(seed, HasSubstr("seed"));
  EXPECT_THAT(seed, HasSubstr("out of range"));
}

}  // namespace
