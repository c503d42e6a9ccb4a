// The shards layout: the same samples as one file a brick at every level and box, a manifest
// without a brick list, a binary index read per shard and checked as untrusted, and an open of a
// ten-million-brick store that reads and holds what one shard needs.
#include <gtest/gtest.h>

#include <cstring>
#include <fstream>
#include <functional>

#include "StoreTestUtil.h"
#include "voxwall/core/Error.h"
#include "voxwall/core/FileUtil.h"
#include "voxwall/store/BrickFile.h"
#include "voxwall/store/BrickIndex.h"
#include "voxwall/store/OctantPath.h"
#include "voxwall/store/ProgressiveBox.h"
#include "voxwall/store/VolumeStore.h"

using namespace voxwall;
using namespace voxwall::test;
namespace fs = std::filesystem;

namespace {

// nch interleaved channels: channel c of voxel i is the blob's sample shifted by 37 c; outside
// the blob every 97th voxel is 1, so that bricks everywhere are stored and some are empty.
std::vector<std::byte> channelBlob(Vec3i d, SampleType t, int nch, uint32_t seed) {
    auto one = blobVolume(d, t, seed);
    const size_t sbytes = sampleBytes(t);
    for (size_t i = 0; i < size_t(d.product()); i += 97)
        if (one[i * sbytes] == std::byte{0} && (sbytes == 1 || one[i * sbytes + 1] == std::byte{0}))
            one[i * sbytes] = std::byte{1};
    if (nch == 1) return one;
    const size_t sb = sampleBytes(t), n = size_t(d.product());
    std::vector<std::byte> out(n * sb * size_t(nch));
    for (size_t i = 0; i < n; ++i)
        for (int c = 0; c < nch; ++c)
            for (size_t b = 0; b < sb; ++b)
                out[(i * size_t(nch) + size_t(c)) * sb + b] =
                    b == 0 && one[i * sb] != std::byte{0}
                        ? std::byte(uint8_t(uint8_t(one[i * sb]) + 37 * c) | 1)
                        : one[i * sb + b];
    return out;
}

io::MemoryReader reader(Vec3i d, SampleType t, int nch, uint32_t seed) {
    io::VolumeInfo info;
    info.dims = d;
    info.sampleType = t;
    info.format = "memory";
    info.interpretation = nch == 1 ? io::Interpretation::Grey : io::Interpretation::Multichannel;
    info.channels.resize(size_t(nch));
    return io::MemoryReader(info, channelBlob(d, t, nch, seed));
}

store::Manifest convert(Vec3i d, SampleType t, int nch, store::BrickLayout layout,
                        const fs::path& out, int depth = 5, int levels = 2) {
    auto r = reader(d, t, nch, 11);
    auto opt = quiet(depth, levels);
    opt.layout = layout;
    opt.topVoxels = 2000;
    return store::convertVolume(r, out, opt);
}

std::vector<std::byte> fileBytes(const fs::path& p) {
    std::ifstream in(p, std::ios::binary);
    const std::vector<char> c{std::istreambuf_iterator<char>(in), {}};
    std::vector<std::byte> b(c.size());
    if (!c.empty()) std::memcpy(b.data(), c.data(), c.size());
    return b;
}

void writeBytes(const fs::path& p, std::span<const std::byte> b) {
    std::ofstream out(p, std::ios::binary | std::ios::trunc);
    out.write(reinterpret_cast<const char*>(b.data()), std::streamsize(b.size()));
}

size_t filesIn(const fs::path& dir) {
    size_t n = 0;
    for ([[maybe_unused]] const auto& e : fs::directory_iterator(dir)) ++n;
    return n;
}

void put64(std::vector<std::byte>& b, size_t at, uint64_t v) {
    for (int i = 0; i < 8; ++i) b[at + size_t(i)] = std::byte((v >> (8 * i)) & 0xff);
}
void put32(std::vector<std::byte>& b, size_t at, uint32_t v) {
    for (int i = 0; i < 4; ++i) b[at + size_t(i)] = std::byte((v >> (8 * i)) & 0xff);
}
uint64_t get64(const std::vector<std::byte>& b, size_t at) {
    uint64_t v = 0;
    for (int i = 0; i < 8; ++i) v |= uint64_t(uint8_t(b[at + size_t(i)])) << (8 * i);
    return v;
}

/// Opens the store and reads a level; the message of the FormatError it stops with, or "".
std::string readError(const fs::path& dir, int level) {
    try {
        store::VolumeStore s(dir);
        s.readLevel(level);
    } catch (const FormatError& e) {
        return e.what();
    }
    return "";
}

}  // namespace

struct LayoutCase {
    SampleType type;
    int channels;
};

class ShardsLayout : public ::testing::TestWithParam<LayoutCase> {};

TEST_P(ShardsLayout, ReadsTheSameSamplesAsOneFileABrick) {
    const auto [type, nch] = GetParam();
    const Vec3i d{70, 69, 67};  // odd dims; depth 5: 2x2x2 shards of 16^3 cells, some cut
    TempDir tmp;
    const auto mf = convert(d, type, nch, store::BrickLayout::Files, tmp.path / "f");
    const auto ms = convert(d, type, nch, store::BrickLayout::Shards, tmp.path / "s");
    ASSERT_EQ(ms.layout, store::BrickLayout::Shards);
    EXPECT_EQ(ms.formatVersion, store::kFormatVersionUpperIndex);
    EXPECT_TRUE(ms.bricks.empty());
    EXPECT_EQ(ms.storedBricks(), mf.storedBricks());
    EXPECT_EQ(ms.sharded.shards, 8u);
    EXPECT_EQ(ms.valueMax(), mf.valueMax());
    for (int k = 0; k <= mf.levels; ++k) EXPECT_EQ(ms.bytesForLevel(k), mf.bytesForLevel(k)) << k;
    // No brick list in the manifest, not even above the bricks: 8 shards, the table and a file a
    // level above the bricks instead of a file a brick.
    const auto j = store::Manifest::load(tmp.path / "s").toJson();
    EXPECT_FALSE(j.contains("bricks"));
    EXPECT_EQ(j["layout"]["kind"], "shards");
    ASSERT_EQ(ms.maxLevel(), mf.maxLevel());
    ASSERT_GT(ms.maxLevel(), ms.levels);
    uint64_t upperBricks = 0;
    for (int k = ms.levels + 1; k <= ms.maxLevel(); ++k) {
        const auto& l = j["upper_levels"]["levels"][size_t(k - ms.levels - 1)];
        EXPECT_TRUE(l["bricks"].is_number_unsigned()) << l.dump();
        EXPECT_EQ(l["bricks"], mf.upperLevel(k).bricks.size());
        EXPECT_EQ(ms.bytesForLevel(k), mf.bytesForLevel(k)) << k;
        upperBricks += mf.upperLevel(k).stored;
    }
    EXPECT_EQ(filesIn(tmp.path / "s" / "bricks"), ms.filesStored());
    EXPECT_EQ(ms.filesStored(), 8 + 1 + uint64_t(ms.maxLevel() - ms.levels));
    EXPECT_EQ(filesIn(tmp.path / "f" / "bricks"), mf.bricks.size() + upperBricks);
    EXPECT_EQ(ms.indexBytes(), 32 + 8 * (32 + 32) +
                                   ms.storedBricks() * store::shardRecordBytes(ms.levels, nch) +
                                   upperBricks * 32 + uint64_t(ms.maxLevel() - ms.levels) * 32);

    store::VolumeStore sf(tmp.path / "f"), ss(tmp.path / "s");
    EXPECT_EQ(ss.index().stats().shardsLoaded, 1u);  // the first brick's, checked at open
    for (int k = 0; k <= mf.maxLevel(); ++k) {
        store::ReadStats a, b;
        EXPECT_EQ(ss.readLevel(k, &a).data, sf.readLevel(k, &b).data) << "level " << k;
        EXPECT_EQ(a, b) << "level " << k;  // the same bricks and bytes, packed or not
    }
    // A level's index is read once, when a brick of it is first asked for.
    EXPECT_EQ(ss.index().stats().shardsLoaded, 8u + uint64_t(ms.maxLevel() - ms.levels));
    // A box across the shard borders (16 bricks of 4 voxels: x = 64) at every brick level.
    const Box3i box{{40, 3, 20}, {69, 50, 40}};
    for (int k = 0; k <= mf.levels; ++k) {
        store::ReadStats a, b;
        EXPECT_EQ(ss.readBox(k, box, &a).data, sf.readBox(k, box, &b).data) << "level " << k;
        EXPECT_EQ(a, b);  // the same bricks and prefix bytes, one pread each
    }
    store::ProgressiveBox ps(ss, box, mf.levels), pf(sf, box, mf.levels);
    ps.refineTo(0);
    pf.refineTo(0);
    EXPECT_EQ(ps.volume().data, pf.volume().data);
}

INSTANTIATE_TEST_SUITE_P(Types, ShardsLayout,
                         ::testing::Values(LayoutCase{SampleType::UInt8, 1},
                                           LayoutCase{SampleType::UInt16, 1},
                                           LayoutCase{SampleType::UInt8, 3}));

TEST(Shards, DefaultFromDepthSixAndTheSameBytesEveryRun) {
    const Vec3i d{130, 70, 66};
    TempDir tmp;
    auto r = reader(d, SampleType::UInt8, 1, 3);
    auto opt = quiet(6, 1);
    const auto m = store::convertVolume(r, tmp.path / "a", opt);
    EXPECT_EQ(m.layout, store::BrickLayout::Shards);
    opt.depth = 5;
    EXPECT_EQ(store::convertVolume(r, tmp.path / "f", opt).layout, store::BrickLayout::Files);
    // Parallel coding, appended in grid order: the same shard bytes every time.
    opt.depth = 6;
    opt.threads = 2;
    store::convertVolume(r, tmp.path / "b", opt);
    for (const auto& e : fs::directory_iterator(tmp.path / "a" / "bricks")) {
        const auto name = e.path().filename();
        EXPECT_EQ(fileBytes(e.path()), fileBytes(tmp.path / "b" / "bricks" / name)) << name;
    }
}

size_t openDescriptors() {
    size_t n = 0;
    for ([[maybe_unused]] const auto& e : fs::directory_iterator("/proc/self/fd")) ++n;
    return n;
}

// A sharded store keeps the files it reads from open: a level's hundreds of brick reads open
// each shard once (then one pread a brick), and reading again opens nothing. A files-layout
// store opens a brick's file at each read.
TEST(Shards, AShardIsOpenedOnceForAllItsBricks) {
    const Vec3i d{70, 69, 67};  // depth 5: 8 shards
    TempDir tmp;
    convert(d, SampleType::UInt8, 1, store::BrickLayout::Shards, tmp.path / "s");
    convert(d, SampleType::UInt8, 1, store::BrickLayout::Files, tmp.path / "f");
    store::VolumeStore ss(tmp.path / "s"), sf(tmp.path / "f");
    store::ReadStats a, b;
    const auto levelS = ss.readLevel(0, &a);
    EXPECT_GT(a.bricksRead, 1000u);
    EXPECT_EQ(ss.filesOpened(), 8u);
    ss.readLevel(1);
    EXPECT_EQ(ss.filesOpened(), 8u);
    EXPECT_EQ(sf.readLevel(0, &b).data, levelS.data);
    EXPECT_EQ(sf.filesOpened(), b.bricksRead);
}

// At most 16 files stay open a store: 24 shards, one stored brick each, read in one level leave
// at most 16 more descriptors open than before, and each shard was opened once.
TEST(Shards, AtMostSixteenShardsStayOpen) {
    const Vec3i d{256, 96, 32};  // depth 7, bricks of 2^3: shards of 32^3 voxels, 8 x 3 x 1
    std::vector<std::byte> v(size_t(d.product()));
    for (int64_t y = 0; y < 3; ++y)
        for (int64_t x = 0; x < 8; ++x)
            v[size_t((5 * d.y + 32 * y + 5) * d.x + 32 * x + 5)] = std::byte{200};
    io::VolumeInfo info;
    info.dims = d;
    info.sampleType = SampleType::UInt8;
    info.format = "memory";
    info.channels.resize(1);
    io::MemoryReader r(info, std::move(v));
    TempDir tmp;
    auto opt = quiet(7, 1);
    opt.layout = store::BrickLayout::Shards;
    const auto m = store::convertVolume(r, tmp.path / "s", opt);
    ASSERT_EQ(m.sharded.shards, 24u);
    ASSERT_EQ(m.storedBricks(), 24u);
    store::VolumeStore s(tmp.path / "s");
    const size_t before = openDescriptors();
    store::ReadStats st;
    const auto level = s.readLevel(0, &st);
    EXPECT_EQ(st.bricksRead, 24u);
    EXPECT_EQ(s.filesOpened(), 24u);
    EXPECT_LE(openDescriptors(), before + 16);
    EXPECT_EQ(level.data[size_t((5 * d.y + 64 + 5) * d.x + 96 + 5)], std::byte{200});
}

// The index of a store of 2 shards, edited: each edit is one FormatError naming the file it is
// in, raised before anything is read or allocated by what it says.
class HostileIndex : public ::testing::Test {
  protected:
    void SetUp() override {
        m = convert({70, 69, 67}, SampleType::UInt8, 1, store::BrickLayout::Shards, tmp.path / "s",
                    5, 2);
        table = fileBytes(tmp.path / "s" / store::shardTableFileName());
        store::VolumeStore s(tmp.path / "s");
        entries = s.index().shards();
        ASSERT_EQ(entries.size(), 8u);
        shardFile = tmp.path / "s" / store::shardFileName(entries[1].cell);
        shard = fileBytes(shardFile);
        record = store::shardRecordBytes(m.levels, 1);
        indexAt = shard.size() - store::kShardFooter - entries[1].bricks * record;
    }
    // Reads every level of every brick; the message of the error it stops with.
    std::string readAll() { return readError(tmp.path / "s", 0); }
    void expectShardError(std::vector<std::byte> bytes, const std::string& what) {
        writeBytes(shardFile, bytes);
        const std::string msg = readAll();
        EXPECT_NE(msg.find(shardFile.filename().string()), std::string::npos)
            << what << ": " << msg;
        EXPECT_NE(msg.find(what), std::string::npos) << msg;
        writeBytes(shardFile, shard);
    }
    void expectTableError(std::vector<std::byte> bytes, const std::string& what) {
        const fs::path file = tmp.path / "s" / store::shardTableFileName();
        writeBytes(file, bytes);
        const std::string msg = readAll();
        EXPECT_NE(msg.find("index.vxi"), std::string::npos) << what << ": " << msg;
        EXPECT_NE(msg.find(what), std::string::npos) << msg;
        writeBytes(file, table);
    }
    TempDir tmp;
    store::Manifest m;
    std::vector<std::byte> table, shard;
    std::vector<store::ShardEntry> entries;
    fs::path shardFile;
    uint64_t record = 0;
    size_t indexAt = 0;
};

TEST_F(HostileIndex, TheUneditedStoreReads) {
    EXPECT_EQ(readAll(), "");
}

TEST_F(HostileIndex, OffsetPastTheShard) {
    auto b = shard;
    put64(b, indexAt + 16, uint64_t(1) << 62);  // the first record's offset
    expectShardError(b, "run into the index");
    b = shard;
    put64(b, indexAt + record + 16, shard.size() - 10);  // the second: ends past the file
    expectShardError(b, "run into the index");
}

TEST_F(HostileIndex, OverlappingRecords) {
    auto b = shard;
    put64(b, indexAt + record + 16, get64(shard, indexAt + 16));  // the second on the first
    expectShardError(b, "overlap");
}

TEST_F(HostileIndex, RecordsOutOfOrderOrOutsideTheShard) {
    auto b = shard;
    put32(b, indexAt + record, 0);  // the second record's cell before the first's
    expectShardError(b, "out of order");
    b = shard;
    put32(b, indexAt, 4096);  // a cell outside the shard's 16^3
    expectShardError(b, "outside the shard");
}

TEST_F(HostileIndex, PrefixSizesThatGrowOrOverflow) {
    auto b = shard;
    put64(b, indexAt + 24 + 8, UINT64_MAX);  // level 1 larger than the whole brick
    expectShardError(b, "prefix_bytes[1]");
    b = shard;
    put64(b, indexAt + 24, UINT64_MAX);  // a brick of 2^64 - 1 bytes
    expectShardError(b, "prefix_bytes[0]");
}

TEST_F(HostileIndex, FooterAndSizesThatDisagree) {
    auto b = shard;
    put32(b, shard.size() - store::kShardFooter + 8, 0xffffffffu);  // brick count overflows
    expectShardError(b, "disagrees with the shard table");
    b = shard;
    b.resize(b.size() - 1);  // truncated
    expectShardError(b, "truncated or replaced");
}

TEST_F(HostileIndex, TableCountsThatOverflowOrDisagree) {
    auto b = table;
    const size_t e1 = size_t(store::kShardTableHeader + store::kShardTableEntry);
    put32(b, e1 + 8, 0xffffffffu);  // shard 1 holds 2^32 - 1 bricks
    expectTableError(b, "a shard holds 1..4096");
    b = table;
    put32(b, e1 + 8, entries[1].bricks + 1);  // one brick more than the shard holds
    expectTableError(b, "the manifest says");
    b = table;
    put64(b, e1 + 24, UINT64_MAX);  // a shard of 2^64 - 1 bytes
    expectTableError(b, "cannot hold");
    b = table;
    put64(b, e1, 0);  // shard 1 at shard 0's cell
    expectTableError(b, "out of order");
    b = table;
    b.resize(b.size() - 1);
    expectTableError(b, "shard table is");
}

// A sharded store's level above the bricks (level 2 of a 301 x 37 x 141 store of 1 level: a grid
// of 2 x 1 x 3 bricks), its file edited: each edit is one FormatError naming the file, raised
// before anything is read or allocated by what it says; so is a manifest whose totals of the level
// its grid cannot hold.
class HostileUpperIndex : public ::testing::Test {
  protected:
    void SetUp() override {
        auto r = reader({301, 37, 141}, SampleType::UInt8, 1, 5);
        auto opt = quiet(2, 1);
        opt.layout = store::BrickLayout::Shards;
        opt.topVoxels = 600;
        m = store::convertVolume(r, tmp.path / "s", opt);
        ASSERT_TRUE(m.upperPacked());
        ASSERT_EQ(m.maxLevel(), 4);
        ASSERT_EQ(m.upperGrid(2), (Vec3i{2, 1, 3}));
        bricks = m.upperLevel(2).stored;
        ASSERT_GE(bricks, 2u);
        file = tmp.path / "s" / store::upperLevelFileName(2);
        level = fileBytes(file);
        ASSERT_EQ(level.size(), m.upperFileBytes(2));
        indexAt = size_t(m.upperLevel(2).bytes);
        footerAt = level.size() - store::kUpperFooter;
        manifest = m.toJson();
    }
    // Reads level 2; the message of the error it stops with.
    std::string readLevel2() { return readError(tmp.path / "s", 2); }
    void expectError(std::vector<std::byte> bytes, const std::string& what) {
        writeBytes(file, bytes);
        const std::string msg = readLevel2();
        EXPECT_NE(msg.find("u2.vxs"), std::string::npos) << what << ": " << msg;
        EXPECT_NE(msg.find(what), std::string::npos) << msg;
        writeBytes(file, level);
    }
    void expectManifestError(const std::function<void(nlohmann::json&)>& edit,
                             const std::string& what) {
        auto j = manifest;
        edit(j["upper_levels"]["levels"][0]);
        try {
            store::Manifest::fromJson(j, tmp.path / "s" / "manifest.json");
            ADD_FAILURE() << what << ": accepted";
        } catch (const FormatError& e) {
            EXPECT_NE(std::string(e.what()).find("manifest.json"), std::string::npos) << e.what();
            EXPECT_NE(std::string(e.what()).find(what), std::string::npos) << e.what();
        }
    }
    TempDir tmp;
    store::Manifest m;
    nlohmann::json manifest;
    std::vector<std::byte> level;
    fs::path file;
    uint64_t bricks = 0;
    size_t indexAt = 0, footerAt = 0;
};

TEST_F(HostileUpperIndex, TheUneditedLevelReadsFromItsIndex) {
    EXPECT_EQ(readLevel2(), "");
    store::VolumeStore s(tmp.path / "s");
    const auto before = s.index().stats();
    store::ReadStats rs;
    s.readLevel(2, &rs);
    EXPECT_EQ(s.index().stats().bytesRead - before.bytesRead, bricks * 32 + 32);
    EXPECT_EQ(s.index().upperBricks(2).size(), bricks);
    EXPECT_EQ(rs.bricksRead, bricks);
    EXPECT_EQ(rs.bytesRead, m.bytesForLevel(2));
}

TEST_F(HostileUpperIndex, OffsetsPastTheIndexOrOverlapping) {
    auto b = level;
    put64(b, indexAt + 16, uint64_t(1) << 62);  // the first brick's offset
    expectError(b, "run into the index");
    b = level;
    put64(b, indexAt + 32 + 16, get64(level, indexAt + 16));  // the second on the first
    expectError(b, "overlap");
    b = level;
    put64(b, indexAt + 16, 1);  // a gap before the first: the last one runs into the index
    expectError(b, "run into the index");
}

TEST_F(HostileUpperIndex, CellsOutOfOrderOrOutsideTheGrid) {
    auto b = level;
    put64(b, indexAt + 32, get64(level, indexAt));  // the second at the first one's cell
    expectError(b, "out of order");
    b = level;
    put64(b, indexAt, 6);  // the grid has 6 cells
    expectError(b, "outside the level's");
}

TEST_F(HostileUpperIndex, SizesAndRangesThatOverflowOrDisagree) {
    auto b = level;
    put64(b, indexAt + 24, UINT64_MAX);  // a brick of 2^64 - 1 bytes
    expectError(b, "is not in");
    b = level;
    const size_t lastAt = indexAt + size_t(bricks - 1) * 32;
    put64(b, lastAt + 24, get64(level, lastAt + 24) - 1);  // the bricks leave a byte unused
    expectError(b, "do not");
    b = level;
    put32(b, indexAt + 8, 0xffffffffu);  // min above max
    expectError(b, "not inside the level's");
}

TEST_F(HostileUpperIndex, FooterAndFileSizeThatDisagree) {
    auto b = level;
    put64(b, footerAt + 16, UINT64_MAX);  // a count that overflows any size
    expectError(b, "disagrees with the manifest");
    b = level;
    put32(b, footerAt + 8, 3);  // another level's file
    expectError(b, "disagrees with the manifest");
    b = level;
    b.resize(b.size() - 1);
    expectError(b, "truncated or replaced");
}

TEST_F(HostileUpperIndex, ManifestTotalsTheGridCannotHold) {
    expectManifestError([](auto& l) { l["bricks"] = 7; }, "bricks");  // 6 cells
    expectManifestError([](auto& l) { l["bytes"] = uint64_t(1) << 62; }, "bytes");
    expectManifestError([](auto& l) { l["bytes"] = 1; }, "bytes");  // less than its headers
    expectManifestError([](auto& l) { l["min"] = 300; }, "min");
    expectManifestError(
        [](auto& l) {
            l["bricks"] = 0;
            l["bytes"] = 0;
        },
        "no stored bricks");
    expectManifestError([](auto& l) { l["bricks"] = nlohmann::json::array(); }, "bricks");
}

// A version-4 store (sharded, its levels above the bricks one file and one manifest record a
// brick), made from a files-layout store's levels above and a sharded store's shards: it reads the
// same samples at every level as the version-5 store of the same volume.
TEST(Shards, Version4StoresStillRead) {
    TempDir tmp;
    const Vec3i d{301, 37, 141};
    auto opt = quiet(2, 1);
    opt.topVoxels = 600;
    auto r = reader(d, SampleType::UInt8, 1, 5);
    opt.layout = store::BrickLayout::Files;
    const auto mf = store::convertVolume(r, tmp.path / "f", opt);
    opt.layout = store::BrickLayout::Shards;
    const auto ms = store::convertVolume(r, tmp.path / "s", opt);
    fs::copy(tmp.path / "s", tmp.path / "v4", fs::copy_options::recursive);
    auto j = ms.toJson();
    j["format_version"] = store::kFormatVersionShards;
    j["upper_levels"] = mf.toJson()["upper_levels"];
    for (int k = ms.levels + 1; k <= ms.maxLevel(); ++k) {
        fs::remove(tmp.path / "v4" / store::upperLevelFileName(k));
        for (const auto& b : mf.upperLevel(k).bricks)
            fs::copy_file(tmp.path / "f" / store::upperBrickFileName(k, b.index),
                          tmp.path / "v4" / store::upperBrickFileName(k, b.index));
    }
    const std::string text = j.dump();
    writeBytes(tmp.path / "v4" / "manifest.json", std::as_bytes(std::span(text)));
    const store::VolumeStore v4(tmp.path / "v4"), v5(tmp.path / "s");
    ASSERT_FALSE(v4.manifest().upperPacked());
    EXPECT_EQ(v4.manifest().formatVersion, 4);
    EXPECT_EQ(v4.manifest().filesStored(),
              mf.filesStored() - mf.bricks.size() + ms.sharded.shards + 1);
    for (int k = 0; k <= ms.maxLevel(); ++k) {
        store::ReadStats a, b;
        EXPECT_EQ(v4.readLevel(k, &a).data, v5.readLevel(k, &b).data) << "level " << k;
        EXPECT_EQ(a, b) << "level " << k;
        EXPECT_EQ(v4.manifest().bytesForLevel(k), ms.bytesForLevel(k)) << "level " << k;
    }
    EXPECT_EQ(v4.manifest().toJson()["format_version"], 4);  // kept as it is
}

// Ten million stored bricks in 4096 shards: opening reads the manifest, the 131 KB shard table
// and the first shard's index (to check its first brick), and holds one shard's records. Only
// shard 0 exists on disk: a read elsewhere names the missing shard instead of reading it.
TEST(Shards, TenMillionBricksOpenWithinTheMemoryBound) {
    TempDir tmp;
    const fs::path dir = tmp.path / "big";
    fs::create_directories(dir / "bricks");
    store::Manifest m;
    m.dims = {4096, 4096, 2048};
    m.depth = 8;
    m.levels = 2;
    m.brickSize = store::brickSizeFor(m.dims, m.depth, m.levels);  // 16 x 16 x 8
    m.layout = store::BrickLayout::Shards;
    m.formatVersion = store::kFormatVersionShards;
    m.sharded.shardDepth = 4;
    const uint64_t total = 10'000'000, shards = 4096;
    m.sharded.shards = shards;
    m.sharded.bricks = total;
    m.sharded.minValue = 7;
    m.sharded.maxValue = 7;

    // One real brick (all 7), its bytes repeated for every brick of shard 0.
    std::vector<int16_t> values(size_t(m.brickSize.product()), 7);
    const auto enc = store::encodeBrick(values, m.brickSize, m.levels, SampleType::UInt8, 0, 1);
    std::vector<store::ShardEntry> table;
    std::vector<store::BrickRecord> records;
    for (uint64_t s = 0; s < shards; ++s) {
        store::ShardEntry e;
        e.cell = {int64_t(s % 16), int64_t(s / 16 % 16), int64_t(s / 256)};
        e.bricks = uint32_t(total / shards + (s < total % shards ? 1 : 0));
        e.minValue = e.maxValue = 7;
        const uint64_t data = e.bricks * enc.bytes.size();
        e.fileBytes = data + e.bricks * store::shardRecordBytes(m.levels, 1) + store::kShardFooter;
        table.push_back(e);
    }
    std::vector<std::byte> shard0;
    for (uint32_t i = 0; i < table[0].bricks; ++i) {
        store::BrickRecord r;
        r.index = {int64_t(i % 16), int64_t(i / 16 % 16), int64_t(i / 256)};
        r.minValue = r.maxValue = 7;
        r.offset = shard0.size();
        for (int k = 0; k <= m.levels; ++k) r.prefixBytes.push_back(enc.header.prefixBytes(k));
        records.push_back(r);
        shard0.insert(shard0.end(), enc.bytes.begin(), enc.bytes.end());
    }
    const auto index = store::encodeShardIndex(records, shard0.size(), m);
    shard0.insert(shard0.end(), index.begin(), index.end());
    ASSERT_EQ(shard0.size(), table[0].fileBytes);
    m.sharded.levelBytes.assign(size_t(m.levels + 1), 0);
    for (int k = 0; k <= m.levels; ++k)
        m.sharded.levelBytes[size_t(k)] = total * enc.header.prefixBytes(k);
    writeBytes(dir / store::shardFileName({0, 0, 0}), shard0);
    writeBytes(dir / store::shardTableFileName(), store::encodeShardTable(4, 16, table));
    m.saveAtomic(dir);

    store::VolumeStore s(dir);
    const auto st = s.index().stats();
    EXPECT_EQ(s.manifest().storedBricks(), total);
    EXPECT_LT(s.manifestBytes(), 4096u);  // no brick list
    const uint64_t tableBytes = store::kShardTableHeader + shards * store::kShardTableEntry;
    EXPECT_EQ(st.bytesRead, tableBytes + index.size());
    EXPECT_EQ(st.shardsLoaded, 1u);
    EXPECT_EQ(st.recordsHeld, table[0].bricks);
    EXPECT_LT(st.bytesHeld + st.bytesRead + s.manifestBytes(), uint64_t(64) << 20);
    // A node's part inside shard 0 reads from it alone.
    const Box3i part{{0, 0, 0}, {256, 256, 64}};  // 16 x 16 x 8 bricks
    store::ReadStats rs;
    const auto v = s.readBox(0, part, &rs);
    EXPECT_EQ(rs.bricksRead, 16u * 16u * 8u);
    EXPECT_EQ(rs.bytesRead, 16u * 16u * 8u * enc.bytes.size());
    EXPECT_TRUE(
        std::all_of(v.data.begin(), v.data.end(), [](std::byte b) { return b == std::byte{7}; }));
    EXPECT_EQ(s.index().stats().shardsLoaded, 1u);
    // Shard 1 is listed but absent: reading there is an error naming it.
    try {
        s.readBox(0, {{256, 0, 0}, {260, 4, 4}});
        ADD_FAILURE() << "a missing shard read";
    } catch (const Error& e) {
        EXPECT_NE(std::string(e.what()).find("s-1-0-0.vxs"), std::string::npos) << e.what();
    }
}

// Depth 10 and 12 (past the old limit of 8): a small volume in bricks of 2^3 voxels converts,
// sharded by default, reads back lossless at level 0 and has every level of a depth-4 store.
TEST(Shards, DeepStoresConvertAndReadBack) {
    const Vec3i d{40, 36, 33};
    TempDir tmp;
    auto r = reader(d, SampleType::UInt8, 1, 9);
    const auto ref = store::convertVolume(r, tmp.path / "d4", quiet(4, 1));
    const auto want = channelBlob(d, SampleType::UInt8, 1, 9);
    for (int depth : {10, store::kMaxDepth}) {
        const auto m = store::convertVolume(r, tmp.path / std::to_string(depth), quiet(depth, 1));
        EXPECT_EQ(m.depth, depth);
        EXPECT_EQ(m.layout, store::BrickLayout::Shards);
        EXPECT_EQ(m.brickSize, (Vec3i{2, 2, 2}));
        EXPECT_LE(m.sharded.shards, 2u * 2u * 2u);  // 20 x 18 x 17 bricks in cubes of 16
        ASSERT_EQ(m.maxLevel(), ref.maxLevel());
        const store::VolumeStore s(tmp.path / std::to_string(depth));
        EXPECT_EQ(s.readLevel(0).data, want) << depth;
        for (int k = 1; k <= m.maxLevel(); ++k)
            EXPECT_EQ(s.readLevel(k).box.size(), m.levelDims(k)) << depth << " level " << k;
    }
}
