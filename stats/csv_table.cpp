#include "stats/csv_table.hpp"

#include <charconv>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "core/error.hpp"
#include "core/text.hpp"

namespace cairn::stats {

namespace {

std::vector<std::string> split_csv_line(const std::string& line, const std::string& path, std::size_t row) {
  std::vector<std::string> cells;
  std::string cell;
  bool quoted = false;
  for (std::size_t i = 0; i < line.size(); ++i) {
    const char c = line[i];
    if (quoted) {
      if (c == '"' && i + 1 < line.size() && line[i + 1] == '"') {
        cell += '"';
        ++i;
      } else if (c == '"') {
        quoted = false;
      } else {
        cell += c;
      }
    } else if (c == '"') {
      quoted = true;
    } else if (c == ',') {
      cells.push_back(cell);
      cell.clear();
    } else {
      cell += c;
    }
  }
  if (quoted) throw FileError(path, "row " + std::to_string(row), "unterminated quoted cell");
  cells.push_back(cell);
  return cells;
}

std::string where(const CsvTable& table, std::size_t row, std::size_t column) {
  return "row " + std::to_string(row + 2) + ", column '" + table.header[column] + "'";
}

}  // namespace

CsvTable parse_csv_text(const std::string& text, const std::string& path) {
  CsvTable table;
  table.path = path;
  std::istringstream in(text);
  std::string line;
  std::size_t line_number = 0;
  bool have_header = false;
  while (std::getline(in, line)) {
    ++line_number;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (trim(line).empty() || trim(line)[0] == '#') continue;
    auto cells = split_csv_line(line, path, line_number);
    for (auto& c : cells) c = trim(c);
    if (!have_header) {
      table.header = std::move(cells);
      have_header = true;
      continue;
    }
    if (cells.size() != table.header.size()) {
      throw FileError(path, "line " + std::to_string(line_number),
                      "has " + std::to_string(cells.size()) + " cells but the header has " +
                          std::to_string(table.header.size()));
    }
    table.rows.push_back(std::move(cells));
  }
  if (!have_header) throw FileError(path, "", "no header line");
  return table;
}

CsvTable read_csv_file(const std::string& path) {
  std::error_code ec;  // a FIFO or a device would block or never end: refused by name
  if (std::filesystem::exists(path, ec) && !std::filesystem::is_regular_file(path, ec))
    throw FileError(path, "", "not a regular file");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw FileError(path, "", "cannot open for reading");
  std::ostringstream text;
  text << in.rdbuf();
  return parse_csv_text(text.str(), path);
}

std::optional<std::size_t> find_column(const CsvTable& table, const std::string& name) {
  for (std::size_t i = 0; i < table.header.size(); ++i)
    if (table.header[i] == name) return i;
  return std::nullopt;
}

std::size_t require_column(const CsvTable& table, const std::string& name) {
  if (auto i = find_column(table, name)) return *i;
  throw FileError(table.path, "header", "required column '" + name + "' is missing");
}

std::optional<double> cell_optional_double(const CsvTable& table, std::size_t row, std::size_t column) {
  const std::string& s = table.rows.at(row).at(column);
  if (s.empty()) return std::nullopt;
  if (s == "nan" || s == "NaN") return std::nullopt;
  if (s == "inf" || s == "Inf") return HUGE_VAL;
  if (s == "-inf" || s == "-Inf") return -HUGE_VAL;
  double value = 0.0;
  const char* begin = s.data();
  const char* end = s.data() + s.size();
  if (*begin == '+') ++begin;
  const auto [ptr, ec] = std::from_chars(begin, end, value);
  if (ec != std::errc() || ptr != end)
    throw FileError(table.path, where(table, row, column), "'" + s + "' is not a number");
  return value;
}

double cell_double(const CsvTable& table, std::size_t row, std::size_t column) {
  auto v = cell_optional_double(table, row, column);
  if (!v) throw FileError(table.path, where(table, row, column), "empty cell where a number is required");
  return *v;
}

long long cell_integer(const CsvTable& table, std::size_t row, std::size_t column) {
  const double v = cell_double(table, row, column);
  if (v != std::floor(v) || std::abs(v) > 9.0e15)
    throw FileError(table.path, where(table, row, column),
                    "'" + table.rows[row][column] + "' is not an integer");
  return static_cast<long long>(v);
}

std::string format_number(double value) {
  if (std::isnan(value)) return "";
  if (std::isinf(value)) return value > 0 ? "inf" : "-inf";
  char buffer[64];
  const auto [ptr, ec] = std::to_chars(buffer, buffer + sizeof buffer, value);
  return std::string(buffer, ptr);
}

std::string format_number(const std::optional<double>& value) {
  return value ? format_number(*value) : std::string();
}

}  // namespace cairn::stats
