// WallRendererTest.cpp — tiles from a store: seamless joins, levels, corrupt bricks.
#include "voxwall/render/WallRenderer.h"

#include <fstream>

#include "RenderTestUtil.h"
#include "voxwall/core/Error.h"
#include "voxwall/render/WallMosaic.h"

namespace voxwall::render::test {
namespace {

/// Renders every tile of `wall` and stitches them into one image (no bezels: tiles abut).
Image renderWall(const store::VolumeStore& store, const wall::Wall& wall,
                 const view::ViewParams& view, const RenderParams& params, uint64_t budget,
                 std::vector<TileResult>* results = nullptr) {
    context();
    view::PlanOptions po;
    po.budget = budget;
    const auto plan = view::planWall(store.manifest(), wall, view, po);
    const auto backend = makeTileBackend(Renderer::Gl, volumeInfo(store.manifest()));
    WallRenderer renderer(store, *backend, TransferFunction::preset("hot"));
    WallRenderOptions o;
    o.params = params;
    o.loadThreads = 2;
    Image out(wall.columns * wall.tileWidthPx, wall.rows * wall.tileHeightPx);
    renderer.render(plan, o, [&](TileResult& r) {
        out.blit(r.image.toImage(), r.col * wall.tileWidthPx, r.row * wall.tileHeightPx);
        if (results) results->push_back(r);
    });
    return out;
}

view::ViewParams oblique(view::Projection proj) {
    view::ViewParams v;
    v.rotateDeg = {25, 40, 10};
    v.zoom = 1.1;
    v.projection = proj;
    return v;
}

class Seams : public ::testing::TestWithParam<std::tuple<Method, view::Projection>> {};

// One tile of 96x64 and 2x2 tiles of 48x32 over the same canvas must give the same picture:
// the tiles share the plane stack and each texture reaches one voxel past what its tile sees.
// Tolerance: 2/255 per channel (float rounding of different texture placements).
TEST_P(Seams, OneTileAndFourTilesGiveTheSamePicture) {
    TempDir dir;
    const store::VolumeStore store(syntheticStore(dir, {40, 48, 36}, 2));
    RenderParams p;
    p.method = std::get<0>(GetParam());
    const auto view = oblique(std::get<1>(GetParam()));
    std::vector<TileResult> four;
    const Image one = renderWall(store, gridWall(1, 1, 96, 64), view, p, 1 << 24);
    const Image tiled = renderWall(store, gridWall(2, 2, 48, 32), view, p, 1 << 24, &four);
    // The four tiles really loaded different subvolumes.
    ASSERT_EQ(four.size(), 4u);
    EXPECT_NE(four[0].box, four[3].box);
    EXPECT_LE(maxDiff(one, tiled), 2) << "PSNR " << psnr(one, tiled);
    double lit = 0;
    for (size_t i = 0; i < one.rgba.size(); i += 4) lit += one.rgba[i] > 20;
    EXPECT_GT(lit / (96 * 64), 0.2);  // not a trivially black comparison
}

INSTANTIATE_TEST_SUITE_P(Both, Seams,
                         ::testing::Combine(::testing::Values(Method::Slice, Method::Raycast),
                                            ::testing::Values(view::Projection::Orthographic,
                                                              view::Projection::Perspective)),
                         [](const auto& tp) {
                             return std::string(methodName(std::get<0>(tp.param))) +
                                    (std::get<1>(tp.param) == view::Projection::Orthographic
                                         ? "_ortho"
                                         : "_persp");
                         });

// Level 1 has 1/8 of the voxels; with opacity corrected for its doubled plane spacing it must
// look like level 0: PSNR above 35 dB on smooth blobs (what a coarser level can keep).
TEST(WallRenderer, LevelOneLooksLikeLevelZero) {
    TempDir dir;
    const Vec3i dims{64, 64, 64};
    const store::VolumeStore store(memoryStore(dir, dims, smoothBlobs(dims)));
    const auto wall = gridWall(1, 1, 96, 96);
    const auto view = oblique(view::Projection::Orthographic);
    for (Method m : {Method::Raycast, Method::Slice}) {
        RenderParams p;
        p.method = m;
        std::vector<TileResult> r0, r1;
        const Image level0 = renderWall(store, wall, view, p, 1 << 24, &r0);
        const Image level1 = renderWall(store, wall, view, p, 64 * 64 * 64 / 8, &r1);
        ASSERT_EQ(*r0[0].level, 0);
        ASSERT_EQ(*r1[0].level, 1);
        EXPECT_GT(psnr(level0, level1), 35.0) << methodName(m);
        if (std::getenv("VOXWALL_TEST_IMAGES")) {
            writePng(std::string(std::getenv("VOXWALL_TEST_IMAGES")) + "/level0_" +
                         std::string(methodName(m)) + ".png",
                     level0);
            writePng(std::string(std::getenv("VOXWALL_TEST_IMAGES")) + "/level1_" +
                         std::string(methodName(m)) + ".png",
                     level1);
        }
    }
}

// A brick corrupted after convert: the tile falls back to a coarser level with a warning, or,
// where even the coarsest prefix is damaged, a FormatError names the brick file.
TEST(WallRenderer, CorruptBrickGivesCoarserLevelOrClearError) {
    TempDir dir;
    const auto path = syntheticStore(dir, {32, 32, 32}, 2, 1);
    const store::VolumeStore store(path);
    const auto& brick = store.manifest().bricks.front();
    const auto file = store::brickFilePath(path, brick.path);
    // Damage the finest level's detail coefficients only (the end of the file).
    {
        std::fstream f(file, std::ios::in | std::ios::out | std::ios::binary);
        const uint64_t at = (brick.prefixBytes[1] + brick.prefixBytes[0]) / 2;
        f.seekp(std::streamoff(at));
        for (int i = 0; i < 16; ++i) f.put(char(0x5a ^ i));
    }
    std::vector<TileResult> results;
    RenderParams p;
    renderWall(store, gridWall(1, 1, 32, 32), view::ViewParams{}, p, 1 << 24, &results);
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
        renderWall(store, gridWall(1, 1, 32, 32), view::ViewParams{}, p, 1 << 24);
        FAIL() << "expected a FormatError";
    } catch (const voxwall::FormatError& e) {
        EXPECT_NE(std::string(e.what()).find(brick.path), std::string::npos) << e.what();
    }
}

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
}  // namespace voxwall::render::test
