#include "core/formats/byte_io.hpp"

#include <filesystem>
#include <fstream>
#include <limits>

#include "core/file_checks.hpp"

namespace cairn::formats {

std::vector<std::uint8_t> read_file_bytes(const std::string& path) {
  require_regular_file(path);  // a FIFO would block
  std::error_code ec;
  const auto size = std::filesystem::file_size(path, ec);
  if (!ec) require_fits_in_memory(path, static_cast<double>(size), "reading the whole file (" + std::to_string(size) + " bytes)");
  std::ifstream in(path, std::ios::binary | std::ios::ate);
  if (!in) throw FileError(path, "", "cannot open for reading");
  const std::streamoff end = in.tellg();
  if (end < 0) throw FileError(path, "", "cannot determine the file size");
  std::vector<std::uint8_t> bytes(static_cast<std::size_t>(end));
  in.seekg(0);
  if (!bytes.empty() && !in.read(reinterpret_cast<char*>(bytes.data()), end))
    throw FileError(path, "", "read failed after " + std::to_string(in.gcount()) + " of " +
                                  std::to_string(end) + " bytes");
  return bytes;
}

std::uint64_t checked_product(std::uint64_t n, std::uint64_t record_size, const std::string& file,
                              const std::string& what) {
  if (record_size != 0 && n > std::numeric_limits<std::uint64_t>::max() / record_size)
    throw FileError(file, "", what + ": " + std::to_string(n) + " records of " +
                                  std::to_string(record_size) + " bytes overflow 64 bits");
  return n * record_size;
}

}  // namespace cairn::formats
