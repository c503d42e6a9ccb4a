// voxwall/display/BitmapText.h — the 5x7 bitmap font, public for the viewer's
// heads-up display (labels on wall.png use the same glyphs).
#pragma once

#include <string_view>

#include "voxwall/render/Image.h"

namespace voxwall::display {

using render::Image;
using render::Rgba8;

/// Draws upper-case letters, digits and " -.:/%(),=x" with the top-left at (x, y), each font
/// pixel a scale x scale block; other characters draw as a box.
void drawBitmapText(Image& img, int x, int y, std::string_view text, Rgba8 color, int scale = 1);
int bitmapTextWidth(std::string_view text, int scale = 1);
int bitmapTextHeight(int scale = 1);

}  // namespace voxwall::display
