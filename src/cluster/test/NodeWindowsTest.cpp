// NodeWindowsTest.cpp — a node's tile windows on an Xvfb of their own: --windowed puts each
// where its tile sits on the wall, scaled; fullscreen covers the tile's monitor; a monitor the
// display lacks is a RuntimeError naming it.
#include "../NodeWindows.h"

#include <GLFW/glfw3.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>

#include "voxwall/core/Error.h"
#include "voxwall/test/TestData.h"
#include "voxwall/test/XvfbServer.h"

using namespace voxwall;
using namespace voxwall::cluster;

namespace {

class NodeWindowsTest : public ::testing::Test {
  protected:
    void SetUp() override {
        ASSERT_FALSE(mX.display().empty()) << "Xvfb did not start (is it installed?)";
        ::setenv("DISPLAY", mX.display().c_str(), 1);
    }
    void TearDown() override { ::unsetenv("DISPLAY"); }
    test::XvfbServer mX;
};

}  // namespace

TEST_F(NodeWindowsTest, WindowedTilesSitWhereTheyAreOnTheWall) {
    const auto wall = test::gridWall(3, 2, 200, 100, 2);
    node::WindowOptions o;
    o.enabled = o.windowed = true;
    o.scale = 0.5;
    NodeWindows w(wall, {1, 2}, o);  // node 0 drives tiles 0 and 1; draw tiles 1 and 2 here
    ASSERT_EQ(w.handles().size(), 2u);
    for (size_t k = 0; k < 2; ++k) {
        const auto& t = wall.tiles[k + 1];
        const auto px = wall.tileRectPx(t);
        int x = -1, y = -1, ww = 0, wh = 0;
        glfwGetWindowPos(w.handles()[k], &x, &y);
        glfwGetWindowSize(w.handles()[k], &ww, &wh);
        EXPECT_EQ(x, int(std::lround(px.x * 0.5))) << "tile " << t.col << "," << t.row;
        EXPECT_EQ(y, int(std::lround(px.y * 0.5)));
        EXPECT_EQ(ww, int(std::lround(px.right() * 0.5)) - x);
        EXPECT_EQ(wh, int(std::lround(px.bottom() * 0.5)) - y);
    }
    // Drawing and swapping frames of any size works (each picture is scaled to its window).
    node::TileFrame f;
    f.col = 1;
    f.row = 0;
    f.image = render::Image(37, 19, {200, 10, 10, 255});
    w.draw({f});
    w.swap();
}

TEST_F(NodeWindowsTest, FullscreenCoversTheMonitorAndAMissingOneIsAnError) {
    auto wall = test::gridWall(2, 1, 200, 100, 2);  // one node, tiles on displays 0 and 1
    node::WindowOptions o;
    o.enabled = true;
    {
        NodeWindows w(wall, {0}, o);
        int ww = 0, wh = 0;
        glfwGetWindowSize(w.handles()[0], &ww, &wh);
        EXPECT_EQ(ww, 1024);  // Xvfb's screen
        EXPECT_EQ(wh, 768);
    }
    try {
        NodeWindows w(wall, {0, 1}, o);
        ADD_FAILURE() << "a fullscreen window on monitor 1 of a one-monitor display";
    } catch (const RuntimeError& e) {
        EXPECT_NE(std::string(e.what()).find("monitor 1"), std::string::npos) << e.what();
    }
}
