#include "core/file_checks.hpp"

#include <cstdio>
#include <fstream>

#include <sys/stat.h>

#include "core/error.hpp"

namespace cairn {

void require_regular_file(const std::string& path) {
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0) throw FileError(path, "", "no such file");
  if (S_ISDIR(st.st_mode)) throw FileError(path, "", "is a folder, not a file");
  if (!S_ISREG(st.st_mode))
    throw FileError(path, "", "is not a regular file (a FIFO, device or socket); refused so that reading it cannot block");
}

std::optional<double> available_memory_bytes() {
  std::ifstream in("/proc/meminfo");
  std::string key, unit;
  double kb = 0.0;
  while (in >> key >> kb) {
    std::getline(in, unit);
    if (key == "MemAvailable:") return kb * 1024.0;
  }
  return std::nullopt;
}

void require_fits_in_memory(const std::string& path, double bytes, const std::string& what) {
  const auto available = available_memory_bytes();
  if (!available || bytes <= *available) return;
  char buf[160];
  std::snprintf(buf, sizeof buf, "%s needs %.3g GB, more than the %.3g GB this machine has available", what.c_str(),
                bytes / 1e9, *available / 1e9);
  throw FileError(path, "", buf);
}

}  // namespace cairn
