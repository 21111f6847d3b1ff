#include "render/colour.hpp"

#include <algorithm>
#include <array>
#include <cmath>

namespace cairn::render {

Colour viridis(double t) {
  // matplotlib's viridis at t = 0, 1/8, ..., 1 (sRGB values).
  static constexpr std::array<std::array<float, 3>, 9> stops{{
      {0.267004f, 0.004874f, 0.329415f}, {0.278826f, 0.175490f, 0.483397f},
      {0.229739f, 0.322361f, 0.545706f}, {0.172719f, 0.448791f, 0.557885f},
      {0.127568f, 0.566949f, 0.550556f}, {0.157851f, 0.683765f, 0.501686f},
      {0.369214f, 0.788888f, 0.382914f}, {0.678489f, 0.863742f, 0.189503f},
      {0.993248f, 0.906157f, 0.143936f},
  }};
  if (!std::isfinite(t)) t = 0.0;
  const double u = std::clamp(t, 0.0, 1.0) * 8.0;
  const int k = std::min(7, static_cast<int>(u));
  const float w = static_cast<float>(u - k);
  const auto& a = stops[k];
  const auto& b = stops[k + 1];
  return {a[0] + w * (b[0] - a[0]), a[1] + w * (b[1] - a[1]), a[2] + w * (b[2] - a[2])};
}

namespace {

// SplitMix64 finaliser (Steele, Lea & Flood 2014): a bijective 64-bit mix.
std::uint64_t mix64(std::uint64_t x) {
  x += 0x9E3779B97F4A7C15ull;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
  return x ^ (x >> 31);
}

// HSV -> RGB (Smith 1978), h in [0, 1).
Colour hsv(double h, double s, double v) {
  const double h6 = 6.0 * (h - std::floor(h));
  const int sector = static_cast<int>(h6) % 6;
  const double f = h6 - std::floor(h6);
  const float p = static_cast<float>(v * (1 - s));
  const float q = static_cast<float>(v * (1 - s * f));
  const float t = static_cast<float>(v * (1 - s * (1 - f)));
  const float vv = static_cast<float>(v);
  switch (sector) {
    case 0: return {vv, t, p};
    case 1: return {q, vv, p};
    case 2: return {p, vv, t};
    case 3: return {p, q, vv};
    case 4: return {t, p, vv};
    default: return {vv, p, q};
  }
}

}  // namespace

Colour categorical(std::uint64_t key) {
  const std::uint64_t m = mix64(key);
  const double hue = static_cast<double>(m >> 40) / static_cast<double>(1ull << 24);
  const double sat = 0.55 + 0.35 * static_cast<double>((m >> 8) & 0xFF) / 255.0;
  const double val = 0.80 + 0.20 * static_cast<double>(m & 0xFF) / 255.0;
  return hsv(hue, sat, val);
}

}  // namespace cairn::render
