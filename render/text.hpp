#pragma once
// A small bitmap font (5x7 cells, ASCII letters, digits and the punctuation that
// labels need) for scale bars, time stamps and captions drawn into a picture.
#include <string>

#include "render/image.hpp"

namespace cairn::render {

// Width and height in pixels of `text` drawn at integer `scale` (one glyph cell is
// 6*scale wide including spacing, 7*scale tall). Unknown characters draw as '?'.
int text_width(const std::string& text, int scale);
inline int text_height(int scale) { return 7 * scale; }

// Draws `text` with its top-left corner at (x, y); pixels outside the picture are
// skipped. With `shadow`, a one-cell dark outline keeps it legible on any background.
void draw_text(Image& image, int x, int y, const std::string& text, Rgb colour, int scale,
               bool shadow = true);

// Axis-aligned filled rectangle, clipped to the picture.
void fill_rect(Image& image, int x0, int y0, int x1, int y1, Rgb colour);

}  // namespace cairn::render
