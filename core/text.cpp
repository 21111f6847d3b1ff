#include "core/text.hpp"

#include <ctime>
#include <iomanip>
#include <sstream>
#include <stdexcept>
#include <vector>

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

std::string utc_now_text() {
  const std::time_t now = std::time(nullptr);
  std::tm utc{};
  gmtime_r(&now, &utc);
  std::ostringstream out;
  out << std::put_time(&utc, "%Y-%m-%dT%H:%M:%SZ");
  return out.str();
}

}  // namespace cairn
