#pragma once
// Small text helpers shared by the libraries and the command line: one home for each.
#include <cstddef>
#include <string>
#include <utility>

#include "core/particles.hpp"

namespace cairn {

// Three comma-separated numbers "a,b,c" (options such as --reference-axis and --view),
// finite and not all zero. Throws Error "<what>: expected <expected>; got '<text>'" otherwise.
Vec3 parse_vec3(const std::string& text, const std::string& what,
                const std::string& expected = "three finite numbers a,b,c, not all zero");

// `s` without leading and trailing spaces, tabs and carriage returns.
std::string trim(const std::string& s);

// `s` with & < > " written as entities, for HTML and XML text and attribute values.
std::string escape_markup(const std::string& s);

// Throws FileError "<origin>: line L, column C: not valid UTF-8 ..." unless `text` is UTF-8.
// Call it before handing text to toml11: TOML must be UTF-8, and toml11 3.7 reads past its
// buffer when it reports a bad byte inside a string (its error path rewinds to an iterator
// of another buffer; found by fuzz/fuzz_scene).
void require_utf8(const std::string& text, const std::string& origin);

// The current time in UTC as ISO 8601, "2026-12-15T13:46:49Z" (provenance records).
std::string utc_now_text();

// The name of an enum value, looked up in that enum's one table of {value, name} pairs;
// "unknown" for a value the table lacks (an integer cast to the enum).
template <class E, std::size_t N>
const char* enum_name(E value, const std::pair<E, const char*> (&names)[N]) {
  for (const auto& [e, name] : names)
    if (e == value) return name;
  return "unknown";
}

// The same for a table of several names per value: entries with a member `value` and the
// name in member `name` ("unknown" for a value the table lacks).
template <class E, class Entry, std::size_t N>
const char* enum_name(E value, const Entry (&table)[N], const char* Entry::*name) {
  for (const Entry& e : table)
    if (e.value == value) return e.*name;
  return "unknown";
}

}  // namespace cairn
