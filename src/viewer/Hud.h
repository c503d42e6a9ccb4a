// Hud.h — the heads-up display pieces both viewers draw (private to the viewer module): text
// over a darkened box, one label per tile, sizes and read statistics as text and JSON.
#pragma once

#include <algorithm>
#include <cctype>
#include <optional>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "voxwall/display/BitmapText.h"
#include "voxwall/render/Image.h"
#include "voxwall/store/VolumeStore.h"

namespace voxwall::viewer::hud {

constexpr render::Rgba8 kText{235, 235, 235, 255};
constexpr render::Rgba8 kDim{150, 150, 160, 255};
constexpr render::Rgba8 kLoading{250, 200, 60, 255};
inline const char* kHelp =
    "DRAG: ROTATE  RIGHT-DRAG: PAN  WHEEL: ZOOM  T M O L H S R Q  CHANNELS: 1-9 C V B";

inline std::string upper(std::string s) {
    for (auto& c : s) c = char(std::toupper(static_cast<unsigned char>(c)));
    return s;
}

inline std::string megabytes(uint64_t bytes) {
    if (bytes < 1024 * 1024) return fmt::format("{:.1f} KB", double(bytes) / 1024.0);
    return fmt::format("{:.2f} MB", double(bytes) / (1024.0 * 1024.0));
}

inline nlohmann::json statsJson(const store::ReadStats& s) {
    return {{"bytesRead", s.bytesRead},
            {"bricksRead", s.bricksRead},
            {"bricksEmpty", s.bricksEmpty},
            {"cacheHits", s.cacheHits},
            {"cacheMisses", s.cacheMisses}};
}

/// Darkens a rectangle so that text stays readable over a bright volume.
inline void shade(render::Image& img, int x, int y, int w, int h) {
    for (int j = std::max(0, y); j < std::min(img.height, y + h); ++j)
        for (int i = std::max(0, x); i < std::min(img.width, x + w); ++i) {
            uint8_t* p = img.at(i, j);
            for (int c = 0; c < 3; ++c) p[c] = uint8_t(p[c] * 2 / 7);
        }
}

inline int lineHeight(int scale) {
    return (display::bitmapTextHeight() + 4) * scale;
}

/// A tile's refinement state as the HUD and the remote's /api/state show it: its label ("NO
/// DATA", "FALLBACK" while a finer level is to come, else "L<level>": a fallback that is the
/// finest the tile can have is its level, not a stand-in) and whether it is loading (still
/// refining, and the tile on the fallback or at the target may get a finer level).
struct TileState {
    std::string label;
    bool fallback = false;  ///< shows the fallback in place of a finer level to come
    bool loading = false;
};
inline TileState tileState(const std::optional<int>& level, bool fallback, bool finest,
                           bool refining, int target) {
    TileState s;
    s.fallback = level && fallback && !finest;
    s.label = !level       ? std::string("NO DATA")
              : s.fallback ? std::string("FALLBACK")
                           : fmt::format("L{}", *level);
    s.loading = refining && level && !finest && (fallback || *level <= target);
    return s;
}

/// A tile's label at its top-left corner (x, y), over a darkened box.
inline void tileLabel(render::Image& img, int x, int y, const std::string& label,
                      render::Rgba8 colour, int scale) {
    const int tw = display::bitmapTextWidth(label, scale);
    shade(img, x, y, tw + 6 * scale, lineHeight(scale) + 2 * scale);
    display::drawBitmapText(img, x + 3 * scale, y + 3 * scale, label, colour, scale);
}

/// The wall-wide box of lines at the top-left, drawn last, over the tile labels it covers.
inline void box(render::Image& img, const std::vector<std::string>& lines, int scale) {
    int w = 0;
    for (const auto& l : lines) w = std::max(w, display::bitmapTextWidth(l, scale));
    const int lh = lineHeight(scale);
    img.fillRect(0, 0, w + 8 * scale, int(lines.size()) * lh + 6 * scale, {16, 16, 20, 255});
    for (size_t i = 0; i < lines.size(); ++i)
        display::drawBitmapText(img, 4 * scale, 4 * scale + int(i) * lh, lines[i], kText, scale);
}

/// A square of `colour` in line `line` of box(), over its first characters (which a channel
/// line leaves blank for it).
inline void swatch(render::Image& img, size_t line, render::Rgba8 colour, int scale) {
    const int h = display::bitmapTextHeight(scale);
    const int x = 4 * scale + display::bitmapTextWidth(" ", scale);
    img.fillRect(x, 4 * scale + int(line) * lineHeight(scale), h, h, colour);
}

/// The window's picture: the wall (wallH rows; the level overlay's picture adds its legend
/// below them), and the help line in the strip below unless the legend is there.
inline render::Image window(const render::Image& picture, int wallH, int stripH, bool help) {
    render::Image img(picture.width, wallH + stripH, {0, 0, 0, 255});
    img.blit(picture, 0, 0);
    if (help) {
        const int sc = std::max(1, picture.width / 600);
        display::drawBitmapText(img, 4 * sc, wallH + (stripH - display::bitmapTextHeight(sc)) / 2,
                                kHelp, kDim, sc);
    }
    return img;
}

}  // namespace voxwall::viewer::hud
