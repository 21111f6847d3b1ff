#pragma once
// Whole-file text helpers for tests: read, write, count and look for substrings.
#include <cstddef>
#include <filesystem>
#include <fstream>
#include <initializer_list>
#include <sstream>
#include <string>

#include <gtest/gtest.h>

namespace cairn::testing {

// The whole file; "" when it cannot be read.
inline std::string read_text(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// Writes `text` as the whole file (creating or truncating it); a test failure when it cannot.
inline void write_text(const std::filesystem::path& p, const std::string& text) {
  std::ofstream out(p, std::ios::binary);
  out << text;
  EXPECT_TRUE(out.good()) << "cannot write " << p;
}

// How many times `needle` stands in `text` (each search starts one character after the
// previous find, so overlapping occurrences count too).
inline std::size_t count_of(const std::string& text, const std::string& needle) {
  std::size_t n = 0;
  for (auto p = text.find(needle); p != std::string::npos; p = text.find(needle, p + 1)) ++n;
  return n;
}

// A test failure (naming the missing piece and showing `text`) for each needle not in `text`.
inline void expect_contains(const std::string& text, std::initializer_list<std::string> needles) {
  for (const std::string& n : needles) EXPECT_NE(text.find(n), std::string::npos) << "missing \"" << n << "\" in:\n" << text;
}

}  // namespace cairn::testing
