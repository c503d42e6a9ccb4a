// A convert in regions (a memory bound below two slabs): the store is byte for byte the one of
// whole slabs, for rows of bricks, bricks of one row and single bricks, across brick and shard
// borders, odd dims, both layouts, 8 and 16 bits, colour with the colour transform's trial
// spanning regions; and what cannot be bounded is refused before anything is written.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <map>
#include <random>

#include "StoreTestUtil.h"
#include "voxwall/core/Error.h"
#include "voxwall/io/MemoryReader.h"
#include "voxwall/store/BrickIndex.h"
#include "voxwall/store/Converter.h"
#include "voxwall/store/StoreOutput.h"

using namespace voxwall;
using namespace voxwall::store;
namespace fs = std::filesystem;

namespace {

// Every file of a store and its bytes.
std::map<std::string, std::string> storeFiles(const fs::path& dir) {
    std::map<std::string, std::string> out;
    for (const auto& e : fs::recursive_directory_iterator(dir)) {
        if (!e.is_regular_file()) continue;
        std::ifstream in(e.path(), std::ios::binary);
        out[fs::relative(e.path(), dir).string()] = {std::istreambuf_iterator<char>(in), {}};
    }
    return out;
}

// 203 x 157 x 45 at depth 5, 3 levels: 8^3 bricks, 26 x 20 of them a layer (two shards across x
// and y), 6 layers, the last ones cut by the volume's edges.
constexpr Vec3i kDims{203, 157, 45};

io::MemoryReader volume(SampleType t, int channels) {
    io::VolumeInfo info;
    info.dims = kDims;
    info.sampleType = t;
    info.format = "memory";
    const auto i = channels == 1 ? io::Interpretation::Grey : io::Interpretation::Rgb;
    info.channels = io::defaultChannels(channels, i);
    info.interpretation = i;
    std::vector<std::byte> data;
    for (int c = 0; c < channels; ++c) {
        const auto one = test::blobVolume(kDims, t, 7 + uint32_t(c));
        if (c == 0) data.resize(one.size() * size_t(channels));
        const size_t sb = sampleBytes(t);
        for (size_t v = 0; v < one.size() / sb; ++v)
            std::memcpy(data.data() + (v * size_t(channels) + size_t(c)) * sb, one.data() + v * sb,
                        sb);
    }
    return io::MemoryReader(info, std::move(data));
}

ConvertOptions options(std::optional<BrickLayout> layout) {
    auto o = test::quiet(5, 3);
    o.layout = layout;
    o.threads = 2;
    o.topVoxels = 64;  // two levels above the bricks, made from every region's bricks
    return o;
}

// What else than its regions a convert of `r` with `o` holds (a convert in a scratch folder).
uint64_t fixedBytes(io::VolumeReader& r, const ConvertOptions& o) {
    test::TempDir tmp;
    ConvertStats st;
    convertVolume(r, tmp.path / "s", o, &st);
    return st.plan.fixedBytes;
}

struct Case {
    SampleType type;
    int channels;
    std::optional<BrickLayout> layout;
    ColourTransformChoice ct;
};

class InRegions : public ::testing::TestWithParam<Case> {};

}  // namespace

TEST_P(InRegions, StoreIsByteForByteTheWholeSlabsOne) {
    const Case c = GetParam();
    test::TempDir tmp;
    auto reader = volume(c.type, c.channels);
    ConvertOptions o = options(c.layout);
    o.colourTransform = c.ct;
    ConvertStats whole;
    convertVolume(reader, tmp.path / "whole", o, &whole);
    EXPECT_EQ(whole.plan.regionsPerLayer, 1);
    // Above the bricks: a file a brick, or (sharded) one file a level.
    EXPECT_TRUE(fs::exists(tmp.path / "whole" /
                           (Manifest::load(tmp.path / "whole").upperPacked()
                                ? upperLevelFileName(4)
                                : upperBrickFileName(4, {0, 0, 0}))));
    const auto ref = storeFiles(tmp.path / "whole");
    ASSERT_GT(ref.size(), 2u);
    const uint64_t vb = reader.info().voxelBytes();
    const uint64_t row = uint64_t(kDims.x) * 8 * 8 * vb, brick = 8 * 8 * 8 * vb;
    // 3 rows of bricks (7 regions a layer), 3 bricks of a row (9 x 20), one brick (26 x 20).
    const std::pair<uint64_t, int64_t> shapes[] = {
        {3 * row, 7}, {3 * brick, 9 * 20}, {brick, 26 * 20}};
    for (const auto& [bytes, regions] : shapes) {
        ConvertOptions small = o;
        small.memoryBytes = whole.plan.fixedBytes + 2 * bytes;
        ConvertStats st;
        const fs::path out = tmp.path / ("r" + std::to_string(regions));
        convertVolume(reader, out, small, &st);
        EXPECT_EQ(st.plan.regionsPerLayer, regions);
        EXPECT_EQ(st.plan.threads, 2u);
        EXPECT_LE(st.plan.fixedBytes + 2 * st.plan.regionBytes, small.memoryBytes);
        EXPECT_TRUE(storeFiles(out) == ref) << regions << " regions a layer";
    }
}

INSTANTIATE_TEST_SUITE_P(
    Converter, InRegions,
    ::testing::Values(Case{SampleType::UInt8, 1, BrickLayout::Shards, ColourTransformChoice::None},
                      Case{SampleType::UInt8, 1, BrickLayout::Files, ColourTransformChoice::None},
                      Case{SampleType::UInt16, 1, std::nullopt, ColourTransformChoice::None},
                      Case{SampleType::UInt8, 3, BrickLayout::Shards, ColourTransformChoice::Auto},
                      Case{SampleType::UInt8, 3, BrickLayout::Files, ColourTransformChoice::Auto}));

namespace {
// Slices generated on demand: a reader that cannot read regions.
io::GeneratedReader slicesOnly() {
    io::VolumeInfo info;
    info.dims = {512, 512, 64};
    info.format = "generated";
    return io::GeneratedReader(
        info,
        [](int64_t z, std::span<std::byte> s) { std::fill(s.begin(), s.end(), std::byte(z)); },
        "slices.gen");
}
}  // namespace

TEST(Converter, InputThatCannotBeReadInPartsMustFitTwoSlabs) {
    test::TempDir tmp;
    auto reader = slicesOnly();
    auto o = test::quiet(3, 3);  // slabs of 8 slices of 512 x 512: 2 MiB
    o.threads = 1;
    o.memoryBytes = fixedBytes(reader, o) + 2 * (uint64_t{2} << 20) - 1;
    try {
        convertVolume(reader, tmp.path / "s", o);
        FAIL() << "converted";
    } catch (const ValueError& e) {
        EXPECT_NE(std::string(e.what()).find("slices.gen: generated input cannot be read in parts"),
                  std::string::npos)
            << e.what();
    }
    EXPECT_FALSE(fs::exists(tmp.path / "s"));
    EXPECT_FALSE(fs::exists(tmp.path / "s.partial"));
    o.memoryBytes += 1;
    ConvertStats st;
    convertVolume(reader, tmp.path / "s", o, &st);
    EXPECT_EQ(st.plan.regionsPerLayer, 1);
}

TEST(Converter, ABoundBelowTwoBricksCodesWithFewerThreadsOrIsRefused) {
    test::TempDir tmp;
    auto reader = volume(SampleType::UInt8, 1);
    auto o = options(BrickLayout::Shards);
    o.threads = 1;
    const uint64_t one = fixedBytes(reader, o) + 2 * 8 * 8 * 8;  // 1 thread, two one-brick regions
    o.memoryBytes = one - 1;
    EXPECT_THROW(convertVolume(reader, tmp.path / "s", o), ValueError);
    EXPECT_FALSE(fs::exists(tmp.path / "s.partial"));
    o.memoryBytes = one;
    ConvertStats st;
    convertVolume(reader, tmp.path / "s", o, &st);
    EXPECT_EQ(st.plan.regionsPerLayer, 26 * 20);
    EXPECT_EQ(st.plan.threads, 1u);
    // Two threads asked for: the bound has room for one.
    o.threads = 2;
    convertVolume(reader, tmp.path / "t", o, &st);
    EXPECT_EQ(st.plan.threads, 1u);
    EXPECT_LE(st.plan.fixedBytes + 2 * st.plan.regionBytes, o.memoryBytes);
    EXPECT_TRUE(storeFiles(tmp.path / "t") == storeFiles(tmp.path / "s"));
}

TEST(Converter, TheColourTransformsTrialSpansRegions) {
    // 8 bricks in a row: the first of independent random channels (the transform codes it
    // larger), the other 7 grey noise (it codes them far smaller): decided on all 8, the
    // transform stays; on the first region's brick alone it would not.
    io::VolumeInfo info;
    info.dims = {64, 8, 8};
    info.format = "memory";
    info.channels = io::defaultChannels(3, io::Interpretation::Rgb);
    info.interpretation = io::Interpretation::Rgb;
    std::vector<std::byte> data(size_t(info.totalBytes()));
    std::mt19937 rng(3);
    for (size_t v = 0; v < data.size() / 3; ++v) {
        const bool grey = v % 64 >= 8;
        const auto g = std::byte(rng());
        for (size_t c = 0; c < 3; ++c) data[v * 3 + c] = grey ? g : std::byte(rng());
    }
    io::MemoryReader reader(info, std::move(data));
    test::TempDir tmp;
    auto o = test::quiet(3, 3);
    o.colourTransform = ColourTransformChoice::Auto;
    o.threads = 1;  // (two would give way to regions of the whole row)
    for (auto layout : {BrickLayout::Files, BrickLayout::Shards}) {
        o.layout = layout;
        o.memoryBytes = kDefaultConvertMemoryMb << 20;
        ConvertStats whole;
        const std::string name = layout == BrickLayout::Files ? "files" : "shards";
        const Manifest m = convertVolume(reader, tmp.path / name, o, &whole);
        EXPECT_TRUE(m.rct);
        o.memoryBytes = whole.plan.fixedBytes + 2 * 8 * 8 * 8 * 3;
        ConvertStats st;
        convertVolume(reader, tmp.path / (name + "1"), o, &st);
        EXPECT_EQ(st.plan.regionsPerLayer, 8);
        EXPECT_TRUE(storeFiles(tmp.path / (name + "1")) == storeFiles(tmp.path / name)) << name;
    }
}

namespace {
// Shares 0..count-1 of reader's convert with o, one after the other, merged into dir; the
// shards each share coded.
std::vector<size_t> convertInShares(io::VolumeReader& reader, const ConvertOptions& o, int count,
                                    const fs::path& dir) {
    Manifest m = planConvert(reader, o);
    StoreOutput out(dir, false);
    std::vector<SharePart> parts;
    std::vector<size_t> shards;
    for (int i = 0; i < count; ++i) {
        parts.push_back(convertShare(reader, m, out.dir(), o, {i, count}));
        shards.push_back(parts.back().shards.size());
    }
    finishShares(m, out.dir(), o, parts, {});
    m.saveAtomic(out.dir());
    out.commit();
    return shards;
}
}  // namespace

TEST(Converter, SharesInRegionsWriteTheOneProcessStore) {
    // What `mpirun -np N voxwall convert` runs, in one process: N shares, then the merge; the
    // store is the one process's, whole slabs. 3 shares take a layer of 16 shards each, 7 cut
    // layers of shards, both under a bound of 3-brick regions; 48 shares: a shard each, read
    // as one region.
    test::TempDir tmp;
    auto reader = volume(SampleType::UInt8, 1);
    auto o = options(BrickLayout::Shards);
    o.depth = 6;  // bricks of 4x3x1, 51 x 53 a layer; 3 layers of 4 x 4 shards
    o.levels = 0;
    o.threads = 1;
    convertVolume(reader, tmp.path / "one", o);
    Manifest m = planConvert(reader, o);
    o.memoryBytes = planRegions(reader, o, m, true).fixedBytes + 2 * 3 * 4 * 3 * 1;
    EXPECT_EQ(planRegions(reader, o, m, true).regionsPerLayer, 17 * 53);  // 3 bricks a region
    const auto a = storeFiles(tmp.path / "one");
    EXPECT_GT(a.size(), 4u);
    for (int count : {3, 7, 48}) {
        const fs::path dir = tmp.path / std::to_string(count);
        if (count == 48) o.memoryBytes = kDefaultConvertMemoryMb << 20;  // one region a shard
        const auto shards = convertInShares(reader, o, count, dir);
        size_t stored = 0;
        for (int i = 0; i < count; ++i) {
            const ShareShards s = shareShards(m, {i, count});
            EXPECT_EQ(s.end - s.first, 48 * (i + 1) / count - 48 * i / count);
            EXPECT_LE(shards[size_t(i)], size_t(s.end - s.first));
            if (count < 48) {
                EXPECT_GT(shards[size_t(i)], 0u) << i << " of " << count;
            }
            stored += shards[size_t(i)];
        }
        EXPECT_EQ(stored, size_t(std::count_if(a.begin(), a.end(), [](const auto& f) {
                      return f.first.starts_with("bricks/s-");
                  })));
        EXPECT_TRUE(storeFiles(dir) == a) << count << " shares";
    }
}

TEST(Converter, SharesOfAnInputReadOnlyInSlicesCodeTheirShardsOfEachLayer) {
    // Every share with shards in a layer reads the whole layer, once, and codes its own.
    test::TempDir tmp;
    io::VolumeInfo info;
    info.dims = {96, 80, 20};
    info.format = "generated";
    io::GeneratedReader reader(
        info,
        [](int64_t z, std::span<std::byte> s) {
            for (size_t i = 0; i < s.size(); ++i) s[i] = std::byte((i * 7 + size_t(z) * 3) % 251);
        },
        "slices.gen");
    auto o = test::quiet(6, 0);  // bricks of 2x2x1: 48 x 40 x 20, 3 x 3 x 2 shards
    o.layout = BrickLayout::Shards;
    o.threads = 1;
    o.topVoxels = 64;
    convertVolume(reader, tmp.path / "one", o);
    const auto shards = convertInShares(reader, o, 5, tmp.path / "five");
    EXPECT_EQ(shards, (std::vector<size_t>{3, 4, 3, 4, 4}));  // of 18
    EXPECT_TRUE(storeFiles(tmp.path / "five") == storeFiles(tmp.path / "one"));
}

TEST(Converter, ALayersRunsOfSharesTileItsShardsInOrder) {
    // The volume's shards at depth 5 (16^3 bricks a shard): 2 x 2 x 3 of them, 4 a layer of
    // shards, 16 brick layers each. Each layer's shards are cut among the shares holding some of
    // it into consecutive runs, in share order, that together are the layer.
    Manifest m;
    m.dims = {100, 90, 150};
    m.depth = 5;
    m.levels = 1;
    m.brickSize = brickSizeFor(m.dims, m.depth, m.levels);  // 4 x 4 x 6: 25 x 23 x 25 bricks
    m.layout = BrickLayout::Shards;
    m.sharded.shardDepth = 4;
    for (int count : {1, 3, 5, 12, 13}) {
        for (int64_t gz = 0; gz < 25; ++gz) {
            int64_t at = 0;
            for (int i = 0; i < count; ++i) {
                const ShareShards s = shareShards(m, {i, count});
                const auto run = s.layerRun(gz);
                // Exactly the run's shards of the layer are the share's.
                for (int64_t k = 0; k < 4; ++k)
                    EXPECT_EQ(s.holds({k % 2, k / 2, gz / 16}), k >= run.a && k < run.b)
                        << count << " shares, share " << i << ", layer " << gz << ", shard " << k;
                if (run.empty()) continue;
                EXPECT_EQ(run.a, at) << count << " shares, share " << i << ", layer " << gz;
                at = run.b;
            }
            EXPECT_EQ(at, 4) << count << " shares, layer " << gz;
        }
    }
}
