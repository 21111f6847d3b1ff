// core/text.hpp: parse_vec3 (the a,b,c text of --reference-axis and --view), trim, escape_markup.
#include <gtest/gtest.h>

#include "core/error.hpp"
#include "core/text.hpp"
#include "testing/errors.hpp"

using namespace cairn;

namespace {

std::string error_of(const std::string& text) {
  return cairn::testing::error_of<Error>([&] { parse_vec3(text, "--axis"); });
}

}  // namespace

TEST(VectorText, ReadsThreeNumbersAsWritten) {
  EXPECT_EQ(parse_vec3("0,0,1", "--axis"), Vec3(0, 0, 1));
  EXPECT_EQ(parse_vec3("1.5,-2e3,0.25", "--axis"), Vec3(1.5, -2e3, 0.25));  // not normalised
}

TEST(VectorText, RefusesAnythingButThreeFiniteNumbersNotAllZero) {
  for (const char* bad : {"", "1,2", "1,2,3,4", "1,x,3", "1,2,3m", "0,0,0", "inf,0,0", "nan,1,1", "1e999,0,0"})
    EXPECT_EQ(error_of(bad), std::string("--axis: expected three finite numbers a,b,c, not all zero; got '") + bad + "'")
        << bad;
  try {
    parse_vec3("top", "--view", "pole, equator or a,b,c");
    ADD_FAILURE() << "no error";
  } catch (const Error& e) {
    EXPECT_STREQ(e.what(), "--view: expected pole, equator or a,b,c; got 'top'");
  }
}

TEST(Text, TrimRemovesSpacesTabsAndCarriageReturnsAtBothEnds) {
  EXPECT_EQ(trim(" \t a b \r"), "a b");
  EXPECT_EQ(trim("x"), "x");
  EXPECT_EQ(trim(" \t\r "), "");
  EXPECT_EQ(trim(""), "");
  EXPECT_EQ(trim("\na\n"), "\na\n");  // newlines are the caller's (line splitting)
}

TEST(Text, EscapeMarkupWritesTheFourEntities) {
  EXPECT_EQ(escape_markup(R"(a<b & "c">d)"), "a&lt;b &amp; &quot;c&quot;&gt;d");
  EXPECT_EQ(escape_markup("plain 'text'"), "plain 'text'");
  EXPECT_EQ(escape_markup("&amp;"), "&amp;amp;");  // escaping is not idempotent: done once, at output
}

TEST(Text, RequireUtf8NamesTheLineAndColumnOfTheFirstBadByte) {
  EXPECT_NO_THROW(require_utf8("a = 'caf\xc3\xa9'\n# \xe2\x86\x92 \xf0\x9f\x8c\x8d\n", "s.toml"));  // 2-, 3-, 4-byte forms
  const auto refused = [](const std::string& text) {
    return cairn::testing::error_of<FileError>([&] { require_utf8(text, "s.toml"); });
  };
  EXPECT_EQ(refused("a = 1\nb = 'x\xffy'\n"), "s.toml: line 2, column 7: not valid UTF-8 (a TOML file must be UTF-8 text)");
  EXPECT_EQ(refused("\xc3"), "s.toml: line 1, column 1: not valid UTF-8 (a TOML file must be UTF-8 text)");  // cut short
  EXPECT_EQ(refused("x\n\n\xc0\xaf"), "s.toml: line 3, column 1: not valid UTF-8 (a TOML file must be UTF-8 text)");  // overlong
}
