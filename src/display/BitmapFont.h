// BitmapFont.h (private) — a 5x7 pixel font for labels on wall.png / levels.png, so that the
// images explain themselves without a font library.
#pragma once

#include <string_view>

#include "voxwall/render/Image.h"

namespace voxwall::display {

using render::Image;
using render::Rgba8;

/// Draws text (upper-case letters, digits, " -.:/%(),=x") with its top-left at (x, y), each
/// font pixel a `scale` x `scale` block. Unknown characters draw as a box.
void drawText(Image& img, int x, int y, std::string_view text, Rgba8 color, int scale = 1);
/// Width in pixels of drawText's output.
int textWidth(std::string_view text, int scale = 1);
inline constexpr int kGlyphHeight = 7;

}  // namespace voxwall::display
