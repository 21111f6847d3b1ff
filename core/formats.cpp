// First version: Cairn HDF5 only. Foreign readers (issue 8) extend this file.
#include "core/formats.hpp"

#include <algorithm>
#include <filesystem>
#include <regex>

#include "core/error.hpp"

namespace cairn {

LoadedSnapshot load_snapshot_any(const std::string& path, const LoadOptions&) {
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) throw FileError(path, "", "no such file");
  if (!is_cairn_snapshot(path))
    throw FileError(path, "", "unrecognised snapshot format (tried: Cairn HDF5)");
  LoadedSnapshot out;
  out.snapshot = read_snapshot(path);
  out.format = "cairn-hdf5";
  out.variant = "v1";
  return out;
}

std::vector<std::string> list_snapshot_series(const std::string& dir) {
  static const std::regex cairn_name(R"(snap_(\d+)\.h5)");
  std::vector<std::pair<unsigned long long, std::string>> found;
  std::error_code ec;
  for (const auto& entry : std::filesystem::directory_iterator(dir, ec)) {
    if (!entry.is_regular_file()) continue;
    const std::string name = entry.path().filename().string();
    std::smatch m;
    if (std::regex_match(name, m, cairn_name)) found.emplace_back(std::stoull(m[1]), entry.path().string());
  }
  if (ec) throw FileError(dir, "", "cannot list folder: " + ec.message());
  std::sort(found.begin(), found.end());
  std::vector<std::string> out;
  for (auto& [_, p] : found) out.push_back(p);
  return out;
}

}  // namespace cairn
