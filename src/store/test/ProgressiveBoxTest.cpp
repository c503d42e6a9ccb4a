#include "voxwall/store/ProgressiveBox.h"

#include <gtest/gtest.h>

#include "StoreTestUtil.h"
#include "voxwall/core/Error.h"
#include "voxwall/store/Converter.h"

using namespace voxwall;
using namespace voxwall::store;
using voxwall::test::TempDir;

namespace {

/// A ProgressiveBox of `box` from level 3 refines to exactly what readBox reads at every level
/// (`channels` channels), reading each touched brick's level-0 prefix exactly once; then it
/// refuses to refine further.
void expectRefinesToReadBox(VolumeStore& store, const Box3i& box, int channels,
                            const std::string& what) {
    ReadStats progressive;
    ProgressiveBox pb(store, box, 3, &progressive);
    for (int k = 3; k >= 0; --k) {
        ASSERT_EQ(pb.level(), k) << what;
        const auto direct = store.readBox(k, box);
        ASSERT_EQ(direct.channels, channels) << what;
        EXPECT_EQ(pb.volume().channels, channels) << what;
        EXPECT_EQ(pb.volume().box, direct.box) << "level " << k << what;
        EXPECT_TRUE(pb.volume().data == direct.data) << "level " << k << what;
        if (k > 0) pb.refine(&progressive);
    }
    uint64_t full = 0;
    for (const auto& b : store.manifest().bricks)
        if (!intersect(b.box, box).empty()) full += b.prefixBytes[0];
    EXPECT_EQ(progressive.bytesRead, full) << what;
    EXPECT_THROW(pb.refine(), ValueError) << what;
}

}  // namespace

class ProgressiveBoxTypes : public ::testing::TestWithParam<SampleType> {};

TEST_P(ProgressiveBoxTypes, EveryLevelEqualsReadBoxAndNothingIsReadTwice) {
    const SampleType type = GetParam();
    const Vec3i d{45, 38, 52};
    TempDir tmp;
    auto reader = test::memoryReader(d, type, test::blobVolume(d, type, 21));
    convertVolume(reader, tmp.path / "s", test::quiet(2, 3));
    VolumeStore store(tmp.path / "s");
    ASSERT_NO_FATAL_FAILURE(expectRefinesToReadBox(store, {{3, 10, 7}, {40, 31, 50}}, 1, ""));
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

namespace {

// Three interleaved channels of the blob volumes of different seeds (the last one only in the
// lower half in z, so some bricks hold one channel only), as an io reader.
io::MemoryReader threeChannelReader(Vec3i d, SampleType t, io::Interpretation in) {
    const size_t sb = sampleBytes(t), n = size_t(d.product());
    std::vector<std::vector<std::byte>> planes;
    for (uint32_t c = 0; c < 3; ++c) planes.push_back(test::blobVolume(d, t, 40 + c));
    std::vector<std::byte> data(n * 3 * sb);
    for (size_t i = 0; i < n; ++i)
        for (size_t c = 0; c < 3; ++c) {
            const bool keep = c < 2 || int64_t(i) < d.product() / 2;
            for (size_t b = 0; b < sb; ++b)
                data[(i * 3 + c) * sb + b] = keep ? planes[c][i * sb + b] : std::byte{0};
        }
    io::VolumeInfo info;
    info.dims = d;
    info.sampleType = t;
    info.format = "memory";
    info.interpretation = in;
    info.channels.resize(3);
    for (int c = 0; c < 3; ++c) info.channels[size_t(c)].name = "ch" + std::to_string(c);
    return io::MemoryReader(info, std::move(data));
}

}  // namespace

// The node's TileLoader refines level by level: a 3-channel store (uint16 multichannel; 8-bit
// RGB with and without the colour transform) refines to exactly what readBox reads at every
// level, every channel, reading each touched brick's level-0 prefix once.
TEST(ProgressiveBox, ThreeChannelStoresRefineToReadBoxAtEveryLevel) {
    struct Case {
        SampleType type;
        io::Interpretation in;
        ColourTransformChoice ct;
    };
    for (const Case& k :
         {Case{SampleType::UInt16, io::Interpretation::Multichannel, ColourTransformChoice::Auto},
          Case{SampleType::UInt8, io::Interpretation::Rgb, ColourTransformChoice::Rct},
          Case{SampleType::UInt8, io::Interpretation::Rgb, ColourTransformChoice::None}}) {
        const Vec3i d{45, 38, 52};
        TempDir tmp;
        auto reader = threeChannelReader(d, k.type, k.in);
        ConvertOptions opt = test::quiet(2, 3);
        opt.colourTransform = k.ct;
        const Manifest m = convertVolume(reader, tmp.path / "s", opt);
        ASSERT_EQ(m.channelCount(), 3);
        ASSERT_EQ(m.rct, k.ct == ColourTransformChoice::Rct);
        VolumeStore store(tmp.path / "s");
        ASSERT_NO_FATAL_FAILURE(expectRefinesToReadBox(store, {{3, 10, 7}, {40, 31, 50}}, 3,
                                                       " rct " + std::to_string(m.rct)));
    }
}
