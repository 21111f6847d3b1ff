// `cairn shape` with ranges: one CSV row per (beta, gamma, Omega), each row equal to the
// single call with those values; beta > gamma skipped; bad ranges refused with one line.
#include <algorithm>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "testing/csv_file.hpp"
#include "testing/run_binary.hpp"
#include "testing/temp_dir.hpp"

namespace fs = std::filesystem;
using cairn::testing::run_cairn;

namespace {

// The shared CSV splitter (tests/testing/csv_file.hpp) over text from standard output.
std::vector<std::vector<std::string>> csv_rows(const std::string& text, std::vector<std::string>& header) {
  std::istringstream in(text);
  std::vector<std::vector<std::string>> rows;
  std::string line;
  if (std::getline(in, line)) header = cairn::testing::split_csv_line(line);
  while (std::getline(in, line)) rows.push_back(cairn::testing::split_csv_line(line));
  return rows;
}

}  // namespace

TEST(ShapeRanges, EveryRowEqualsTheSingleCall) {
  const auto r = run_cairn("shape --beta 0:0.2:0.1 --gamma 0.2:0.4:0.2 --omega 0:0.5:0.25");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  std::vector<std::string> header;
  const auto rows = csv_rows(r.out, header);
  EXPECT_EQ(header, (std::vector<std::string>{"beta", "gamma", "Omega", "E_a", "E_b", "E_c", "sigma_a_sigma0",
                                              "sigma_b_sigma0", "sigma_c_sigma0", "phi_min_deg"}));
  ASSERT_EQ(rows.size(), 3u * 2u * 3u);
  // Order: beta outermost, Omega fastest; the nodes are the decimal values 0, 0.1, 0.2.
  EXPECT_EQ(rows[0][0], "0");
  EXPECT_EQ(rows[6][0], "0.1");
  EXPECT_EQ(rows[12][0], "0.2");
  EXPECT_EQ(rows[1][2], "0.25");
  EXPECT_EQ(rows[3][1], "0.4");
  const char* keys[] = {"E_a", "E_b", "E_c", "sigma_a", "sigma_b", "sigma_c", "phi_min_deg"};
  for (const auto& row : rows) {
    ASSERT_EQ(row.size(), 10u);
    const auto single = run_cairn("shape --beta " + row[0] + " --gamma " + row[1] + " --omega " + row[2] + " --json");
    ASSERT_EQ(single.exit_code, 0) << single.err;
    const auto j = nlohmann::json::parse(single.out);
    for (int k = 0; k < 7; ++k) {
      if (j.at(keys[k]).is_null()) {
        EXPECT_EQ(row[3 + k], "") << keys[k];
      } else {
        ASSERT_FALSE(row[3 + k].empty()) << keys[k];
        EXPECT_EQ(std::stod(row[3 + k]), j.at(keys[k]).get<double>()) << keys[k] << " at " << row[0] << "," << row[1]
                                                                      << "," << row[2];
      }
    }
  }
}

TEST(ShapeRanges, PairsWithBetaAboveGammaAreSkippedAndSaid) {
  const auto r = run_cairn("shape --beta 0:0.4:0.2 --gamma 0.2 --omega 0.1");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  std::vector<std::string> header;
  const auto rows = csv_rows(r.out, header);
  ASSERT_EQ(rows.size(), 2u);  // beta = 0 and 0.2; 0.4 > gamma
  EXPECT_EQ(rows[1][0], "0.2");
  EXPECT_NE(r.err.find("1 with beta > gamma skipped"), std::string::npos) << r.err;
}

TEST(ShapeRanges, CsvFileEqualsStandardOutput) {
  const cairn::testing::TempDir tmp("shape_ranges");
  const std::string args = "shape --beta 0.1 --gamma 0.1:0.5:0.2 --omega 0.3";
  const auto to_stdout = run_cairn(args);
  ASSERT_EQ(to_stdout.exit_code, 0) << to_stdout.err;
  const auto to_file = run_cairn(args + " --csv " + tmp.file("grid.csv"));
  ASSERT_EQ(to_file.exit_code, 0) << to_file.err;
  EXPECT_TRUE(to_file.out.empty());
  std::ifstream in(tmp.file("grid.csv"));
  std::ostringstream s;
  s << in.rdbuf();
  EXPECT_EQ(s.str(), to_stdout.out);
  // --csv with single values gives one row.
  const auto one = run_cairn("shape --beta 0.1 --gamma 0.3 --omega 0.3 --csv " + tmp.file("one.csv"));
  ASSERT_EQ(one.exit_code, 0) << one.err;
  EXPECT_EQ(cairn::testing::read_csv_file(tmp.file("one.csv")).rows.size(), 1u);
}

TEST(ShapeRanges, BadRangesAreRefusedWithOneLine) {
  for (const char* args : {"shape --beta 0:0.5 --gamma 0.5 --omega 0", "shape --beta 0:0.5:0 --gamma 0.5 --omega 0",
                           "shape --beta 0.5:0:0.1 --gamma 0.5 --omega 0", "shape --beta 0:x:0.1 --gamma 0.5 --omega 0",
                           "shape --beta 0:0.2:0.1 --gamma 0.5 --omega 0 --json",
                           "shape --beta 0.6:0.9:0.1 --gamma 0.5 --omega 0"}) {
    const auto r = run_cairn(args);
    EXPECT_NE(r.exit_code, 0) << args;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << args << ": " << r.err;
  }
  // Out of the ellipsoid's range inside a grid: the library's message.
  const auto r = run_cairn("shape --beta 0 --gamma 0.5:1.1:0.5 --omega 0");
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find("0 <= beta <= gamma < 1 and Omega >= 0"), std::string::npos) << r.err;
}
