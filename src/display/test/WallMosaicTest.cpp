// WallMosaicTest.cpp — tiles placed with their bezels, the level map's legend.
#include "voxwall/display/WallMosaic.h"

#include <gtest/gtest.h>

#include "voxwall/wall/Wall.h"

namespace voxwall::display::test {
namespace {

using namespace voxwall::render;

TEST(WallMosaic, PlacesTilesWithBezelsAndFitsWidth) {
    wall::Wall w = wall::Wall::preset("hiperwall");
    WallMosaic m(w, 0.5);
    EXPECT_LE(m.wallImage().width, 4096);
    const Image tile(w.tileWidthPx / 2, w.tileHeightPx / 2, {255, 0, 0, 255});
    m.place(0, 0, tile, 0);
    const Image img = m.wallImage();
    EXPECT_EQ(img.at(2, 2)[0], 255);
    const auto r = w.tileRectPx(w.tile(1, 0));
    // Between tile (0,0) and (1,0) lies the bezel, not red.
    const int bezelX = int((r.x - 2) * m.factor());
    EXPECT_NE(img.at(bezelX, 2)[0], 255);
    const Image levels = m.levelsImage(3);
    EXPECT_GT(levels.height, img.height);  // the legend
}

}  // namespace
}  // namespace voxwall::display::test
