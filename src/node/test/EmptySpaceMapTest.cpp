// The node's empty-space map of a store: bricks that were not stored read as 0, so the map's
// range for them holds 0 in either layout, even where a sharded store knows only its shards'
// ranges (a TF that draws 0 must not leap over them).
#include <gtest/gtest.h>

#include "voxwall/io/MemoryReader.h"
#include "voxwall/node/LevelVolumes.h"
#include "voxwall/store/Converter.h"
#include "voxwall/store/VolumeStore.h"
#include "voxwall/test/TempDir.h"

using namespace voxwall;

TEST(EmptySpaceMap, UnstoredBricksOfAStoredShardHoldZero) {
    // 128^3 at depth 6, one level: bricks of 2^3, shards of 16^3 bricks (32^3 voxels). Voxels
    // [0, 8)^3 are 100, the rest 0: shard (0, 0, 0) holds 4^3 bricks, all of them 100.
    const Vec3i d{128, 128, 128};
    std::vector<std::byte> v(size_t(d.product()));
    for (int64_t z = 0; z < 8; ++z)
        for (int64_t y = 0; y < 8; ++y)
            for (int64_t x = 0; x < 8; ++x) v[size_t((z * d.y + y) * d.x + x)] = std::byte{100};
    io::VolumeInfo info;
    info.dims = d;
    info.sampleType = SampleType::UInt8;
    info.format = "memory";
    info.channels.resize(1);
    test::TempDir tmp;
    for (const auto layout : {store::BrickLayout::Shards, store::BrickLayout::Files}) {
        io::MemoryReader r(info, v);
        store::ConvertOptions opt;
        opt.depth = 6;
        opt.levels = 1;
        opt.quiet = true;
        opt.layout = layout;
        const auto dir = tmp.path / (layout == store::BrickLayout::Shards ? "s" : "f");
        const auto m = store::convertVolume(r, dir, opt);
        ASSERT_EQ(m.storedBricks(), 64u);
        const store::VolumeStore s(dir);
        const auto map = node::emptySpaceMap(s.index());
        ASSERT_EQ(map.grid(), (Vec3i{64, 64, 64}));
        // Cells whose range may hold 0 (then dilated by one cell).
        const auto zero =
            map.visibility([](const uint32_t* lo, const uint32_t*) { return lo[0] == 0; });
        auto at = [&](Vec3i c) { return zero[size_t((c.z * 64 + c.y) * 64 + c.x)]; };
        EXPECT_EQ(at({10, 10, 10}), 1) << "an unstored brick in the stored shard";
        EXPECT_EQ(at({40, 40, 40}), 1) << "an unstored shard";
        // What may hold 100: the stored bricks (and their neighbours), and in the shards layout
        // the shard that holds them, no other.
        const auto hundred = map.visibility(
            [](const uint32_t* lo, const uint32_t* hi) { return lo[0] <= 100 && hi[0] >= 100; });
        EXPECT_EQ(hundred[size_t((2 * 64 + 2) * 64 + 2)], 1);
        EXPECT_EQ(hundred[size_t((40 * 64 + 40) * 64 + 40)], 0);
    }
}
