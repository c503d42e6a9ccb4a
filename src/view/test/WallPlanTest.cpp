// WallPlan: frustum clipping of stored bricks against tiles and level selection, checked
// against analytic expectations (paper 6.1).
#include "voxwall/view/WallPlan.h"

#include <gtest/gtest.h>

#include <random>

#include "TestManifest.h"
#include "voxwall/core/Error.h"

using namespace voxwall;
using namespace voxwall::view;
using voxwall::test::makeManifest;
using voxwall::test::makeWall;

namespace {

const TilePlan& tileAt(const WallPlan& plan, int col, int row) {
    for (const auto& t : plan.tiles)
        if (t.col == col && t.row == row) return t;
    throw std::runtime_error("no such tile");
}

}  // namespace

TEST(WallPlan, CentredVolumeAtZoomOneCoversTheExpectedTiles) {
    // 4x2 tiles of 1 m: canvas 4 m x 2 m. A cube at zoom 1 is 2 m wide (the canvas height),
    // centred: world x in [-1, 1], so columns 1 and 2, both rows, and nothing else.
    const auto m = makeManifest({64, 64, 64}, 2, 2);
    const auto wall = makeWall(4, 2);
    const WallPlan plan = planWall(m, wall, ViewParams{}, PlanOptions{});
    ASSERT_EQ(plan.tiles.size(), 8u);
    for (const auto& t : plan.tiles) {
        const bool inside = t.col == 1 || t.col == 2;
        EXPECT_EQ(t.box.has_value(), inside) << t.col << "," << t.row;
        EXPECT_EQ(t.level.has_value(), inside);
        if (!inside) {
            EXPECT_EQ(t.bricks, 0);
            EXPECT_EQ(t.voxels, 0);
            EXPECT_EQ(t.bytes, 0u);
        }
    }
    // Row 0 is the top: it shows the upper half of y (object y points up); all of z.
    EXPECT_EQ(*tileAt(plan, 1, 0).box, (Box3i{{0, 32, 0}, {32, 64, 64}}));
    EXPECT_EQ(*tileAt(plan, 2, 0).box, (Box3i{{32, 32, 0}, {64, 64, 64}}));
    EXPECT_EQ(*tileAt(plan, 1, 1).box, (Box3i{{0, 0, 0}, {32, 32, 64}}));
    EXPECT_EQ(*tileAt(plan, 2, 1).box, (Box3i{{32, 0, 0}, {64, 32, 64}}));
    EXPECT_EQ(tileAt(plan, 1, 0).bricks, 2 * 2 * 4);
    EXPECT_EQ(tileAt(plan, 1, 0).level, 0);  // 65536 voxels fit 2^24
    EXPECT_EQ(tileAt(plan, 1, 0).bytes, uint64_t(32 * 32 * 64));
    EXPECT_EQ(plan.tilesWithData, 4);
    EXPECT_DOUBLE_EQ(plan.averageLevel, 0);
    EXPECT_DOUBLE_EQ(plan.percentVoxels, 100);
}

TEST(WallPlan, NinetyDegreeRotationSwapsTheExtents) {
    // 8x8 tiles of 1 m; a 64x32x16 volume at zoom 1 is 8 m x 4 m x 2 m.
    const auto m = makeManifest({64, 32, 16}, 2, 1);
    const auto wall = makeWall(8, 8);
    auto covered = [&](const ViewParams& v) {
        std::set<std::pair<int, int>> cols, rows;
        int minCol = 99, maxCol = -1, minRow = 99, maxRow = -1;
        for (const auto& t : planWall(m, wall, v, {}).tiles)
            if (t.box) {
                minCol = std::min(minCol, t.col), maxCol = std::max(maxCol, t.col);
                minRow = std::min(minRow, t.row), maxRow = std::max(maxRow, t.row);
            }
        return std::array<int, 4>{minCol, maxCol, minRow, maxRow};
    };
    EXPECT_EQ(covered({}), (std::array<int, 4>{0, 7, 2, 5}));
    ViewParams rotated;
    rotated.rotateDeg = {0, 0, 90};
    EXPECT_EQ(covered(rotated), (std::array<int, 4>{2, 5, 0, 7}));

    const WallCamera straight(wall, {}, {64, 32, 16}), turned(wall, rotated, {64, 32, 16});
    const auto a = *straight.projectBoxToWallPixels(glm::dvec3(0), glm::dvec3(1));
    const auto b = *turned.projectBoxToWallPixels(glm::dvec3(0), glm::dvec3(1));
    EXPECT_NEAR(a.width, 800, 1e-9);
    EXPECT_NEAR(a.height, 400, 1e-9);
    EXPECT_NEAR(b.width, a.height, 1e-9);
    EXPECT_NEAR(b.height, a.width, 1e-9);
    ViewParams aboutX;
    aboutX.rotateDeg = {90, 0, 0};  // y and z swap: 8 m x 2 m on the wall
    const auto c = *WallCamera(wall, aboutX, {64, 32, 16})
                        .projectBoxToWallPixels(glm::dvec3(0), glm::dvec3(1));
    EXPECT_NEAR(c.width, 800, 1e-9);
    EXPECT_NEAR(c.height, 200, 1e-9);
}

TEST(WallPlan, ZoomingInLowersLevels) {
    // 2x2 tiles; a 256^3 volume; budget 2^18. Zoom 1: each tile sees a quadrant, 128x128x256,
    // level 2. Zoom 2: 64x64x256, level 1. Zoom 4: 32x32x256 = 2^18, level 0.
    const auto m = makeManifest({256, 256, 256}, 3, 3);
    const auto wall = makeWall(2, 2);
    PlanOptions opts;
    opts.budget = 1 << 18;
    std::vector<int> expected = {2, 1, 0};
    std::vector<double> zooms = {1, 2, 4};
    for (size_t i = 0; i < zooms.size(); ++i) {
        ViewParams v;
        v.zoom = zooms[i];
        const WallPlan plan = planWall(m, wall, v, opts);
        for (const auto& t : plan.tiles) {
            ASSERT_TRUE(t.level) << zooms[i];
            EXPECT_EQ(*t.level, expected[i]) << "zoom " << zooms[i];
            EXPECT_EQ(t.box->size(),
                      (Vec3i{int64_t(128 / zooms[i]), int64_t(128 / zooms[i]), 256}));
        }
        EXPECT_DOUBLE_EQ(plan.averageLevel, expected[i]);
        EXPECT_DOUBLE_EQ(plan.percentVoxels, 100.0 / std::pow(8.0, expected[i]));
    }
}

TEST(WallPlan, TileOffTheVolumeGetsNothing) {
    const auto m = makeManifest({64, 64, 64}, 2, 2);
    const auto wall = makeWall(4, 2);
    ViewParams small;
    small.zoom = 0.25;  // 0.5 m cube around the canvas centre: only the four middle tiles
    const WallPlan plan = planWall(m, wall, small, {});
    for (const auto& t : plan.tiles) {
        EXPECT_EQ(t.box.has_value(), t.col == 1 || t.col == 2);
        if (!t.box) {
            EXPECT_FALSE(t.level);
            EXPECT_EQ(t.bricks, 0);
            EXPECT_TRUE(t.storedBricks.empty());
        }
    }
    ViewParams away;
    away.pan = {2, 0, 0};  // two canvas widths to the right
    const WallPlan none = planWall(m, wall, away, {});
    EXPECT_EQ(none.tilesWithData, 0);
    EXPECT_DOUBLE_EQ(none.averageLevel, 0);
    for (const auto& t : none.tiles) EXPECT_FALSE(t.box);
}

TEST(WallPlan, EmptyBricksAreNeverConsidered) {
    // Only the bricks with x >= 32 are stored: the left columns show nothing.
    const auto m =
        makeManifest({64, 64, 64}, 2, 2, {1, 1, 1}, [](const Box3i& b) { return b.lo.x >= 32; });
    const WallPlan plan = planWall(m, makeWall(4, 2), {}, {});
    EXPECT_FALSE(tileAt(plan, 1, 0).box);
    EXPECT_EQ(*tileAt(plan, 2, 0).box, (Box3i{{32, 32, 0}, {64, 64, 64}}));
}

TEST(WallPlan, ChosenLevelFitsTheBudgetAndTheNextFinerDoesNot) {
    const auto m = makeManifest({300, 200, 150}, 3, 3, {1, 1, 2});
    const auto wall = makeWall(5, 3, 0.5, 64);
    ViewParams v;
    v.rotateDeg = {20, 35, 10};
    v.zoom = 1.7;
    for (uint64_t budget :
         {uint64_t(1) << 12, uint64_t(1) << 15, uint64_t(1) << 18, uint64_t(1) << 24}) {
        const WallPlan plan = planWall(m, wall, v, {budget, PlanOptions::Budget, {}});
        for (const auto& t : plan.tiles) {
            if (!t.box) continue;
            const int k = *t.level;
            EXPECT_EQ(t.voxels, toLevel(*t.box, k).volume());
            if (t.overBudget) {
                EXPECT_EQ(k, m.levels);
                EXPECT_GT(uint64_t(t.voxels), budget);
            } else {
                EXPECT_LE(uint64_t(t.voxels), budget);
            }
            if (k > 0) {
                EXPECT_GT(uint64_t(toLevel(*t.box, k - 1).volume()), budget);
            }
        }
    }
}

TEST(WallPlan, ClippingIsConservative) {
    // Every point of the volume that appears on a tile lies in a brick that tile loads.
    const auto m = makeManifest({96, 80, 64}, 3, 2, {1, 1.5, 1});
    const auto wall = makeWall(4, 3, 0.5, 50, 0.02);
    std::mt19937 rng(7);
    std::uniform_real_distribution<double> u(0, 1);
    for (const bool persp : {false, true}) {
        ViewParams v;
        v.rotateDeg = {30, -50, 15};
        v.zoom = 1.3;
        v.pan = {0.1, -0.05, 0.2};
        if (persp) {
            v.projection = Projection::Perspective;
            v.eye = glm::dvec3(0.3, 0.1, 1.2);
        }
        const WallPlan plan = planWall(m, wall, v, {});
        int hits = 0;
        for (int s = 0; s < 3000; ++s) {
            const glm::dvec3 p{u(rng), u(rng), u(rng)};
            const Vec3i voxel{int64_t(p.x * 96), int64_t(p.y * 80), int64_t(p.z * 64)};
            for (const auto& t : plan.tiles) {
                const glm::dvec4 c = t.view.objectToClip * glm::dvec4(p, 1);
                if (c.w <= 0 || std::abs(c.x) >= c.w || std::abs(c.y) >= c.w ||
                    std::abs(c.z) >= c.w)
                    continue;
                ++hits;
                ASSERT_TRUE(t.box) << "tile " << t.col << "," << t.row;
                EXPECT_TRUE(t.box->contains(voxel)) << toString(*t.box) << " " << toString(voxel);
            }
        }
        EXPECT_GT(hits, 1000);
    }
}

TEST(WallPlan, BricksBehindTheEyeAreIgnoredAndCrossingOnesKept) {
    const auto m = makeManifest({64, 64, 64}, 2, 2);
    const auto wall = makeWall(4, 2);
    ViewParams v;
    v.projection = Projection::Perspective;
    v.eye = glm::dvec3(0, 0, 1.0);
    v.pan = {0, 0, 2};  // centre 4 m in front of the wall, 3 m behind the eye: the cube is 2 m
    EXPECT_EQ(planWall(m, wall, v, {}).tilesWithData, 0);
    v.pan = {0, 0, 0};
    v.zoom = 2;  // a 4 m cube around the wall plane: the eye (z = 1) is inside it
    const WallPlan inside = planWall(m, wall, v, {});
    EXPECT_EQ(inside.tilesWithData, 8);
    for (const auto& t : inside.tiles) EXPECT_GT(t.bricks, 0);
}

TEST(WallPlan, DeeperOctreeNeverGivesALargerSubvolume) {
    const Vec3i dims{256, 128, 64};  // power-of-two dims: each depth's bricks nest in the previous
    const auto wall = makeWall(5, 3, 0.6, 60, 0.01);
    std::vector<ViewParams> views(4);
    views[1].rotateDeg = {25, 40, 0};
    views[1].zoom = 1.5;
    views[2].rotateDeg = {-60, 10, 80};
    views[2].pan = {0.2, 0.1, 0};
    views[3] = views[1];
    views[3].projection = Projection::Perspective;
    for (const auto& v : views) {
        std::optional<WallPlan> previous;
        for (int depth = 1; depth <= 4; ++depth) {
            const WallPlan plan =
                planWall(makeManifest(dims, depth, 2), wall, v, {1 << 16, PlanOptions::Budget, {}});
            if (previous) {
                for (size_t i = 0; i < plan.tiles.size(); ++i) {
                    const auto& now = plan.tiles[i];
                    const auto& before = previous->tiles[i];
                    if (!before.box) {
                        EXPECT_FALSE(now.box);
                        continue;
                    }
                    if (!now.box) continue;
                    EXPECT_TRUE(before.box->contains(*now.box)) << "depth " << depth;
                    EXPECT_LE(*now.level, *before.level);
                }
                EXPECT_LE(plan.averageLevel, previous->averageLevel);
            }
            previous = plan;
        }
    }
}

TEST(WallPlan, ScreenLodStopsAtPixelSizedVoxels) {
    // One 100x100 px tile of 1 m; a 256^3 cube at zoom 1 is 1 m: 0.39 px per voxel, so level 2
    // (1.56 px per voxel) is the finest that is not smaller than a pixel.
    const auto m = makeManifest({256, 256, 256}, 2, 3);
    const auto wall = makeWall(1, 1);
    PlanOptions budgetLod{uint64_t(1) << 30, PlanOptions::Budget, {}};
    PlanOptions screenLod{uint64_t(1) << 30, PlanOptions::Screen, {}};
    const TilePlan b = planWall(m, wall, {}, budgetLod).tiles.at(0);
    const TilePlan s = planWall(m, wall, {}, screenLod).tiles.at(0);
    EXPECT_EQ(b.level, 0);
    EXPECT_EQ(s.level, 2);
    EXPECT_EQ(b.screenLevel, 2);
    EXPECT_EQ(s.budgetLevel, 0);
    EXPECT_EQ(planWall(m, wall, {}, screenLod).lod, "screen");
    ViewParams closer;
    closer.zoom = 4;  // 1.56 px per voxel: full resolution is visible
    EXPECT_EQ(planWall(m, wall, closer, screenLod).tiles.at(0).level, 0);
    // The budget still wins when it is the coarser one.
    PlanOptions tight{uint64_t(1) << 12, PlanOptions::Screen, {}};
    EXPECT_EQ(planWall(m, wall, {}, tight).tiles.at(0).level, 3);
    EXPECT_TRUE(planWall(m, wall, {}, tight).tiles.at(0).overBudget);  // 32^3 > 2^12
}

TEST(WallPlan, TileViewWithoutAManifestMatchesThePlan) {
    const auto m = makeManifest({64, 48, 32}, 2, 2, {1, 1, 3});
    const auto wall = wall::Wall::preset("hiperwall");
    ViewParams v;
    v.rotateDeg = {10, 20, 30};
    const WallPlan plan = planWall(m, wall, v, {});
    const TileView tv = tileView(wall, v, volumeExtent(m), 3, 2);
    const TilePlan& t = tileAt(plan, 3, 2);
    EXPECT_EQ(tv.widthPx, 2560);
    EXPECT_EQ(tv.heightPx, 1600);
    for (int c = 0; c < 4; ++c)
        for (int r = 0; r < 4; ++r)
            EXPECT_DOUBLE_EQ(tv.objectToClip[c][r], t.view.objectToClip[c][r]);
    EXPECT_THROW(tileView(wall, v, volumeExtent(m), 10, 0), ValueError);
}
