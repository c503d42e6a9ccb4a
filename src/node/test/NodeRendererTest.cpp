// NodeRendererTest.cpp — a node's frames: the final picture equals WallRenderer's, the
// fallback while interacting, and levels that follow the target only when loaded.
#include "voxwall/node/NodeRenderer.h"

#include <gtest/gtest.h>

#include <chrono>
#include <cstdlib>
#include <thread>

#include "voxwall/render/TileBackend.h"
#include "voxwall/test/TestData.h"

using namespace voxwall;
using namespace voxwall::node;

namespace {

struct Fixture {
    test::TempDir dir;
    store::VolumeStore store;
    wall::Wall wall = test::gridWall(2, 2, 48, 32, 2);
    view::ViewParams view;
    NodeSetup setup;

    Fixture()
        : store((setenv("LP_NUM_THREADS", "1", 0), test::syntheticStore(dir, {64, 56, 48}, 3))) {
        view.rotateDeg = {20, 35, 0};
        setup.wall = wall;
        setup.plan.budget = 20000;  // small: the tiles need different levels
        setup.options.fallbackBudget = 3000;
        setup.options.loadThreads = 1;
        setup.tf = render::TransferFunction::preset("hot");
        setup.renderer = render::Renderer::Gl;
        for (size_t i = 0; i < wall.tiles.size(); ++i) setup.tiles.push_back(i);
    }
};

}  // namespace

TEST(NodeRenderer, PlainFrameEqualsWallRenderer) {
    Fixture f;
    std::vector<render::Image> want;
    std::vector<std::optional<int>> levels;
    {
        const auto backend =
            render::makeTileBackend(render::Renderer::Gl, render::volumeInfo(f.store.manifest()));
        render::WallRenderer wr(f.store, *backend, f.setup.tf);
        const auto plan = view::planWall(f.store.manifest(), f.wall, f.view, f.setup.plan);
        wr.render(plan, f.setup.options, [&](render::TileResult& r) {
            want.push_back(r.image.toImage());
            levels.push_back(r.level);
        });
    }
    NodeRenderer node(f.store, f.setup, render::GlPlatform::Auto);
    FrameState s;
    s.view = f.view;
    s.waitForLoads = true;
    const auto tiles = node.renderFrame(s);
    ASSERT_EQ(tiles.size(), want.size());
    for (size_t i = 0; i < tiles.size(); ++i) {
        EXPECT_EQ(tiles[i].level, levels[i]) << "tile " << i;
        EXPECT_FALSE(tiles[i].fallback);
        EXPECT_LE(test::maxDiff(tiles[i].image, want[i]), 1) << "tile " << i;
    }
}

TEST(NodeRenderer, InteractingShowsTheFallbackThenLevelsFollowTheTarget) {
    Fixture f;
    NodeRenderer node(f.store, f.setup, render::GlPlatform::Auto);
    const int fb = node.fallbackLevel();
    ASSERT_GE(fb, 2);
    FrameState s;
    s.view = f.view;
    s.interacting = true;
    s.targetLevel = fb;
    for (const auto& t : node.renderFrame(s)) {
        EXPECT_TRUE(t.fallback);
        EXPECT_EQ(t.level, fb);
    }
    // Still: the target steps from the fallback level down, once the node is ready.
    s.interacting = false;
    int frames = 0;
    while (true) {
        const auto tiles = node.renderFrame(s);
        for (const auto& t : tiles) {
            if (!t.level) continue;
            if (s.targetLevel >= fb) {
                EXPECT_TRUE(t.fallback);
            } else {
                EXPECT_FALSE(t.fallback);
                EXPECT_GE(*t.level, s.targetLevel);
            }
        }
        if (s.targetLevel <= node.finestLevel()) break;
        // Wait for the loads the way the front-end does (readiness), then step.
        for (int i = 0; i < 500 && !node.readyFor(s.targetLevel - 1); ++i)
            std::this_thread::sleep_for(std::chrono::milliseconds(10));
        ASSERT_TRUE(node.readyFor(s.targetLevel - 1));
        --s.targetLevel;
        ++frames;
    }
    EXPECT_EQ(frames, fb - node.finestLevel());
    EXPECT_LT(node.finestLevel(), fb);
}

TEST(NodeRenderer, MosaicTileSizeMatchesWallMosaic) {
    const auto wall = wall::Wall::preset("hiperwall");
    const auto [w, h] = mosaicTileSize(wall, 0.05, 4096, 3, 2);
    EXPECT_NEAR(w, 2560 * 0.05, 1);
    EXPECT_NEAR(h, 1600 * 0.05, 1);
}

TEST(NodeRenderer, TheSameStateReusesThePicturesAndTheCacheServesAReturn) {
    Fixture f;
    f.setup.cacheBytes = 64 << 20;
    f.setup.prefetch = false;
    NodeRenderer node(f.store, f.setup, render::GlPlatform::Auto);
    FrameState s;
    s.view = f.view;
    s.waitForLoads = true;
    const auto first = node.renderFrame(s);
    const auto again = node.renderFrame(s);
    ASSERT_EQ(first.size(), again.size());
    for (size_t i = 0; i < first.size(); ++i) {
        EXPECT_TRUE(first[i].image.rgba == again[i].image.rgba);
        EXPECT_EQ(again[i].renderMs, 0);  // reused, not drawn
    }
    const NodeStats one = node.stats();
    EXPECT_GT(one.refine.bytesRead, 0u);
    EXPECT_GT(one.cacheBytes, 0u);
    EXPECT_EQ(one.cacheLimit, uint64_t(64) << 20);
    // Move away (interacting) and come back to the same still view: every brick from the cache.
    s.interacting = true;
    s.view.rotateDeg.y += 40;
    node.renderFrame(s);
    s.interacting = false;
    s.view = f.view;
    const auto back = node.renderFrame(s);
    const NodeStats two = node.stats();
    EXPECT_EQ(two.refine.bytesRead, one.refine.bytesRead);
    EXPECT_GT(two.refine.cacheHits, one.refine.cacheHits);
    for (size_t i = 0; i < first.size(); ++i) {
        EXPECT_EQ(back[i].level, first[i].level);
        EXPECT_LE(test::maxDiff(back[i].image, first[i].image), 1);
    }
}
