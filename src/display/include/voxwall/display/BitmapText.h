// voxwall/display/BitmapText.h — a 5x7 pixel font for the labels on wall.png / levels.png and
// the viewer's heads-up display, so that pictures explain themselves without a font library.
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
inline constexpr int kGlyphHeight = 7;

}  // namespace voxwall::display
