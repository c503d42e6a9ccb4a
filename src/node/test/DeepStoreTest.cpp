// A deep, sparse store (depth 12: 4096^3 grid cells, 256^3 shard cells; three shards stored):
// opened, its bricks found, its empty-space map made and the whole wall planned at a cost of what
// it holds, not of its grid (counted: index bytes read and held, map cells, bricks touched).
#include <gtest/gtest.h>

#include <algorithm>
#include <fstream>

#include "voxwall/core/FileUtil.h"
#include "voxwall/node/LevelVolumes.h"
#include "voxwall/store/BrickFile.h"
#include "voxwall/store/BrickIndex.h"
#include "voxwall/store/VolumeStore.h"
#include "voxwall/test/TempDir.h"
#include "voxwall/view/WallPlan.h"
#include "voxwall/wall/Wall.h"

using namespace voxwall;
namespace fs = std::filesystem;

namespace {

void writeBytes(const fs::path& p, std::span<const std::byte> b) {
    std::ofstream out(p, std::ios::binary | std::ios::trunc);
    out.write(reinterpret_cast<const char*>(b.data()), std::streamsize(b.size()));
}

}  // namespace

TEST(DeepStore, ASparseDepth12StoreOpensAndPlansWithinACountedBound) {
    test::TempDir tmp;
    const fs::path dir = tmp.path / "deep";
    fs::create_directories(dir / "bricks");
    store::Manifest m;
    m.dims = {65536, 65536, 16384};  // 2^46 voxels
    m.depth = store::kMaxDepth;
    ASSERT_EQ(m.depth, 12);
    m.levels = 2;
    m.brickSize = store::brickSizeFor(m.dims, m.depth, m.levels);
    ASSERT_EQ(m.brickSize, (Vec3i{16, 16, 4}));
    m.layout = store::BrickLayout::Shards;
    m.formatVersion = store::kFormatVersionUpperIndex;
    m.sharded.shardDepth = 4;
    ASSERT_EQ(m.shardGrid(), 256);
    // The levels above the bricks, down to 64 x 64 x 16: nothing stored (all zero).
    m.upperLevels.resize(size_t(store::upperLevelCount(m.dims, m.levels)));
    ASSERT_EQ(m.maxLevel(), 10);

    // Three shards far apart, 5 bricks each (all 7), one real brick's bytes repeated.
    std::vector<int16_t> values(size_t(m.brickSize.product()), 7);
    const auto enc = store::encodeBrick(values, m.brickSize, m.levels, SampleType::UInt8, 0, 1);
    const Vec3i cells[] = {{0, 0, 0}, {100, 37, 200}, {255, 255, 255}};
    std::vector<store::ShardEntry> table;
    for (const Vec3i& c : cells) {
        std::vector<std::byte> shard;
        std::vector<store::BrickRecord> records;
        for (int64_t i = 0; i < 5; ++i) {
            store::BrickRecord r;
            r.index = c * 16 + Vec3i{i * 3, i, 15 - i};
            r.minValue = r.maxValue = 7;
            r.offset = shard.size();
            for (int k = 0; k <= m.levels; ++k) r.prefixBytes.push_back(enc.header.prefixBytes(k));
            records.push_back(r);
            shard.insert(shard.end(), enc.bytes.begin(), enc.bytes.end());
        }
        std::sort(records.begin(), records.end(), [](const auto& a, const auto& b) {
            return std::tuple(a.index.z, a.index.y, a.index.x) <
                   std::tuple(b.index.z, b.index.y, b.index.x);
        });
        // Grid order in the file too: offsets ascend with the records.
        for (size_t i = 0; i < records.size(); ++i) records[i].offset = i * enc.bytes.size();
        const auto index = store::encodeShardIndex(records, shard.size(), m);
        shard.insert(shard.end(), index.begin(), index.end());
        writeBytes(dir / store::shardFileName(c), shard);
        store::ShardEntry e;
        e.cell = c;
        e.bricks = 5;
        e.minValue = e.maxValue = 7;
        e.fileBytes = shard.size();
        table.push_back(e);
    }
    m.sharded.shards = 3;
    m.sharded.bricks = 15;
    m.sharded.minValue = m.sharded.maxValue = 7;
    for (int k = 0; k <= m.levels; ++k)
        m.sharded.levelBytes.push_back(15 * enc.header.prefixBytes(k));
    writeBytes(dir / store::shardTableFileName(), store::encodeShardTable(4, 256, table));
    m.saveAtomic(dir);

    const store::VolumeStore s(dir);
    const auto& index = s.index();
    const uint64_t record = store::shardRecordBytes(m.levels, 1);
    EXPECT_EQ(index.stats().bytesRead, 32 + 3 * 32 + 5 * record + 32);  // table, shard 0's index
    EXPECT_LT(s.manifestBytes(), 4096u);

    // The whole volume's bricks: 2^36 cells, of which the 15 stored are found through the 3
    // stored shards (every index read once), not by visiting 256^3 shard cells.
    uint64_t empty = 0;
    const auto all = index.touching(m.volumeBox(), &empty);
    EXPECT_EQ(all.size(), 15u);
    EXPECT_EQ(empty, (uint64_t{1} << 36) - 15);
    EXPECT_EQ(index.stats().shardsLoaded, 3u);
    EXPECT_EQ(index.stats().recordsHeld, 15u);
    EXPECT_LT(index.stats().bytesHeld, 64u << 10);
    for (size_t i = 1; i < all.size(); ++i) {  // grid order
        const Vec3i a = all[i - 1]->index, b = all[i]->index;
        EXPECT_LT(std::tuple(a.z, a.y, a.x), std::tuple(b.z, b.y, b.x));
    }
    // A box inside the second shard finds its bricks alone; one brick of it reads as stored.
    const Box3i shard1 = m.brickBox(cells[1] * 16);
    EXPECT_EQ(index.touching(Box3i{shard1.lo, shard1.lo + m.brickSize * 16}).size(), 5u);
    store::ReadStats rs;
    const auto v = s.readBox(0, m.brickBox(cells[1] * 16 + Vec3i{0, 0, 15}), &rs);
    EXPECT_EQ(rs.bricksRead, 1u);
    EXPECT_TRUE(
        std::all_of(v.data.begin(), v.data.end(), [](std::byte b) { return b == std::byte{7}; }));

    // The empty-space map: cells of 32^3 bricks (128^3 of them), not 4096^3.
    EXPECT_EQ(node::emptySpaceCoarsening(m), 5);
    const auto map = node::emptySpaceMap(index);
    EXPECT_EQ(map.grid(), (Vec3i{128, 128, 128}));
    EXPECT_LE(map.grid().product(), node::kMaxEmptySpaceCells);
    const auto visible =
        map.visibility([](const uint32_t*, const uint32_t* hi) { return hi[0] > 0; });
    auto at = [&](Vec3i c) { return visible[size_t((c.z * 128 + c.y) * 128 + c.x)]; };
    EXPECT_EQ(at({50, 18, 100}), 1);  // bricks (1600, 592, 3200)..: the second shard
    EXPECT_EQ(at({64, 64, 64}), 0);   // far from every one
    EXPECT_EQ(at({127, 127, 127}), 1);

    // The whole wall, planned: every tile within the budget, reading the 3 shards' indexes only.
    const auto plan = view::planWall(index, wall::Wall::preset("hiperwall"), view::ViewParams{},
                                     view::PlanOptions{});
    EXPECT_GT(plan.tilesWithData, 0);
    int bricks = 0;
    for (const auto& t : plan.tiles) {
        EXPECT_FALSE(t.overBudget) << t.col << "," << t.row;
        bricks += t.bricks;
    }
    EXPECT_GE(bricks, 15);  // every stored brick is on some tile (some on two)
    EXPECT_EQ(index.stats().shardsLoaded, 3u);
    // The coarsest level reads as zeros (nothing above the bricks was stored).
    const auto top = s.readLevel(m.maxLevel());
    EXPECT_EQ(top.box.size(), (Vec3i{64, 64, 16}));
    EXPECT_TRUE(std::all_of(top.data.begin(), top.data.end(),
                            [](std::byte b) { return b == std::byte{0}; }));
}
