#include "voxwall/store/ProgressiveBox.h"

#include <gtest/gtest.h>

#include "StoreTestUtil.h"
#include "voxwall/core/Error.h"
#include "voxwall/store/Converter.h"

using namespace voxwall;
using namespace voxwall::store;
using voxwall::test::TempDir;

class ProgressiveBoxTypes : public ::testing::TestWithParam<SampleType> {};

TEST_P(ProgressiveBoxTypes, EveryLevelEqualsReadBoxAndNothingIsReadTwice) {
    const SampleType type = GetParam();
    const Vec3i d{45, 38, 52};
    TempDir tmp;
    auto reader = test::memoryReader(d, type, test::blobVolume(d, type, 21));
    ConvertOptions opt;
    opt.depth = 2;
    opt.levels = 3;
    opt.quiet = true;
    const Manifest m = convertVolume(reader, tmp.path / "s", opt);
    VolumeStore store(tmp.path / "s");
    const Box3i box{{3, 10, 7}, {40, 31, 50}};
    ReadStats progressive;
    ProgressiveBox pb(store, box, 3, &progressive);
    for (int k = 3; k >= 0; --k) {
        ASSERT_EQ(pb.level(), k);
        const auto direct = store.readBox(k, box);
        EXPECT_EQ(pb.volume().box, direct.box) << "level " << k;
        EXPECT_TRUE(pb.volume().data == direct.data) << "level " << k;
        if (k > 0) pb.refine(&progressive);
    }
    // Refining 3 -> 0 read each touched brick's level-0 prefix exactly once.
    uint64_t full = 0;
    for (const auto& b : m.bricks)
        if (!intersect(b.box, box).empty()) full += b.prefixBytes[0];
    EXPECT_EQ(progressive.bytesRead, full);
    EXPECT_THROW(pb.refine(), ValueError);
}

INSTANTIATE_TEST_SUITE_P(Store, ProgressiveBoxTypes,
                         ::testing::Values(SampleType::UInt8, SampleType::UInt16));

TEST(ProgressiveBox, LossyStoreRefinesExactlyAsItDecodes) {
    const Vec3i d{32, 32, 32};
    TempDir tmp;
    auto reader =
        test::memoryReader(d, SampleType::UInt8, test::blobVolume(d, SampleType::UInt8, 4));
    ConvertOptions opt;
    opt.depth = 1;
    opt.levels = 2;
    opt.threshold = 6;
    opt.quiet = true;
    convertVolume(reader, tmp.path / "s", opt);
    VolumeStore store(tmp.path / "s");
    ProgressiveBox pb(store, store.manifest().volumeBox(), 2);
    pb.refineTo(0);
    EXPECT_TRUE(pb.volume().data == store.readLevel(0).data);
}
