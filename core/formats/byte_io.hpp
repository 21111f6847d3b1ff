#pragma once
// Bounds-checked decoding of fixed-layout binary files with an explicit byte
// order (no host-struct casts), and the matching encoder for the writers.
// Every read past the end throws FileError naming the offset and the size needed.
#include <bit>
#include <cstdint>
#include <cstring>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "core/error.hpp"

namespace cairn::formats {

enum class ByteOrder { big, little };

inline const char* byte_order_name(ByteOrder order) {
  return order == ByteOrder::big ? "big-endian" : "little-endian";
}

// Decodes values from a byte buffer that holds a whole file.
class ByteReader {
 public:
  ByteReader(std::span<const std::uint8_t> bytes, std::string file)
      : bytes_(bytes), file_(std::move(file)) {}

  std::size_t size() const { return bytes_.size(); }
  const std::string& file() const { return file_; }

  // Bytes in [offset, size): zero when offset is at or past the end.
  std::size_t remaining(std::size_t offset) const {
    return offset < bytes_.size() ? bytes_.size() - offset : 0;
  }

  // Throws unless n bytes starting at offset are inside the file.
  void require(std::size_t offset, std::size_t n, const std::string& what) const {
    if (offset > bytes_.size() || n > bytes_.size() - offset)
      throw FileError(file_, "offset " + std::to_string(offset),
                      what + " needs " + std::to_string(n) + " bytes (file size at least " +
                          std::to_string(offset) + " + " + std::to_string(n) +
                          "), but the file has " + std::to_string(bytes_.size()) +
                          " bytes: truncated");
  }

  std::uint32_t u32(std::size_t off, ByteOrder order) const {
    require(off, 4, "a 32-bit word");
    return load<std::uint32_t>(off, order);
  }
  std::int32_t i32(std::size_t off, ByteOrder order) const {
    return static_cast<std::int32_t>(u32(off, order));
  }
  std::int16_t i16(std::size_t off, ByteOrder order) const {
    require(off, 2, "a 16-bit word");
    return static_cast<std::int16_t>(load<std::uint16_t>(off, order));
  }
  std::uint64_t u64(std::size_t off, ByteOrder order) const {
    require(off, 8, "a 64-bit word");
    return load<std::uint64_t>(off, order);
  }
  double f64(std::size_t off, ByteOrder order) const {
    return std::bit_cast<double>(u64(off, order));
  }
  float f32(std::size_t off, ByteOrder order) const {
    return std::bit_cast<float>(u32(off, order));
  }
  const std::uint8_t* data(std::size_t off, std::size_t n, const std::string& what) const {
    require(off, n, what);
    return bytes_.data() + off;
  }

 private:
  template <class U>
  U load(std::size_t off, ByteOrder order) const {
    U v = 0;
    for (std::size_t k = 0; k < sizeof(U); ++k) {
      const std::size_t shift = order == ByteOrder::big ? (sizeof(U) - 1 - k) : k;
      v |= static_cast<U>(static_cast<U>(bytes_[off + k]) << (8 * shift));
    }
    return v;
  }

  std::span<const std::uint8_t> bytes_;
  std::string file_;
};

// Appends values in a chosen byte order (used by the ss writer).
class ByteWriter {
 public:
  explicit ByteWriter(ByteOrder order) : order_(order) {}
  void u32(std::uint32_t v) { store(v); }
  void i32(std::int32_t v) { store(static_cast<std::uint32_t>(v)); }
  void u64(std::uint64_t v) { store(v); }
  void f64(double v) { store(std::bit_cast<std::uint64_t>(v)); }
  void f32(float v) { store(std::bit_cast<std::uint32_t>(v)); }
  const std::vector<std::uint8_t>& bytes() const { return bytes_; }
  std::vector<std::uint8_t>& bytes() { return bytes_; }

 private:
  template <class U>
  void store(U v) {
    for (std::size_t k = 0; k < sizeof(U); ++k) {
      const std::size_t shift = order_ == ByteOrder::big ? (sizeof(U) - 1 - k) : k;
      bytes_.push_back(static_cast<std::uint8_t>(v >> (8 * shift)));
    }
  }
  ByteOrder order_;
  std::vector<std::uint8_t> bytes_;
};

// Whole file into memory; throws FileError when it cannot be read.
std::vector<std::uint8_t> read_file_bytes(const std::string& path);

// n * record_size, or throws FileError when the product overflows.
std::uint64_t checked_product(std::uint64_t n, std::uint64_t record_size, const std::string& file,
                              const std::string& what);

// What matching a file's bytes against one format found: its layout, or (when the
// format's signature was seen or not) the reason none fits and the byte offset.
template <class Layout>
struct Detection {
  std::optional<Layout> layout;
  bool signature = false;
  std::string reason;
  std::uint64_t where = 0;
};

// The detection of a file too short to hold its format's header ("file has 9 bytes, fewer
// than the 16-byte ss header"), or nullopt when it is long enough.
template <class Layout>
std::optional<Detection<Layout>> shorter_than_header(std::uint64_t size, std::uint64_t header_bytes,
                                                     const std::string& format) {
  if (size >= header_bytes) return std::nullopt;
  Detection<Layout> d;
  d.reason = "file has " + std::to_string(size) + " bytes, fewer than the " + std::to_string(header_bytes) +
             "-byte " + format + " header";
  d.where = size;
  return d;
}

}  // namespace cairn::formats
