// Wall validation: every invalid wall file fails with a FormatError that names the file and says
// what is wrong.
#include "voxwall/wall/Wall.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "voxwall/core/Error.h"

using namespace voxwall;
using namespace voxwall::wall;
using nlohmann::json;

namespace {

json twoByOne() {
    return json::parse(R"({
      "layout": {"columns": 2, "rows": 1},
      "resolution": {"width": 100, "height": 100},
      "dimensions": {"tile_width": 1.0, "tile_height": 1.0},
      "nodes": [{"host": "a", "tiles": [{"column": 0, "row": 0}]},
                {"host": "b", "tiles": [{"column": 1, "row": 0}]}]
    })");
}

/// The FormatError message for j, or "" if it is accepted.
std::string errorOf(const json& j) {
    try {
        Wall::fromJson(j, "bad.json");
    } catch (const FormatError& e) {
        return e.what();
    }
    return "";
}

void expectError(const json& j, const std::string& part) {
    const std::string msg = errorOf(j);
    EXPECT_NE(msg.find("bad.json: "), std::string::npos) << msg;
    EXPECT_NE(msg.find(part), std::string::npos) << "expected '" << part << "' in: " << msg;
}

}  // namespace

TEST(WallValidation, BaseIsValid) {
    EXPECT_EQ(errorOf(twoByOne()), "");
}

TEST(WallValidation, TileOnNoNode) {
    json j = twoByOne();
    j["nodes"][1]["tiles"][0] = {{"column", 0}, {"row", 0}, {"display", 1}};
    j["nodes"][1]["host"] = "a2";
    expectError(j, "on two nodes");
    j = twoByOne();
    j["nodes"].erase(1);
    expectError(j, "tile (1,0) is on no node");
}

TEST(WallValidation, TileOutsideLayout) {
    json j = twoByOne();
    j["nodes"][1]["tiles"].push_back({{"column", 2}, {"row", 0}});
    expectError(j, "tile (2,0) is outside the 2x1 layout");
}

TEST(WallValidation, OverlappingTiles) {
    json j = twoByOne();
    j["nodes"][0]["tiles"][0]["position"] = {0.0, 0.0};
    j["nodes"][1]["tiles"][0]["position"] = {0.5, 0.2};
    expectError(j, "tiles (0,0) and (1,0) overlap");
    j["nodes"][1]["tiles"][0]["position"] = {1.0, 0.2};  // touching is fine
    EXPECT_EQ(errorOf(j), "");
}

TEST(WallValidation, BadSizes) {
    json j = twoByOne();
    j["layout"]["columns"] = 0;
    expectError(j, "'layout.columns' must be an integer in [1, 1000] (got 0)");
    j = twoByOne();
    j["resolution"]["height"] = -5;
    expectError(j, "'resolution.height'");
    j = twoByOne();
    j["resolution"]["width"] = 1.5;
    expectError(j, "'resolution.width'");
    j = twoByOne();
    j["dimensions"]["tile_width"] = 0;
    expectError(j, "'dimensions.tile_width' must be a positive length");
    j = twoByOne();
    j["dimensions"]["tile_borders"] = {{"left", -0.01}};
    expectError(j, "'dimensions.tile_borders.left' must be a non-negative length");
    j = twoByOne();
    j.erase("layout");
    expectError(j, "'layout' is missing");
}

TEST(WallValidation, NodeProblems) {
    json j = twoByOne();
    j["nodes"][0]["host"] = "";
    expectError(j, "'nodes[0].host' must be a non-empty string");
    j = twoByOne();
    j["nodes"][0]["tiles"].push_back({{"column", 1}, {"row", 0}, {"display", 0}});
    j["nodes"][1]["tiles"] = json::array();
    expectError(j, "drives display 0 twice");
    j = twoByOne();
    j["nodes"][0]["tiles"].push_back({{"column", 1}, {"row", 0}});
    j["nodes"][1]["tiles"] = json::array();
    expectError(j, "node 'b' drives no tile");
    j = twoByOne();
    j["tiles_per_node"] = 2;
    expectError(j, "either 'nodes' or 'tiles_per_node'");
}

TEST(WallValidation, UnknownKeysAreTypos) {
    json j = twoByOne();
    j["colums"] = 3;
    expectError(j, "unknown key 'colums'");
    j = twoByOne();
    j["nodes"][0]["tiles"][0]["col"] = 0;
    expectError(j, "unknown key 'nodes[0].tiles[0].col'");
}

TEST(WallValidation, FilesFailWithTheirName) {
    const auto dir = std::filesystem::temp_directory_path() / "voxwall-wall-validation";
    std::filesystem::create_directories(dir);
    const auto bad = dir / "broken.json";
    std::ofstream(bad) << "{ \"layout\": ";
    try {
        Wall::load(bad);
        FAIL();
    } catch (const FormatError& e) {
        EXPECT_NE(std::string(e.what()).find("broken.json: not valid JSON"), std::string::npos)
            << e.what();
    }
    EXPECT_THROW(Wall::load(dir / "missing.json"), IoError);
    std::filesystem::remove_all(dir);
}
