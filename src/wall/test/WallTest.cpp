// Wall: presets, geometry (tile rectangles, bezels, canvas) and the JSON round trip.
#include "voxwall/wall/Wall.h"

#include <gtest/gtest.h>

#include "voxwall/core/Error.h"

using namespace voxwall;
using namespace voxwall::wall;

TEST(Wall, HiperwallPresetIsThePapersWall) {
    const Wall w = Wall::preset("hiperwall");
    EXPECT_EQ(w.columns, 10);
    EXPECT_EQ(w.rows, 5);
    EXPECT_EQ(w.tileWidthPx, 2560);
    EXPECT_EQ(w.tileHeightPx, 1600);
    EXPECT_EQ(w.tiles.size(), 50u);
    ASSERT_EQ(w.nodes.size(), 25u);
    for (int n = 0; n < 25; ++n) {
        const auto ts = w.tilesOfNode(n);
        ASSERT_EQ(ts.size(), 2u);
        // Each node drives two horizontal neighbours, displays 0 and 1.
        EXPECT_EQ(w.tiles[ts[0]].row, w.tiles[ts[1]].row);
        EXPECT_EQ(w.tiles[ts[0]].col + 1, w.tiles[ts[1]].col);
        EXPECT_EQ(w.tiles[ts[0]].display, 0);
        EXPECT_EQ(w.tiles[ts[1]].display, 1);
    }
    EXPECT_EQ(w.pixelCount(), int64_t(25600) * 8000);  // the paper's 25,600 x 8,000
    // Square pixels of 0.2505 mm; the mullions add hidden pixels to the canvas.
    EXPECT_NEAR(w.pitchX(), 0.0002505, 1e-9);
    EXPECT_NEAR(w.pitchY(), 0.0002505, 1e-9);
    const auto px = w.canvasPx();
    EXPECT_NEAR(px[0], 25600 + 9 * 2 * 0.0248 / 0.0002505, 1e-6);
    EXPECT_NEAR(px[1], 8000 + 4 * 2 * 0.0248 / 0.0002505, 1e-6);
}

TEST(Wall, DesktopPresetIsOneTile) {
    const Wall w = Wall::preset("desktop");
    ASSERT_EQ(w.tiles.size(), 1u);
    EXPECT_EQ(w.tileWidthPx, 1920);
    EXPECT_EQ(w.tileHeightPx, 1080);
    EXPECT_EQ(w.nodes.at(0).host, "localhost");
    EXPECT_THROW(Wall::preset("nope"), ValueError);
}

TEST(Wall, PresetsEqualTheShippedWallFiles) {
    for (const auto& name : Wall::presetNames()) {
        const Wall file = Wall::load(std::string(VOXWALL_SOURCE_DIR) + "/walls/" + name + ".json");
        EXPECT_EQ(file.toJson(), Wall::preset(name).toJson()) << name;
    }
}

TEST(Wall, JsonRoundTrip) {
    for (const char* f : {"hiperwall.json", "desktop.json", "example-irregular.json"}) {
        const Wall w = Wall::load(std::string(VOXWALL_SOURCE_DIR) + "/walls/" + f);
        const Wall again = Wall::fromJson(w.toJson(), "again");
        EXPECT_EQ(again.toJson(), w.toJson()) << f;
    }
}

TEST(Wall, TileRectanglesIncludeMullions) {
    nlohmann::json j = {
        {"layout", {{"columns", 3}, {"rows", 2}}},
        {"resolution", {{"width", 100}, {"height", 50}}},
        {"dimensions",
         {{"tile_width", 1.0},
          {"tile_height", 0.5},
          {"tile_borders", {{"left", 0.01}, {"right", 0.02}, {"top", 0.03}, {"bottom", 0.04}}}}},
        {"tiles_per_node", 3}};
    const Wall w = Wall::fromJson(j, "test");
    EXPECT_EQ(w.nodes.size(), 2u);
    const Rect r = w.tileRect(w.tile(2, 1));
    EXPECT_DOUBLE_EQ(r.x, 2 * 1.03);
    EXPECT_DOUBLE_EQ(r.y, 0.57);
    const Rect c = w.canvas();
    EXPECT_DOUBLE_EQ(c.width, 3 + 2 * 0.03);
    EXPECT_DOUBLE_EQ(c.height, 1 + 0.07);
    const Rect p = w.tileRectPx(w.tile(1, 0));
    EXPECT_NEAR(p.x, 103, 1e-9);  // 3 cm mullion = 3 pixels of 1 cm
    EXPECT_DOUBLE_EQ(p.width, 100);
    EXPECT_THROW(w.tile(3, 0), ValueError);
}

TEST(Wall, MissingDimensionsMeanQuarterMillimetrePixels) {
    const Wall w = Wall::fromJson({{"layout", {{"columns", 1}, {"rows", 1}}},
                                   {"resolution", {{"width", 1000}, {"height", 400}}}},
                                  "x.json");
    EXPECT_DOUBLE_EQ(w.tileWidthM, 0.25);
    EXPECT_DOUBLE_EQ(w.tileHeightM, 0.1);
    EXPECT_EQ(w.name, "x");
}

TEST(Wall, ResolveTakesPresetOrFile) {
    EXPECT_EQ(Wall::resolve("hiperwall").name, "hiperwall");
    EXPECT_EQ(Wall::resolve(std::string(VOXWALL_SOURCE_DIR) + "/walls/example-irregular.json")
                  .tiles.size(),
              2u);
    try {
        Wall::resolve("no-such-wall");
        FAIL();
    } catch (const ValueError& e) {
        EXPECT_NE(std::string(e.what()).find("neither a preset"), std::string::npos);
    }
}
