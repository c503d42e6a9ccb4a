// TileAssignmentTest.cpp — nodes to ranks: by host, by order, spread with a warning.
#include "voxwall/node/TileAssignment.h"

#include <gtest/gtest.h>

#include <set>

#include "voxwall/test/TestData.h"

using namespace voxwall;
using namespace voxwall::node;

namespace {
std::set<size_t> all(const TileAssignment& a) {
    std::set<size_t> s;
    for (const auto& w : a.tiles)
        for (size_t i : w) EXPECT_TRUE(s.insert(i).second) << "tile " << i << " drawn twice";
    return s;
}
}  // namespace

TEST(TileAssignment, OneRankPerNodeInRankOrderOnOneMachine) {
    const auto wall = test::gridWall(4, 2, 32, 20, 2);  // 4 nodes, 2 tiles each
    const auto a = assignTiles(wall, {"vm", "vm", "vm", "vm"});
    EXPECT_TRUE(a.warning.empty());
    EXPECT_FALSE(a.byHost);
    ASSERT_EQ(a.tiles.size(), 4u);
    for (int w = 0; w < 4; ++w) EXPECT_EQ(a.tiles[size_t(w)], wall.tilesOfNode(w));
    EXPECT_EQ(all(a).size(), 8u);
}

TEST(TileAssignment, RanksFindTheirNodeByHost) {
    const auto wall = test::gridWall(4, 2, 32, 20, 2);
    const auto a = assignTiles(wall, {"node02", "node00", "node03", "node01"});
    EXPECT_TRUE(a.byHost);
    EXPECT_EQ(a.tiles[0], wall.tilesOfNode(2));
    EXPECT_EQ(a.tiles[1], wall.tilesOfNode(0));
    EXPECT_EQ(a.tiles[2], wall.tilesOfNode(3));
    EXPECT_EQ(a.tiles[3], wall.tilesOfNode(1));
}

TEST(TileAssignment, OtherRankCountsSpreadTheTilesWithAWarning) {
    const auto wall = test::gridWall(10, 5, 32, 20, 2);  // 25 nodes, like the hiperwall
    for (size_t workers : {1u, 2u, 4u, 8u, 60u}) {
        const auto a = assignTiles(wall, std::vector<std::string>(workers, "vm"));
        EXPECT_FALSE(a.warning.empty());
        EXPECT_NE(a.warning.find("25 nodes"), std::string::npos) << a.warning;
        EXPECT_EQ(all(a).size(), 50u);
        size_t lo = SIZE_MAX, hi = 0;
        for (const auto& w : a.tiles) {
            lo = std::min(lo, w.size());
            hi = std::max(hi, w.size());
        }
        EXPECT_LE(hi - lo, 1u) << workers << " workers";  // balanced
    }
    // Two workers: whole nodes, in order.
    const auto two = assignTiles(wall, {"vm", "vm"});
    EXPECT_EQ(two.tiles[0].size(), 25u);
    EXPECT_EQ(two.tiles[0][0], wall.tilesOfNode(0)[0]);
}

TEST(TileAssignment, AllTilesToOneProcess) {
    const auto wall = test::gridWall(3, 2, 32, 20, 2);
    EXPECT_EQ(all(assignAllTiles(wall)).size(), 6u);
}
