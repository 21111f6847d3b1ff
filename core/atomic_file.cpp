#include "core/atomic_file.hpp"

#include <atomic>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <system_error>

#include <unistd.h>

#include "core/error.hpp"

namespace cairn {

namespace {
std::string temporary_name(const std::string& final_path) {
  static std::atomic<unsigned> counter{0};
  const std::filesystem::path p(final_path);
  const std::string name = "." + p.filename().string() + ".tmp." + std::to_string(::getpid()) + "." +
                           std::to_string(counter++);
  return (p.parent_path() / name).string();
}
}  // namespace

void write_file_atomically(const std::string& final_path,
                           const std::function<void(const std::string& tmp_path)>& write) {
  const std::string tmp = temporary_name(final_path);
  try {
    write(tmp);
  } catch (...) {
    std::error_code ignored;
    std::filesystem::remove(tmp, ignored);
    throw;
  }
  std::error_code ec;
  std::filesystem::rename(tmp, final_path, ec);
  if (ec) {
    std::filesystem::remove(tmp, ec);
    throw FileError(final_path, "", "cannot rename the temporary file into place: " + ec.message());
  }
}

void write_text_file_atomically(const std::string& final_path, const std::string& text) {
  write_file_atomically(final_path, [&](const std::string& tmp) {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) throw FileError(final_path, "", "cannot open for writing");
    out.write(text.data(), static_cast<std::streamsize>(text.size()));
    out.flush();
    if (!out) throw FileError(final_path, "", "write failed (disk full?)");
  });
}

}  // namespace cairn
