// RenderBoundsTest.cpp — the memory a frame's tiles take and the disk a camera path's frames
// take, counted from the wall, the scale and the first frame's size.
#include "voxwall/node/RenderBounds.h"

#include <gtest/gtest.h>

#include "voxwall/core/Error.h"

using namespace voxwall;
using namespace voxwall::node;

namespace {

std::string refusal(const std::function<void()>& f) {
    try {
        f();
    } catch (const Error& e) {
        return e.what();
    }
    return "";
}

}  // namespace

TEST(RenderBounds, FrameMemoryCountsTilePixelsTimesTiles) {
    const wall::Wall hiperwall = wall::Wall::preset("hiperwall");
    const FrameMemory m = frameMemory(hiperwall, 4, {});
    EXPECT_EQ(m.tiles, 50u);
    EXPECT_EQ(m.tileWidth, 10240);
    EXPECT_EQ(m.tileHeight, 6400);
    const uint64_t px = 10240ull * 6400ull;
    EXPECT_EQ(m.bytes, 50 * px * 8 + px * 48);  // every image twice, one tile's float buffers
    // --tiles: only those are drawn and held.
    EXPECT_EQ(frameMemory(hiperwall, 4, {{0, 0}, {1, 0}}).bytes, 2 * px * 8 + px * 48);
    // A preview scale rounds as the renderer does, at least one pixel.
    EXPECT_EQ(frameMemory(hiperwall, 1e-6, {}).tileWidth, 1);
}

TEST(RenderBounds, AFrameLargerThanMemoryIsOneLineNamingTheScale) {
    const wall::Wall hiperwall = wall::Wall::preset("hiperwall");
    const uint64_t need = frameMemory(hiperwall, 4, {}).bytes;
    EXPECT_EQ(refusal([&] { checkFrameMemory(hiperwall, 4, {}, need, "the physical memory"); }),
              "");
    const std::string e =
        refusal([&] { checkFrameMemory(hiperwall, 4, {}, need - 1, "what ulimit -v leaves"); });
    EXPECT_EQ(e,
              "`scale` 4: 50 tiles of 10240x6400 pixels (3.28 Gpx) of the hiperwall wall need "
              "about 29.4 GB to render and hold, more than the 29.4 GB this process may use "
              "(what ulimit -v leaves); use a smaller `scale` or fewer `tiles`");
    // This process may use something, and no more than the machine has.
    std::string why;
    const uint64_t usable = usableMemory(&why);
    EXPECT_GT(usable, 0u);
    EXPECT_FALSE(why.empty());
}

TEST(RenderBounds, CameraPathFramesMustFitTheDisk) {
    // 99999 more frames of 1 MB: 100 GB.
    EXPECT_EQ(refusal([] { checkFramesFitDisk("out/frames", 99999, 1000000, 200000000000); }), "");
    EXPECT_EQ(refusal([] { checkFramesFitDisk("out/frames", 99999, 1000000, 100000000000); }),
              "out/frames: the camera path's 99999 further frames need about 100.0 GB at 1000 kB "
              "a frame (the first one), more than the 100.0 GB free here");
    EXPECT_EQ(refusal([] { checkFramesFitDisk("out/frames", 0, 1000000, 0); }), "");
    EXPECT_GT(freeDiskBytes("."), 0u);
    EXPECT_THROW(freeDiskBytes("/nonexistent/folder"), IoError);
}
