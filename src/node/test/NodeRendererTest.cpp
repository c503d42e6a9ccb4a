// NodeRendererTest.cpp — a node's frames: a plain render's frame (planned levels, seamless
// tiles, level 1 like level 0, corrupt bricks), the CPU backend, the fallback while interacting,
// and levels that follow the target only when loaded.
#include "voxwall/node/NodeRenderer.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <climits>
#include <cstdlib>
#include <fstream>
#include <thread>

#include "voxwall/core/Error.h"
#include "voxwall/render/TileBackend.h"
#include "voxwall/store/LevelReader.h"
#include "voxwall/test/RenderTestUtil.h"
#include "voxwall/test/TestData.h"

using namespace voxwall;
using namespace voxwall::node;

namespace {

struct Fixture {
    test::TempDir dir;
    store::VolumeStore store;
    wall::Wall wall = test::gridWall(2, 2, 48, 32, 2);
    view::ViewParams view;
    Job job;
    NodeConfig config;

    Fixture()
        : store((setenv("LP_NUM_THREADS", "1", 0), test::syntheticStore(dir, {64, 56, 48}, 3))) {
        view.rotateDeg = {20, 35, 0};
        job.wall = wall;
        job.plan.budget = 20000;  // small: the tiles need different levels
        job.fallbackBudget = 3000;
        config.loadThreads = 1;
        job.tf = render::TransferFunction::preset("hot");
        config.renderer = render::Renderer::Gl;
        for (size_t i = 0; i < wall.tiles.size(); ++i) config.tiles.push_back(i);
    }
    /// A frame of the fixture's view that waits for its loads (every tile at its level).
    FrameState settled() const {
        FrameState s;
        s.view = view;
        s.waitForLoads = true;
        return s;
    }
};

}  // namespace

// A plain render's frame: every tile at the level the plan gives it, its texture the plan's box
// widened by one voxel of that level (what the single-process `voxwall render` always drew).
TEST(NodeRenderer, PlainFrameShowsEveryTileAtItsPlannedLevel) {
    Fixture f;
    const auto plan = view::planWall(f.store.manifest(), f.wall, f.view, f.job.plan);
    NodeRenderer node(f.store, f.job, f.config);
    EXPECT_EQ(node.renderer(), render::Renderer::Gl);
    FrameState s = f.settled();
    const auto tiles = node.renderFrame(s);
    ASSERT_EQ(tiles.size(), plan.tiles.size());
    for (size_t i = 0; i < tiles.size(); ++i) {
        const auto& tp = plan.tiles[i];
        EXPECT_EQ(tiles[i].level, tp.level) << "tile " << i;
        EXPECT_FALSE(tiles[i].fallback);
        if (!tp.box) continue;
        EXPECT_EQ(tiles[i].box, store::widenBox(*tp.box, *tp.level, f.store.manifest().dims));
    }
}

// The CPU backend draws the same frame from the same loads: the same levels and boxes, and a
// picture close to GL's.
TEST(NodeRenderer, CpuBackendDrawsTheSameFrame) {
    Fixture f;
    FrameState s = f.settled();
    NodeRenderer gl(f.store, f.job, f.config);
    const auto a = gl.renderFrame(s);
    f.config.renderer = render::Renderer::Cpu;
    NodeRenderer cpu(f.store, f.job, f.config);
    EXPECT_EQ(cpu.renderer(), render::Renderer::Cpu);
    EXPECT_EQ(cpu.fallbackLevel(), gl.fallbackLevel());
    const auto b = cpu.renderFrame(s);
    ASSERT_EQ(a.size(), b.size());
    for (size_t i = 0; i < a.size(); ++i) {
        EXPECT_EQ(a[i].level, b[i].level);
        EXPECT_EQ(a[i].box, b[i].box);
        EXPECT_GT(render::psnr(a[i].image, b[i].image), 30.0) << "tile " << i;
    }
}

TEST(NodeRenderer, InteractingShowsTheFallbackThenLevelsFollowTheTarget) {
    Fixture f;
    NodeRenderer node(f.store, f.job, f.config);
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

// A tile drawn from the fallback is `finest` when nothing finer is to come: its budget level is
// the fallback's or coarser, or the fallback is level 0 (the whole volume fits its budget).
TEST(NodeRenderer, AFallbackAsFineAsTheTileCanBeIsItsFinestLevel) {
    Fixture f;
    // Zoomed in and panned until the tiles see parts of the volume of different sizes (in whole
    // bricks: 49152 voxels and more), and so need different levels within their budget.
    f.job.plan.budget = 60000;
    view::WallPlan plan;
    int coarsest = 0, finest = INT_MAX;
    for (const double zoom : {2.0, 3.0, 4.0, 6.0, 8.0}) {
        f.view.zoom = zoom;
        f.view.pan = {0.25 * zoom, 0.2 * zoom, 0};
        plan = view::planWall(f.store.manifest(), f.wall, f.view, f.job.plan);
        coarsest = 0, finest = INT_MAX;
        for (const auto& tp : plan.tiles)
            if (tp.level)
                coarsest = std::max(coarsest, *tp.level), finest = std::min(finest, *tp.level);
        if (finest < coarsest) break;
    }
    ASSERT_LT(finest, coarsest) << "levels " << finest << ".." << coarsest;
    // The fallback at the coarsest tile's level: that tile is done, the others refine.
    f.job.fallbackBudget = uint64_t(f.store.manifest().levelDims(coarsest).product());
    NodeRenderer node(f.store, f.job, f.config);
    ASSERT_EQ(node.fallbackLevel(), coarsest);
    FrameState s;
    s.view = f.view;
    s.targetLevel = coarsest;
    int done = 0, toCome = 0;
    for (const auto& t : node.renderFrame(s)) {
        const auto& tp = *std::find_if(plan.tiles.begin(), plan.tiles.end(), [&](const auto& p) {
            return p.col == t.col && p.row == t.row;
        });
        ASSERT_EQ(t.level.has_value(), tp.level.has_value());
        if (!t.level) continue;
        EXPECT_TRUE(t.fallback);
        EXPECT_EQ(t.finest, *tp.level >= coarsest) << t.col << "," << t.row;
        (t.finest ? done : toCome) += 1;
    }
    EXPECT_GT(done, 0);
    EXPECT_GT(toCome, 0);
    // The whole volume within the fallback's budget: level 0 everywhere, every tile finest,
    // still and while moving.
    f.job.fallbackBudget = uint64_t(f.store.manifest().dims.product());
    NodeRenderer whole(f.store, f.job, f.config);
    ASSERT_EQ(whole.fallbackLevel(), 0);
    s.targetLevel = 0;
    for (const bool moving : {false, true}) {
        s.interacting = moving;
        for (const auto& t : whole.renderFrame(s)) {
            if (!t.level) continue;
            EXPECT_EQ(t.level, 0);
            EXPECT_TRUE(t.fallback);
            EXPECT_TRUE(t.finest);
        }
    }
}

TEST(NodeRenderer, MosaicTileSizeMatchesWallMosaic) {
    const auto wall = wall::Wall::preset("hiperwall");
    const auto [w, h] = mosaicTileSize(wall, 0.05, 4096, 3, 2);
    EXPECT_NEAR(w, 2560 * 0.05, 1);
    EXPECT_NEAR(h, 1600 * 0.05, 1);
}

TEST(NodeRenderer, TheSameStateReusesThePicturesAndTheCacheServesAReturn) {
    Fixture f;
    f.config.cacheBytes = 64 << 20;
    f.config.prefetch = false;
    NodeRenderer node(f.store, f.job, f.config);
    FrameState s = f.settled();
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

// --- A plain render's frame (one still frame that waits for its loads): what `voxwall render`
// draws.

namespace plain {

using render::test::memoryStore;
using render::test::smoothBlobs;

/// Draws every tile of `wall` as one plain-render frame and stitches them into one image (no
/// bezels: tiles abut).
render::Image renderWall(store::VolumeStore& store, const wall::Wall& wall,
                         const view::ViewParams& view, const render::RenderParams& params,
                         uint64_t budget, std::vector<TileFrame>* results = nullptr) {
    Job job;
    NodeConfig config;
    job.wall = wall;
    job.plan.budget = budget;
    job.params = params;
    config.loadThreads = 2;
    job.tf = render::TransferFunction::preset("hot");
    config.renderer = render::Renderer::Gl;
    for (size_t i = 0; i < wall.tiles.size(); ++i) config.tiles.push_back(i);
    NodeRenderer node(store, job, config);
    FrameState s;
    s.view = view;
    s.waitForLoads = true;
    render::Image out(int(wall.columns * wall.tileWidthPx), int(wall.rows * wall.tileHeightPx));
    for (auto& f : node.renderFrame(s)) {
        out.blit(f.image, int(f.col * wall.tileWidthPx), int(f.row * wall.tileHeightPx));
        if (results) results->push_back(f);
    }
    return out;
}

view::ViewParams oblique(view::Projection proj) {
    view::ViewParams v;
    v.rotateDeg = {25, 40, 10};
    v.zoom = 1.1;
    v.projection = proj;
    return v;
}

class Seams : public ::testing::TestWithParam<std::tuple<render::Method, view::Projection>> {};

// One tile of 96x64 and 2x2 tiles of 48x32 over the same canvas must give the same picture:
// the tiles share the plane stack and each texture reaches one voxel past what its tile sees.
// Tolerance: 2/255 per channel (float rounding of different texture placements).
TEST_P(Seams, OneTileAndFourTilesGiveTheSamePicture) {
    test::TempDir dir;
    store::VolumeStore store(test::syntheticStore(dir, {40, 48, 36}, 2));
    render::RenderParams p;
    p.method = std::get<0>(GetParam());
    const auto view = oblique(std::get<1>(GetParam()));
    std::vector<TileFrame> four;
    const auto one = renderWall(store, test::gridWall(1, 1, 96, 64), view, p, 1 << 24);
    const auto tiled = renderWall(store, test::gridWall(2, 2, 48, 32), view, p, 1 << 24, &four);
    // The four tiles really loaded different subvolumes.
    ASSERT_EQ(four.size(), 4u);
    EXPECT_NE(four[0].box, four[3].box);
    EXPECT_LE(test::maxDiff(one, tiled), 2) << "PSNR " << render::psnr(one, tiled);
    double lit = 0;
    for (size_t i = 0; i < one.rgba.size(); i += 4) lit += one.rgba[i] > 20;
    EXPECT_GT(lit / (96 * 64), 0.2);  // not a trivially black comparison
}

INSTANTIATE_TEST_SUITE_P(
    Both, Seams,
    ::testing::Combine(::testing::Values(render::Method::Slice, render::Method::Raycast),
                       ::testing::Values(view::Projection::Orthographic,
                                         view::Projection::Perspective)),
    [](const auto& tp) {
        return std::string(render::methodName(std::get<0>(tp.param))) +
               (std::get<1>(tp.param) == view::Projection::Orthographic ? "_ortho" : "_persp");
    });

// Level 1 has 1/8 of the voxels; with opacity corrected for its doubled plane spacing it must
// look like level 0 (PSNR > 35 dB on smooth content).
TEST(PlainFrame, LevelOneLooksLikeLevelZero) {
    test::TempDir dir;
    const Vec3i dims{64, 64, 64};
    store::VolumeStore store(memoryStore(dir, dims, smoothBlobs(dims)));
    const auto wall = test::gridWall(1, 1, 96, 96);
    const auto view = oblique(view::Projection::Orthographic);
    for (render::Method m : {render::Method::Raycast, render::Method::Slice}) {
        render::RenderParams p;
        p.method = m;
        std::vector<TileFrame> r0, r1;
        const auto level0 = renderWall(store, wall, view, p, 1 << 24, &r0);
        const auto level1 = renderWall(store, wall, view, p, 64 * 64 * 64 / 8, &r1);
        ASSERT_EQ(*r0[0].level, 0);
        ASSERT_EQ(*r1[0].level, 1);
        EXPECT_GT(render::psnr(level0, level1), 35.0) << render::methodName(m);
    }
}

// A brick corrupted after convert: the tile falls back to a coarser level with a warning, or,
// where even the coarsest prefix is damaged, a FormatError names the brick file.
TEST(PlainFrame, CorruptBrickGivesCoarserLevelOrClearError) {
    test::TempDir dir;
    const auto path = test::syntheticStore(dir, {32, 32, 32}, 2, 1);
    store::VolumeStore store(path);
    const auto& brick = store.manifest().bricks.front();
    const auto file = store::brickFilePath(path, brick.path);
    // Damage the finest level's detail coefficients only (the end of the file).
    {
        std::fstream f(file, std::ios::in | std::ios::out | std::ios::binary);
        const uint64_t at = (brick.prefixBytes[1] + brick.prefixBytes[0]) / 2;
        f.seekp(std::streamoff(at));
        for (int i = 0; i < 16; ++i) f.put(char(0x5a ^ i));
    }
    std::vector<TileFrame> results;
    render::RenderParams p;
    renderWall(store, test::gridWall(1, 1, 32, 32), view::ViewParams{}, p, 1 << 24, &results);
    ASSERT_EQ(results.size(), 1u);
    EXPECT_GE(*results[0].level, 1);
    ASSERT_FALSE(results[0].warnings.empty());
    EXPECT_NE(results[0].warnings[0].find(brick.path), std::string::npos) << results[0].warnings[0];

    // Now the header too: nothing can be read.
    {
        std::fstream f(file, std::ios::in | std::ios::out | std::ios::binary);
        for (int i = 0; i < 8; ++i) f.put(char(0xff));
    }
    try {
        store::VolumeStore again(path);
        renderWall(again, test::gridWall(1, 1, 32, 32), view::ViewParams{}, p, 1 << 24);
        FAIL() << "expected a FormatError";
    } catch (const voxwall::FormatError& e) {
        EXPECT_NE(std::string(e.what()).find(brick.path), std::string::npos) << e.what();
    }
}

}  // namespace plain

// Without readBack (a render node): a frame reads nothing back; each tile holds its picture,
// which reads back (at its size or the mosaic's) as the read-back frame's image, and the wall
// at rest hands the same pictures again.
TEST(NodeRenderer, WithoutReadBackAFrameReadsNothingBackAndHoldsItsPictures) {
    Fixture f;
    FrameState s = f.settled();
    NodeRenderer reading(f.store, f.job, f.config);
    const auto expected = reading.renderFrame(s);
    f.config.readBack = false;
    NodeRenderer node(f.store, f.job, f.config);
    const auto before = render::readbacks();
    const auto tiles = node.renderFrame(s);
    EXPECT_EQ(render::readbacks().count, before.count);
    ASSERT_EQ(tiles.size(), expected.size());
    for (size_t i = 0; i < tiles.size(); ++i) {
        ASSERT_TRUE(tiles[i].picture) << "tile " << i;
        EXPECT_EQ(tiles[i].image.width, 0);
        EXPECT_EQ(tiles[i].readMs, 0.0);
        const auto bg = f.job.params.background;
        EXPECT_LE(test::maxDiff(tiles[i].picture->image(bg), expected[i].image), 1) << i;
        EXPECT_LE(
            test::maxDiff(tiles[i].picture->image(bg, 12, 8), expected[i].image.resized(12, 8)), 1)
            << i;
    }
    const auto again = node.renderFrame(s);
    for (size_t i = 0; i < again.size(); ++i) EXPECT_EQ(again[i].picture, tiles[i].picture);
}
