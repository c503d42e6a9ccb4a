// LevelReaderTest.cpp — the store's tolerant read as the node engine uses it: the level asked
// for, a coarser one for a box over the consumer's largest edge (the store's own level k+1, no
// second definition), and the level-k box arithmetic.
#include "voxwall/store/LevelReader.h"

#include <gtest/gtest.h>

#include "voxwall/test/TestData.h"

using namespace voxwall;

TEST(LevelReader, ReadsTheLevelOrTheFirstThatFitsTheLargestEdge) {
    test::TempDir dir;
    const store::VolumeStore store(test::syntheticStore(dir, {40, 48, 36}, 3));
    const auto& m = store.manifest();
    const Box3i all = m.volumeBox();
    const auto r0 = store::readLevelOrCoarser(store, 0, all);
    EXPECT_EQ(r0.volume.level, 0);
    EXPECT_TRUE(r0.warnings.empty());
    EXPECT_EQ(r0.volume.box.size(), m.dims);
    EXPECT_GT(r0.stats.bytesRead, 0u);
    // Longest edge 48: at most 20 per edge is level 2 (48/4 = 12; level 1 has 24).
    const auto r2 = store::readLevelOrCoarser(store, 0, all, {.maxEdge = 20});
    EXPECT_EQ(r2.volume.level, 2);
    EXPECT_EQ(r2.warnings.size(), 2u);
    EXPECT_NE(r2.warnings[0].find("exceeds the renderer's limit 20"), std::string::npos)
        << r2.warnings[0];
    const auto want = store.readBox(2, all);
    EXPECT_EQ(r2.volume.box, want.box);
    EXPECT_TRUE(r2.volume.data == want.data);
    EXPECT_EQ(store::levelBox(m, all, 2), want.box);
    // A box of one level-2 voxel's footprint, partly outside the volume.
    EXPECT_EQ(store::levelBox(m, {{36, 44, 32}, {60, 60, 60}}, 2),
              (Box3i{{9, 11, 8}, {10, 12, 9}}));
}
