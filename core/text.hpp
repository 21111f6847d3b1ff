#pragma once
// Small text helpers shared by the libraries and the command line: one home for each.
#include <string>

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

}  // namespace cairn
