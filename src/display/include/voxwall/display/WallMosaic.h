// voxwall/display/WallMosaic.h — the whole-wall pictures: wall.png (the tiles in place, bezels
// drawn) and levels.png (each tile tinted by its wavelet level with a legend, as the paper's
// Fig. 5(b)), scaled to at most maxWidth pixels.
#pragma once

#include <optional>

#include "voxwall/render/Image.h"
#include "voxwall/wall/Wall.h"

namespace voxwall::display {

using render::Image;
using render::Rgba8;

class WallMosaic {
  public:
    /// tileScale: the tiles' render scale (--scale); the mosaic shrinks further to fit maxWidth.
    WallMosaic(const wall::Wall& wall, double tileScale, int maxWidth = 4096);

    /// Places one rendered tile; level nullopt: the tile shows no data.
    void place(int col, int row, const Image& tile, std::optional<int> level);

    Image wallImage() const { return mWall; }
    /// With a legend of levels 0..maxLevel below the tiles.
    Image levelsImage(int maxLevel) const;
    /// Mosaic pixels per wall pixel.
    double factor() const { return mFactor; }

    /// The colour of level k in levels.png (0 = finest, red; then orange, yellow, ...).
    static Rgba8 levelColor(int level);

  private:
    struct Rect {
        int x, y, w, h;
    };
    Rect tileRect(int col, int row) const;

    const wall::Wall& mWallDesc;
    double mFactor;
    Image mWall, mLevels;
};

}  // namespace voxwall::display
