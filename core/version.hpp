#pragma once
#include <string>

namespace cairn {
std::string version();     // e.g. "0.1.0"
std::string git_commit();  // short hash at configure time, or "unknown"
std::string version_line();  // "cairn 0.1.0 (commit abc123)"
}  // namespace cairn
