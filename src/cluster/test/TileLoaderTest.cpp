// TileLoaderTest.cpp — progressive tile loads give readBox's volumes, level by level.
#include "../TileLoader.h"

#include <gtest/gtest.h>

#include "ClusterTestUtil.h"

using namespace voxwall;
using namespace voxwall::cluster;

TEST(TileLoader, WidenedBoxesNestAndCropMatchesReadBox) {
    test::TempDir dir;
    const store::VolumeStore store(test::syntheticStore(dir, {60, 52, 44}));
    const Vec3i dims = store.manifest().dims;
    const Box3i plan{{13, 20, 7}, {41, 50, 30}};
    for (int k = 0; k <= 2; ++k)
        EXPECT_TRUE(widenForLevel(plan, k + 1, dims).contains(widenForLevel(plan, k, dims)));
    const auto big = store.readBox(1, widenForLevel(plan, 3, dims));
    const Box3i box0 = widenForLevel(plan, 1, dims);
    const auto direct = store.readBox(1, box0);
    const auto cropped = cropLevelVolume(big, direct.box);
    EXPECT_EQ(cropped.box, direct.box);
    EXPECT_TRUE(cropped.data == direct.data);
}

TEST(TileLoader, LoadsEveryLevelCoarseFirstAsReadBoxWould) {
    test::TempDir dir;
    const store::VolumeStore store(test::syntheticStore(dir, {60, 52, 44}));
    const Vec3i dims = store.manifest().dims;
    TileLoader loader(store);
    const Box3i a{{0, 0, 0}, {30, 26, 44}}, b{{30, 20, 10}, {60, 52, 40}};
    loader.start({{0, a, 2, 0}, {1, b, 2, 1}});
    for (int k = 2; k >= 0; --k)
        for (size_t slot : {0u, 1u}) {
            const Box3i plan = slot == 0 ? a : b;
            if (slot == 1 && k < 1) {
                EXPECT_FALSE(loader.has(slot, k));  // below its final level: never loaded
                continue;
            }
            const LoadedLevel got = loader.take(slot, k);
            const auto want = store.readBox(k, widenForLevel(plan, k, dims));
            EXPECT_EQ(got.volume.level, k);
            EXPECT_EQ(got.volume.box, want.box) << "slot " << slot << " level " << k;
            EXPECT_TRUE(got.volume.data == want.data) << "slot " << slot << " level " << k;
        }
}

TEST(TileLoader, ANewGenerationDropsTheOldOne) {
    test::TempDir dir;
    const store::VolumeStore store(test::syntheticStore(dir, {40, 40, 40}));
    TileLoader loader(store);
    loader.start({{0, {{0, 0, 0}, {40, 40, 40}}, 3, 0}});
    loader.start({{5, {{0, 0, 0}, {20, 20, 20}}, 1, 1}});
    const auto got = loader.take(5, 1);
    EXPECT_EQ(got.volume.level, 1);
    EXPECT_FALSE(loader.has(0, 3));
    EXPECT_FALSE(loader.has(0, 0));
}
