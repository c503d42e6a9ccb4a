// Levels above the brick pyramids: each is the integer Haar low-pass of the level below, exact,
// across brick borders (the pyramids' and the levels' own), for odd dims.
#include <gtest/gtest.h>

#include <fstream>

#include "StoreTestUtil.h"
#include "voxwall/core/Error.h"
#include "voxwall/store/LevelReader.h"
#include "voxwall/store/ProgressiveBox.h"
#include "voxwall/store/VolumeStore.h"

using namespace voxwall;
using namespace voxwall::test;

namespace {

// The low-pass of level `below` (dims d, one sample per voxel) written out from its definition:
// pairs along x, then y, then z, each floor((a + b + offset) / 2); the offsets of the Haar
// S-transform at the output voxel (i, j, k); a last odd column, row or plane pairs with itself.
std::vector<uint32_t> lowPass(const std::vector<uint32_t>& v, Vec3i d) {
    const Vec3i o = ceilDiv(d, 2);
    std::vector<uint32_t> out(size_t(o.product()));
    auto at = [&](int64_t x, int64_t y, int64_t z) {
        return int64_t(v[size_t((std::min(z, d.z - 1) * d.y + std::min(y, d.y - 1)) * d.x +
                                std::min(x, d.x - 1))]);
    };
    for (int64_t k = 0; k < o.z; ++k)
        for (int64_t j = 0; j < o.y; ++j)
            for (int64_t i = 0; i < o.x; ++i) {
                int64_t zs[2];
                for (int64_t dz = 0; dz < 2; ++dz) {
                    int64_t ys[2];
                    for (int64_t dy = 0; dy < 2; ++dy)
                        ys[dy] = (at(2 * i, 2 * j + dy, 2 * k + dz) +
                                  at(2 * i + 1, 2 * j + dy, 2 * k + dz) + ((i + dy + dz) & 1)) /
                                 2;
                    zs[dz] = (ys[0] + ys[1] + ((i + j + dz) & 1)) / 2;
                }
                out[size_t((k * o.y + j) * o.x + i)] =
                    uint32_t((zs[0] + zs[1] + ((i + j + k) & 1)) / 2);
            }
    return out;
}

std::vector<uint32_t> samples(const store::LevelVolume& v) {
    std::vector<uint32_t> out(size_t(v.box.volume()) * size_t(v.channels));
    for (size_t i = 0; i < out.size(); ++i)
        out[i] = v.sampleType == SampleType::UInt8
                     ? uint32_t(v.data[i])
                     : uint32_t(v.data[2 * i]) | (uint32_t(v.data[2 * i + 1]) << 8);
    return out;
}

}  // namespace

class UpperLevels : public ::testing::TestWithParam<SampleType> {};

TEST_P(UpperLevels, EachIsTheHaarLowPassOfTheLevelBelow) {
    // Level 1 (the bricks' coarsest) is 151 x 19 x 71: levels 2, 3, 4 are above the bricks, cut
    // into 64 x 64 x 16 bricks (two along x at level 2, five along z), every dim odd somewhere.
    // Both layouts: a file and a manifest record a brick, or (sharded) one file a level.
    for (const auto layout : {store::BrickLayout::Files, store::BrickLayout::Shards}) {
        SCOPED_TRACE(store::layoutName(layout));
        const Vec3i d{301, 37, 141};
        const SampleType t = GetParam();
        TempDir tmp;
        auto reader = memoryReader(d, t, blobVolume(d, t, 3));
        auto opt = quiet(2, 1);
        opt.topVoxels = 600;  // levels above the bricks down to 19 x 3 x 9 (a store this small)
        opt.layout = layout;
        const auto m = store::convertVolume(reader, tmp.path / store::layoutName(layout), opt);
        ASSERT_EQ(m.levels, 1);
        ASSERT_EQ(m.maxLevel(), 4);
        EXPECT_EQ(m.formatVersion, layout == store::BrickLayout::Files
                                       ? store::kFormatVersionUpper
                                       : store::kFormatVersionUpperIndex);
        EXPECT_EQ(m.levelDims(4), (Vec3i{19, 3, 9}));
        EXPECT_EQ(m.upperGrid(2), (Vec3i{2, 1, 3}));
        EXPECT_GE(m.upperLevel(2).stored, 2u);  // the blob's corners are zero: not stored

        store::VolumeStore s(tmp.path / store::layoutName(layout));
        EXPECT_EQ(s.manifest().maxLevel(), 4);
        auto below = samples(s.readLevel(1));
        for (int k = 2; k <= 4; ++k) {
            const auto want = lowPass(below, m.levelDims(k - 1));
            store::ReadStats stats;
            const auto level = s.readLevel(k, &stats);
            ASSERT_EQ(level.box.size(), m.levelDims(k));
            const auto got = samples(level);
            ASSERT_EQ(got, want) << "level " << k;
            EXPECT_EQ(stats.bytesRead, m.bytesForLevel(k));
            EXPECT_EQ(stats.bricksRead, m.upperLevel(k).stored);
            below = got;
        }
        EXPECT_THROW(s.readLevel(5), ValueError);

        // A box inside level 2, across its brick border at x = 64: the same samples as the level.
        const Box3i box0{{100, 3, 40}, {290, 30, 139}};
        const auto part = s.readBox(2, box0);
        const auto whole = s.readLevel(2);
        const Vec3i wd = whole.box.size(), pd = part.box.size();
        const size_t sb = sampleBytes(t);
        for (int64_t z = 0; z < pd.z; ++z)
            for (int64_t y = 0; y < pd.y; ++y)
                for (int64_t x = 0; x < pd.x; ++x)
                    for (size_t b = 0; b < sb; ++b)
                        ASSERT_EQ(
                            part.data[size_t((z * pd.y + y) * pd.x + x) * sb + b],
                            whole.data[size_t(((z + part.box.lo.z) * wd.y + y + part.box.lo.y) *
                                                  wd.x +
                                              x + part.box.lo.x) *
                                           sb +
                                       b]);

        // Refinement starts above the bricks and crosses into them: every level as readBox reads
        // it.
        store::ProgressiveBox p(s, box0, 4);
        for (int k = 4; k >= 0; --k) {
            if (k < 4) p.refine();
            ASSERT_EQ(p.level(), k);
            EXPECT_EQ(p.volume().data, s.readBox(k, box0).data) << "level " << k;
        }
        // The tolerant read and the planner's levels reach the top.
        EXPECT_EQ(store::readLevelOrCoarser(s, 0, m.volumeBox(), {.maxEdge = 40}).volume.level, 3);
    }
}

INSTANTIATE_TEST_SUITE_P(Types, UpperLevels,
                         ::testing::Values(SampleType::UInt8, SampleType::UInt16));

TEST(UpperLevels, SmallStoresHaveNoneAndStayFormatVersion1) {
    // 128 x 128 x 16: 64^3 voxels at level 0, nothing above it.
    const Vec3i d{128, 128, 16};
    TempDir tmp;
    auto reader = memoryReader(d, SampleType::UInt8, blobVolume(d, SampleType::UInt8, 4));
    const auto m = store::convertVolume(reader, tmp.path / "s", quiet(1, 0));
    EXPECT_EQ(store::upperLevelCount({128, 128, 17}, 0), 1);
    EXPECT_TRUE(m.upperLevels.empty());
    EXPECT_EQ(m.toJson()["format_version"], 1);
    EXPECT_FALSE(m.toJson().contains("upper_levels"));
}

TEST(UpperLevels, BadUpperRecordsAndFilesAreOneError) {
    const Vec3i d{301, 37, 141};
    TempDir tmp;
    auto reader = memoryReader(d, SampleType::UInt8, blobVolume(d, SampleType::UInt8, 5));
    auto opt = quiet(2, 1);
    opt.topVoxels = 600;
    const auto m = store::convertVolume(reader, tmp.path / "s", opt);
    const auto good = m.toJson();
    auto bad = [&](auto edit) {
        auto j = good;
        edit(j);
        return j;
    };
    const auto where = tmp.path / "s" / "manifest.json";
    auto& b0 = good["upper_levels"]["levels"][0]["bricks"];
    ASSERT_GE(b0.size(), 2u);
    EXPECT_THROW(store::Manifest::fromJson(
                     bad([](auto& j) {
                         j["upper_levels"]["levels"][0]["bricks"][0]["bytes"] = uint64_t(1) << 40;
                     }),
                     where),
                 FormatError);
    EXPECT_THROW(store::Manifest::fromJson(bad([](auto& j) {
                                               j["upper_levels"]["levels"][0]["bricks"][1] =
                                                   j["upper_levels"]["levels"][0]["bricks"][0];
                                           }),
                                           where),
                 FormatError);
    EXPECT_THROW(store::Manifest::fromJson(
                     bad([](auto& j) {
                         j["upper_levels"]["levels"][0]["bricks"][0]["index"] = {99, 0, 0};
                     }),
                     where),
                 FormatError);
    EXPECT_THROW(store::Manifest::fromJson(
                     bad([](auto& j) { j["upper_levels"]["levels"].erase(0); }), where),
                 FormatError);
    EXPECT_THROW(store::Manifest::fromJson(bad([](auto& j) { j["format_version"] = 1; }), where),
                 FormatError);
    // A truncated brick of a level above: the read names it; the level below still reads.
    const auto& first = m.upperLevel(3).bricks.front();
    std::filesystem::resize_file(tmp.path / "s" / store::upperBrickFileName(3, first.index),
                                 first.bytes - 1);
    store::VolumeStore s(tmp.path / "s");
    EXPECT_THROW(s.readLevel(3), FormatError);
    const auto r = store::readLevelOrCoarser(s, 2, m.volumeBox());
    EXPECT_EQ(r.volume.level, 2);
    const auto r4 = store::readLevelOrCoarser(s, 3, m.volumeBox());
    EXPECT_EQ(r4.volume.level, 4);
}
