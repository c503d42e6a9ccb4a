// TilePictureTest.cpp — a tile's picture left where its backend drew it: a GL picture in a
// window that shares the backend's objects shows the offscreen pixels with no readback; a
// picture's downscaled image reads back only the downscaled pixels and matches the CPU's
// toImage().resized(); a held picture is not drawn over by the next tile; a CPU picture in a
// window is its image (one upload).
#include <epoxy/gl.h>

#include <gtest/gtest.h>

#include <cstdlib>
#include <optional>

#include "voxwall/display/GlfwWindow.h"
#include "voxwall/display/ImagePresenter.h"
#include "voxwall/node/TileBackends.h"
#include "voxwall/render/TileBackend.h"
#include "voxwall/test/RenderTestUtil.h"
#include "voxwall/test/XvfbServer.h"

namespace voxwall::display::test {
namespace {

using namespace voxwall::render;
using namespace voxwall::render::test;

constexpr Vec3i kDims{24, 20, 16};
constexpr std::array<float, 3> kBackground{0.2f, 0.4f, 0.6f};

VolumeInfo info() {
    return {kDims, glm::dvec3(1.0), SampleType::UInt8, {0, 255}};
}

/// A volume with structure in x and y, and a TF whose colour and opacity vary with the value:
/// pictures with gradients and partly transparent pixels (the background shows through).
void setUp(TileBackend& backend, std::unique_ptr<TileVolume>& volume) {
    backend.setTransferFunction(
        TransferFunction("ramp", {{0.0, 1, 0.5, 0.2, 0.0}, {1.0, 0.2, 0.6, 1, 0.3}}));
    LevelData d;
    d.box = {{0, 0, 0}, kDims};
    d.samples = makeVolume(
        kDims, [](auto x, auto y, auto z) { return uint8_t((x * 11 + y * 7 + z * 3) % 256); });
    volume = backend.upload(std::move(d));
}

std::shared_ptr<const TilePicture> draw(TileBackend& backend, const TileVolume& volume, int w,
                                        int h) {
    backend.begin(w, h);
    backend.draw(volume, faceOn(), RenderParams{});
    return backend.picture();
}

/// The current window's back buffer, rows top-down.
Image readWindow(int w, int h) {
    glFinish();
    Image raw(w, h), out(w, h);
    glBindFramebuffer(GL_READ_FRAMEBUFFER, 0);
    glReadBuffer(GL_BACK);
    glPixelStorei(GL_PACK_ALIGNMENT, 1);
    glReadPixels(0, 0, w, h, GL_RGBA, GL_UNSIGNED_BYTE, raw.rgba.data());
    for (int y = 0; y < h; ++y) std::copy_n(raw.at(0, h - 1 - y), size_t(w) * 4, out.at(0, y));
    for (size_t i = 3; i < out.rgba.size(); i += 4) out.rgba[i] = 255;  // the window's alpha
    return out;
}

class TilePictureWindow : public ::testing::Test {
  protected:
    void SetUp() override {
        ASSERT_FALSE(mX.display().empty()) << "Xvfb did not start (is it installed?)";
        ::setenv("DISPLAY", mX.display().c_str(), 1);
    }
    void TearDown() override {
        context();  // back to the shared headless context for the other tests
        ::unsetenv("DISPLAY");
    }
    voxwall::test::XvfbServer mX;
};

}  // namespace

TEST_F(TilePictureWindow, GlPictureIsDrawnInAWindowWithoutAReadback) {
    auto backend = node::makeTileBackend(Renderer::Gl, info(), GlPlatform::Auto, /*windows=*/true);
    ASSERT_NE(backend->description().find("GLFW window"), std::string::npos)
        << backend->description();
    std::unique_ptr<TileVolume> volume;
    setUp(*backend, volume);
    const auto picture = draw(*backend, *volume, 64, 48);
    const Image offscreen = backend->read().toImage(kBackground);
    {
        WindowPlacement place;
        place.share = true;
        GlfwWindow window(64, 48, "voxwall test: tile window", place);
        std::optional<ImagePresenter> shared(std::in_place);
        ImagePresenter& presenter = *shared;
        const Readbacks before = readbacks();
        presenter.present(*picture, kBackground, 64, 48);
        glFinish();
        EXPECT_EQ(readbacks().count, before.count) << "presenting read the picture back";
        const Image shown = readWindow(64, 48);
        EXPECT_LE(voxwall::test::maxDiff(shown, offscreen), 1);
        // Over black (a blit) and scaled to another window size (area-averaged in-GPU).
        presenter.present(*picture, {0, 0, 0}, 64, 48);
        const Image black = readWindow(64, 48);
        backend->makeCurrent();
        const Image offscreenBlack = backend->read().toImage();
        window.makeCurrent();
        EXPECT_LE(voxwall::test::maxDiff(black, offscreenBlack), 1);
        presenter.present(*picture, kBackground, 32, 24);
        Image half = readWindow(64, 48);
        Image corner(32, 24);  // the bottom-left 32x24 of the window: rows 24..47 top-down
        for (int y = 0; y < 24; ++y) std::copy_n(half.at(0, 24 + y), 32 * 4, corner.at(0, y));
        EXPECT_LE(voxwall::test::maxDiff(corner, offscreen.resized(32, 24)), 1);
        EXPECT_EQ(readbacks().count, before.count + 1);  // the test's own read() only
        // The picture is not trivial: transparent (background) and lit pixels.
        EXPECT_NE(offscreen.at(0, 0)[2], offscreen.at(63, 47)[2]);

        // A window that does not share: the picture is read back once and uploaded.
        WindowPlacement alone;
        GlfwWindow other(64, 48, "voxwall test: another window", alone);
        std::optional<ImagePresenter> otherPresenter(std::in_place);
        const Readbacks before2 = readbacks();
        otherPresenter->present(*picture, kBackground, 64, 48);
        EXPECT_EQ(readbacks().count, before2.count + 1);
        EXPECT_LE(voxwall::test::maxDiff(readWindow(64, 48), offscreen), 1);
        otherPresenter.reset();  // each presenter's GL objects go in its own context
        window.makeCurrent();
        shared.reset();
    }
    backend->makeCurrent();
    volume.reset();
}

TEST_F(TilePictureWindow, CpuPictureInAWindowIsItsImage) {
    auto backend = node::makeTileBackend(Renderer::Cpu, info(), GlPlatform::Auto, /*windows=*/true);
    std::unique_ptr<TileVolume> volume;
    setUp(*backend, volume);
    const auto picture = draw(*backend, *volume, 40, 30);
    WindowPlacement place;
    place.share = true;
    GlfwWindow window(40, 30, "voxwall test: cpu tile window", place);
    ImagePresenter presenter;
    const Readbacks before = readbacks();
    presenter.present(*picture, kBackground, 40, 30);
    EXPECT_EQ(readbacks().count, before.count);
    EXPECT_EQ(voxwall::test::maxDiff(readWindow(40, 30), backend->read().toImage(kBackground)), 0);
}

TEST(TilePicture, GlImageReadsBackOnlyTheDownscaledPixels) {
    context();
    auto backend = node::makeTileBackend(Renderer::Gl, info());
    std::unique_ptr<TileVolume> volume;
    setUp(*backend, volume);
    const auto picture = draw(*backend, *volume, 96, 72);
    const Image full = backend->read().toImage(kBackground);
    for (auto [w, h] :
         {std::pair{96, 72}, std::pair{24, 18}, std::pair{23, 17}, std::pair{7, 50}}) {
        const Readbacks before = readbacks();
        const Image small = picture->image(kBackground, w, h);
        const Readbacks after = readbacks();
        EXPECT_EQ(after.count, before.count + 1) << w << "x" << h;
        EXPECT_EQ(after.bytes - before.bytes, uint64_t(w) * uint64_t(h) * 4) << w << "x" << h;
        EXPECT_LE(voxwall::test::maxDiff(small, full.resized(w, h)), 1) << w << "x" << h;
        // The same again (a wall at rest sends it every frame): no second readback.
        EXPECT_EQ(picture->image(kBackground, w, h).rgba, small.rgba);
        EXPECT_EQ(readbacks().count, after.count);
    }
}

TEST(TilePicture, AHeldPictureIsNotDrawnOverAndBothBackendsAgree) {
    context();
    for (Renderer r : {Renderer::Gl, Renderer::Cpu}) {
        auto backend = node::makeTileBackend(r, info());
        std::unique_ptr<TileVolume> volume;
        setUp(*backend, volume);
        const auto first = draw(*backend, *volume, 32, 24);
        const FloatImage before = first->read();
        backend->begin(32, 24);  // the next tile: nothing drawn, transparent
        const auto second = backend->picture();
        EXPECT_EQ(first->read().rgba, before.rgba) << rendererName(r);
        for (float v : second->read().rgba) ASSERT_EQ(v, 0.0f) << rendererName(r);
        EXPECT_EQ(second->image(kBackground).at(5, 5)[0], uint8_t(std::lround(0.2f * 255)));
        EXPECT_GT(before.at(16, 12)[3], 0.05f) << rendererName(r);
    }
}

}  // namespace voxwall::display::test
