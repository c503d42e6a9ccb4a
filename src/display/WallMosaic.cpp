// WallMosaic.cpp — tile placement in wall pixels, level tints, the legend.
#include "voxwall/display/WallMosaic.h"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>

#include "voxwall/display/BitmapText.h"

namespace voxwall::display {

using namespace voxwall::render;

namespace {
constexpr Rgba8 kBezel{58, 58, 62, 255};
constexpr Rgba8 kNotRendered{20, 20, 24, 255};
constexpr Rgba8 kNoData{90, 90, 90, 255};
constexpr Rgba8 kText{235, 235, 235, 255};
}  // namespace

Rgba8 WallMosaic::levelColor(int level) {
    static constexpr Rgba8 kColors[] = {
        {230, 40, 40, 255},  {245, 140, 30, 255}, {240, 220, 40, 255}, {80, 200, 60, 255},
        {40, 190, 210, 255}, {50, 90, 230, 255},  {150, 70, 220, 255}, {220, 80, 190, 255}};
    return kColors[size_t(std::clamp(level, 0, 7))];
}

WallMosaic::WallMosaic(const wall::Wall& wall, double tileScale, int maxWidth) : mWallDesc(wall) {
    const auto canvas = wall.canvasPx();
    mFactor = tileScale * std::min(1.0, maxWidth / (canvas[0] * tileScale));
    const int w = std::max(1, int(std::lround(canvas[0] * mFactor)));
    const int h = std::max(1, int(std::lround(canvas[1] * mFactor)));
    mWall = Image(w, h, kBezel);
    for (const auto& t : wall.tiles) {
        const Rect r = tileRect(t.col, t.row);
        mWall.fillRect(r.x, r.y, r.w, r.h, kNotRendered);
    }
    mLevels = mWall;
}

WallMosaic::Rect WallMosaic::tileRect(int col, int row) const {
    const auto px = mWallDesc.tileRectPx(mWallDesc.tile(col, row));
    // Round the edges, not the sizes, so neighbours without a bezel meet exactly.
    const int x0 = int(std::lround(px.x * mFactor)), y0 = int(std::lround(px.y * mFactor));
    const int x1 = int(std::lround(px.right() * mFactor)),
              y1 = int(std::lround(px.bottom() * mFactor));
    return {x0, y0, std::max(1, x1 - x0), std::max(1, y1 - y0)};
}

void WallMosaic::place(int col, int row, const Image& tile, std::optional<int> level) {
    const Rect r = tileRect(col, row);
    const Image small = tile.width == r.w && tile.height == r.h ? tile : tile.resized(r.w, r.h);
    mWall.blit(small, r.x, r.y);
    // Levels: the picture's brightness times the level colour, over a dim wash of that colour.
    Image tinted = small;
    const Rgba8 c = level ? levelColor(*level) : kNoData;
    for (size_t i = 0; i < tinted.rgba.size(); i += 4) {
        const double lum =
            (0.3 * small.rgba[i] + 0.59 * small.rgba[i + 1] + 0.11 * small.rgba[i + 2]) / 255.0;
        const double k = 0.35 + 0.65 * lum;
        for (size_t ch = 0; ch < 3; ++ch) tinted.rgba[i + ch] = uint8_t(std::lround(c[ch] * k));
    }
    const std::string label = level ? fmt::format("{}", *level) : "-";
    const int scale = std::max(1, std::min(r.w, r.h) / 24);
    const int tx = (r.w - bitmapTextWidth(label, scale)) / 2, ty = (r.h - kGlyphHeight * scale) / 2;
    drawBitmapText(tinted, tx + scale / 2 + 1, ty + scale / 2 + 1, label, {0, 0, 0, 255}, scale);
    drawBitmapText(tinted, tx, ty, label, kText, scale);
    mLevels.blit(tinted, r.x, r.y);
}

Image WallMosaic::levelsImage(int maxLevel) const {
    const int scale = std::max(1, mLevels.width / 600);
    const int row = (kGlyphHeight + 6) * scale;
    Image out(mLevels.width, mLevels.height + row * 2, {0, 0, 0, 255});
    out.blit(mLevels, 0, 0);
    int x = 4 * scale;
    const int y = mLevels.height + row / 2;
    drawBitmapText(out, x, y, "WAVELET LEVEL:", kText, scale);
    x += bitmapTextWidth("WAVELET LEVEL: ", scale) + 2 * scale;
    auto entry = [&](Rgba8 c, const std::string& text) {
        out.fillRect(x, y - scale, (kGlyphHeight + 2) * scale, (kGlyphHeight + 2) * scale, c);
        x += (kGlyphHeight + 5) * scale;
        drawBitmapText(out, x, y, text, kText, scale);
        x += bitmapTextWidth(text, scale) + 8 * scale;
    };
    for (int k = 0; k <= std::min(maxLevel, 7); ++k)
        entry(levelColor(k), fmt::format("{}{}", k, k == 0 ? " (FULL)" : ""));
    entry(kNoData, "NO DATA");
    return out;
}

}  // namespace voxwall::display
