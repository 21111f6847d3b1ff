#pragma once
// An 8-bit RGB picture and its PNG form (Debian's libpng).
#include <cstdint>
#include <string>
#include <vector>

namespace cairn::render {

struct Rgb {
  std::uint8_t r = 0, g = 0, b = 0;
  bool operator==(const Rgb&) const = default;
};

struct Image {
  int width = 0, height = 0;
  std::vector<std::uint8_t> rgb;   // row-major from the top-left, 3 bytes per pixel
  Rgb at(int x, int y) const;
  void set(int x, int y, Rgb c);   // ignores pixels outside the picture
};

Image make_image(int width, int height, Rgb fill);

// PNG bytes of the picture (8-bit RGB, no interlace, fixed compression: the same
// picture always gives the same bytes). Throws cairn::Error if libpng fails.
std::vector<std::uint8_t> encode_png(const Image& image);
// Writes atomically (core/atomic_file.hpp). Throws FileError.
void write_png(const std::string& path, const Image& image);
// Reads an 8-bit RGB or RGBA PNG (alpha dropped). Throws FileError.
Image read_png(const std::string& path);

// RFC 4648 base64 (for data: URIs).
std::string base64(const std::vector<std::uint8_t>& bytes);

}  // namespace cairn::render
