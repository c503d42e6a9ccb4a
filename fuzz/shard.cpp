// fuzz/shard.cpp — the binary index of a sharded store (src/store BrickIndex): the shard table
// (bricks/index.vxi) and a shard file (bricks/s-0-0-0.vxs: bricks, records, footer).
//
// The first input byte picks what the rest is: even, a shard file of a one-shard store (16^3
// uint8 voxels, depth 2, 1 level; the table's entry says the input's size and the brick count
// its footer claims); odd, the shard table of a store of depth 4 with shard depth 2 (the
// manifest's counts are what the input's entries add up to, so the parser's own checks, not the
// totals, decide). A store it accepts is then read whole, every level, through VolumeStore:
// every offset and size the index gave must stay inside the file, and errors must be voxwall's.
#include <cstdint>
#include <cstring>
#include <span>

#include "FuzzSupport.h"
#include "voxwall/core/FileUtil.h"
#include "voxwall/store/BrickIndex.h"
#include "voxwall/store/VolumeStore.h"

using namespace voxwall;
using namespace voxwall::store;

namespace {

uint32_t u32At(std::span<const uint8_t> in, size_t at) {
    uint32_t v = 0;
    for (size_t i = 0; i < 4 && at + i < in.size(); ++i) v |= uint32_t(in[at + i]) << (8 * i);
    return v;
}

Manifest baseManifest(int depth) {
    Manifest m;
    m.dims = {16, 16, 16};
    m.depth = depth;
    m.levels = 1;
    m.brickSize = brickSizeFor(m.dims, m.depth, m.levels);
    m.layout = BrickLayout::Shards;
    m.formatVersion = kFormatVersionShards;
    m.sharded.shardDepth = 2;
    m.sharded.maxValue = 255;
    return m;
}

void readWhole(const std::filesystem::path& dir) {
    const VolumeStore s(dir);
    for (int k = 0; k <= s.manifest().maxLevel(); ++k) s.readLevel(k, nullptr, 1);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    if (size < 1) return 0;
    const std::span<const uint8_t> in(data + 1, size - 1);
    const auto dir = fuzz::scratchDir() / "shard-store";
    std::filesystem::create_directories(dir / "bricks");
    fuzz::expectOnlyInputErrors([&] {
        if (data[0] % 2 == 0) {
            Manifest m = baseManifest(2);
            ShardEntry e;
            e.cell = {0, 0, 0};
            e.bricks = std::clamp<uint32_t>(in.size() >= 24 ? u32At(in, in.size() - 24) : 1, 1, 64);
            e.maxValue = 255;
            e.fileBytes = in.size();
            m.sharded.shards = 1;
            m.sharded.bricks = e.bricks;
            m.sharded.levelBytes = {0, 0};
            fuzz::writeInput(in, "shard-store/bricks/s-0-0-0.vxs");
            const auto table = encodeShardTable(2, m.shardGrid(), {e});
            fuzz::writeInput({reinterpret_cast<const uint8_t*>(table.data()), table.size()},
                             "shard-store/bricks/index.vxi");
            m.saveAtomic(dir);
        } else {
            Manifest m = baseManifest(4);
            // The entries' own counts, added without overflow: the table's checks decide.
            const uint64_t shards = in.size() >= kShardTableHeader
                                        ? (in.size() - kShardTableHeader) / kShardTableEntry
                                        : 0;
            uint64_t bricks = 0;
            for (uint64_t i = 0; i < shards && i < 64; ++i)
                bricks += u32At(in, size_t(kShardTableHeader + i * kShardTableEntry + 8));
            m.sharded.shards = std::min<uint64_t>(shards, 64);
            m.sharded.bricks = std::min<uint64_t>(bricks, uint64_t(m.bricksTotal()));
            m.sharded.levelBytes = {0, 0};
            fuzz::writeInput(in, "shard-store/bricks/index.vxi");
            m.saveAtomic(dir);
        }
        readWhole(dir);
    });
    return 0;
}
