#pragma once
// A plain CSV reader for tests, independent of stats/csv_table and of the writers
// under test: header names -> cells, quote-aware ("" inside quotes = ").
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "testing/text_file.hpp"

namespace cairn::testing {

inline std::vector<std::string> split_csv_line(const std::string& line) {
  std::vector<std::string> cells;
  std::string cell;
  bool quoted = false;
  for (std::size_t i = 0; i < line.size(); ++i) {
    const char c = line[i];
    if (quoted && c == '"' && i + 1 < line.size() && line[i + 1] == '"') {
      cell += '"';
      ++i;
    } else if (c == '"') {
      quoted = !quoted;
    } else if (c == ',' && !quoted) {
      cells.push_back(cell);
      cell.clear();
    } else {
      cell += c;
    }
  }
  cells.push_back(cell);
  return cells;
}

struct CsvFile {
  std::vector<std::string> header;
  std::vector<std::vector<std::string>> rows;
  // Index of a column; a test failure (and 0) when there is none.
  std::size_t col(const std::string& name) const {
    for (std::size_t i = 0; i < header.size(); ++i)
      if (header[i] == name) return i;
    ADD_FAILURE() << "no column " << name;
    return 0;
  }
  // The rows whose `column` holds exactly `value`.
  std::vector<std::vector<std::string>> where(const std::string& column, const std::string& value) const {
    std::vector<std::vector<std::string>> out;
    for (const auto& r : rows)
      if (r[col(column)] == value) out.push_back(r);
    return out;
  }
};

// Header line and rows; a missing header, or a row with another cell count than the header,
// is a test failure.
inline CsvFile read_csv_file(const std::filesystem::path& p) {
  EXPECT_TRUE(std::filesystem::exists(p)) << p;
  std::stringstream in(read_text(p));
  CsvFile t;
  std::string line;
  std::getline(in, line);
  EXPECT_FALSE(line.empty()) << p << ": no header line";
  t.header = split_csv_line(line);
  while (std::getline(in, line)) {
    t.rows.push_back(split_csv_line(line));
    EXPECT_EQ(t.rows.back().size(), t.header.size()) << p << ": " << line;
  }
  return t;
}

}  // namespace cairn::testing
