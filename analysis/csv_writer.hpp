#pragma once
// The one CSV writer of the catalogue and report outputs (analysis/ and stats/):
// RFC 4180 quoting, a cell is quoted only when it holds ',', '"', CR or LF, with
// '"' doubled inside the quotes. Numbers are formatted by the caller (csv_number in
// analysis/catalogue_io.hpp, format_number in stats/csv_table.hpp).
#include <cstdint>
#include <string>
#include <vector>

namespace cairn {

std::string csv_escape(const std::string& cell);
// The cells, escaped, comma-separated, with a final newline.
std::string csv_line(const std::vector<std::string>& cells);

// Builds one line cell by cell: row << "name" << 1.5 << std::uint32_t{3}; doubles use
// csv_number (shortest round trip, empty when not finite).
class CsvRow {
 public:
  CsvRow& operator<<(const std::string& s) { return cell(s); }
  CsvRow& operator<<(const char* s) { return cell(s); }
  CsvRow& operator<<(double x);
  CsvRow& operator<<(int x) { return cell(std::to_string(x)); }
  CsvRow& operator<<(std::uint32_t x) { return cell(std::to_string(x)); }
  CsvRow& operator<<(std::uint64_t x) { return cell(std::to_string(x)); }
  std::string str() const { return line_ + "\n"; }  // the line with its newline

 private:
  CsvRow& cell(const std::string& s);
  std::string line_;
  bool first_ = true;
};

}  // namespace cairn
