#pragma once
// Colour maps: a perceptually uniform sequential map for quantities (speed, spin,
// catalogue columns) and a categorical colour for an identity (an aggregate).
#include <cstdint>

namespace cairn::render {

struct Colour {
  float r = 0, g = 0, b = 0;   // linear-ish display values in [0, 1]
};

// Viridis (van der Walt & Smith, matplotlib 2.0), sampled at 9 stops and
// interpolated linearly; t is clamped to [0, 1].
Colour viridis(double t);

// A saturated colour that depends only on `key` (e.g. an aggregate's smallest
// particle id): hue from a 64-bit mix of the key, so it is the same in every run
// and every frame for the same body.
Colour categorical(std::uint64_t key);

// Neutral grey for particles outside any drawn category (loose particles).
inline constexpr Colour kLooseGrey{0.55f, 0.55f, 0.58f};

}  // namespace cairn::render
