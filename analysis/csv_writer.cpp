#include "analysis/csv_writer.hpp"

#include "analysis/catalogue_io.hpp"

namespace cairn {

std::string csv_escape(const std::string& cell) {
  if (cell.find_first_of(",\"\r\n") == std::string::npos) return cell;
  std::string out = "\"";
  for (char c : cell) {
    if (c == '"') out += '"';
    out += c;
  }
  return out + "\"";
}

std::string csv_line(const std::vector<std::string>& cells) {
  CsvRow row;
  for (const std::string& c : cells) row << c;
  return row.str();
}

CsvRow& CsvRow::operator<<(double x) { return cell(csv_number(x)); }

CsvRow& CsvRow::cell(const std::string& s) {
  if (!first_) line_ += ",";
  line_ += csv_escape(s);
  first_ = false;
  return *this;
}

}  // namespace cairn
