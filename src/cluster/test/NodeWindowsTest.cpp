// NodeWindowsTest.cpp — a node's tile windows on an Xvfb of their own: --windowed puts each
// where its tile sits on the wall, scaled; fullscreen covers the tile's monitor; a monitor the
// display lacks is a RuntimeError naming it; a GL node's pictures reach its windows in-GPU.
#include "../NodeWindows.h"

#include <epoxy/gl.h>

#include <GLFW/glfw3.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>

#include "voxwall/core/Error.h"
#include "voxwall/node/TileBackends.h"
#include "voxwall/render/TileBackend.h"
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

// The node's path with a GL backend made for windows (NodeConfig::windows): each tile's picture
// goes from the backend's render target into its window without a readback, and the window
// shows the pixels the picture reads back as.
TEST_F(NodeWindowsTest, GlPicturesAreDrawnIntoTheWindowsWithoutAReadback) {
    const auto wall = test::gridWall(2, 1, 64, 48, 2);
    const Vec3i dims{16, 16, 16};
    auto backend = node::makeTileBackend(render::Renderer::Gl,
                                         {dims, glm::dvec3(1.0), SampleType::UInt8, {0, 255}},
                                         render::GlPlatform::Auto, /*windows=*/true);
    backend->setTransferFunction(
        render::TransferFunction("ramp", {{0.0, 1, 0.5, 0.2, 0.0}, {1.0, 0.2, 0.6, 1, 0.2}}));
    render::LevelData d;
    d.box = {{0, 0, 0}, dims};
    d.samples.resize(size_t(dims.product()));
    for (size_t i = 0; i < d.samples.size(); ++i) d.samples[i] = std::byte((i * 37) % 256);
    auto volume = backend->upload(std::move(d));
    glm::dmat4 faceOn(1.0);  // object x, y in [0,1] fill the tile
    faceOn[0][0] = faceOn[1][1] = 2;
    faceOn[2][2] = -2;
    faceOn[3] = glm::dvec4(-1, -1, 1, 1);
    std::vector<node::TileFrame> frames;
    for (int col = 0; col < 2; ++col) {
        backend->begin(64, 48);
        if (col == 1) backend->draw(*volume, faceOn, render::RenderParams{});  // tile 0: empty
        node::TileFrame f;
        f.col = col;
        f.picture = backend->picture();
        frames.push_back(f);
    }
    const std::array<float, 3> background{0.1f, 0.3f, 0.5f};
    node::WindowOptions o;
    o.enabled = o.windowed = true;
    NodeWindows w(wall, {0, 1}, o);
    const auto before = render::readbacks();
    w.draw(frames, background);
    EXPECT_EQ(render::readbacks().count, before.count) << "the windows read the pictures back";
    for (size_t k = 0; k < 2; ++k) {
        glfwMakeContextCurrent(w.handles()[k]);
        glFinish();
        render::Image shown(64, 48);
        glBindFramebuffer(GL_READ_FRAMEBUFFER, 0);
        glReadBuffer(GL_BACK);
        glPixelStorei(GL_PACK_ALIGNMENT, 1);
        glReadPixels(0, 0, 64, 48, GL_RGBA, GL_UNSIGNED_BYTE, shown.rgba.data());
        const render::Image expected = frames[k].picture->image(background);
        int worst = 0;
        for (int y = 0; y < 48; ++y)  // the window's rows go bottom-up
            for (int x = 0; x < 64; ++x)
                for (int c = 0; c < 3; ++c)
                    worst =
                        std::max(worst, std::abs(shown.at(x, 47 - y)[c] - expected.at(x, y)[c]));
        EXPECT_LE(worst, 1) << "tile " << k;
        if (k == 0) {
            EXPECT_EQ(expected.at(3, 3)[2], uint8_t(std::lround(0.5f * 255)));
        }
    }
    w.swap();
    backend->makeCurrent();
    frames.clear();
    volume.reset();
}
