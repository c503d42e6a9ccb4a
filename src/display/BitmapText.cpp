// BitmapText.cpp — forwards to the private BitmapFont.
#include "voxwall/display/BitmapText.h"

#include "BitmapFont.h"

namespace voxwall::display {

using namespace voxwall::render;

void drawBitmapText(Image& img, int x, int y, std::string_view text, Rgba8 color, int scale) {
    drawText(img, x, y, text, color, scale);
}
int bitmapTextWidth(std::string_view text, int scale) {
    return textWidth(text, scale);
}
int bitmapTextHeight(int scale) {
    return kGlyphHeight * scale;
}

}  // namespace voxwall::display
