#pragma once
// Reading catalogue CSV files by column name, and writing CSV text. Errors name
// the file, the column and the row (1-based, header = row 1).
#include <optional>
#include <string>
#include <vector>

#include "analysis/csv_writer.hpp"

namespace cairn::stats {

struct CsvTable {
  std::string path;                       // for messages
  std::vector<std::string> header;
  std::vector<std::vector<std::string>> rows;  // every row has header.size() cells
};

// Parses comma-separated text with one header line. Lines starting with '#' and
// blank lines are skipped; cells may be double-quoted ("" inside quotes = ").
CsvTable parse_csv_text(const std::string& text, const std::string& path);
// FileError when the file cannot be read or is not a regular file (a FIFO would block).
CsvTable read_csv_file(const std::string& path);

// Column index by header name; throws FileError naming the file and the column.
std::size_t require_column(const CsvTable& table, const std::string& name);
std::optional<std::size_t> find_column(const CsvTable& table, const std::string& name);

// Cell as a number; throws FileError naming file, column and row when it is not one.
double cell_double(const CsvTable& table, std::size_t row, std::size_t column);
// Empty cell -> nullopt; otherwise as cell_double.
std::optional<double> cell_optional_double(const CsvTable& table, std::size_t row, std::size_t column);
long long cell_integer(const CsvTable& table, std::size_t row, std::size_t column);

// Writing: the one CSV writer (analysis/csv_writer.hpp); a cell is quoted only when
// it contains ',', '"', CR or LF.
using ::cairn::csv_escape;
using ::cairn::csv_line;
// Shortest text that reads back to the same double; NaN / nullopt -> empty cell.
std::string format_number(double value);
std::string format_number(const std::optional<double>& value);

}  // namespace cairn::stats
