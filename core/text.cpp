#include "core/text.hpp"

#include <algorithm>
#include <ctime>
#include <iterator>
#include <iomanip>
#include <sstream>
#include <stdexcept>
#include <vector>

#include <toml.hpp>

#include "core/error.hpp"

namespace cairn {

Vec3 parse_vec3(const std::string& text, const std::string& what, const std::string& expected) {
  const auto refuse = [&] { return Error(what + ": expected " + expected + "; got '" + text + "'"); };
  std::stringstream ss(text);
  std::string item;
  std::vector<double> v;
  while (std::getline(ss, item, ',')) {
    try {
      std::size_t used = 0;
      v.push_back(std::stod(item, &used));
      if (used != item.size()) throw refuse();
    } catch (const std::logic_error&) {  // std::stod: not a number, or out of range
      throw refuse();
    }
  }
  if (v.size() != 3) throw refuse();
  const Vec3 d(v[0], v[1], v[2]);
  if (!d.allFinite() || !(d.norm() > 0.0)) throw refuse();
  return d;
}

std::string trim(const std::string& s) {
  const auto first = s.find_first_not_of(" \t\r");
  if (first == std::string::npos) return "";
  const auto last = s.find_last_not_of(" \t\r");
  return s.substr(first, last - first + 1);
}

std::string escape_markup(const std::string& s) {
  std::string out;
  out.reserve(s.size());
  for (const char c : s) {
    if (c == '&') out += "&amp;";
    else if (c == '<') out += "&lt;";
    else if (c == '>') out += "&gt;";
    else if (c == '"') out += "&quot;";
    else out += c;
  }
  return out;
}

void require_utf8(const std::string& text, const std::string& origin) {
  const std::ptrdiff_t bad = toml::detail::check_utf8_validity(text);  // -1: valid
  if (bad < 0) return;
  const auto end = text.begin() + bad;
  const auto line = 1 + std::count(text.begin(), end, '\n');
  const auto line_start = std::find(std::make_reverse_iterator(end), text.rend(), '\n').base();
  throw FileError(origin, "line " + std::to_string(line) + ", column " + std::to_string(1 + (end - line_start)),
                  "not valid UTF-8 (a TOML file must be UTF-8 text)");
}

std::string utc_now_text() {
  const std::time_t now = std::time(nullptr);
  std::tm utc{};
  gmtime_r(&now, &utc);
  std::ostringstream out;
  out << std::put_time(&utc, "%Y-%m-%dT%H:%M:%SZ");
  return out.str();
}

}  // namespace cairn
