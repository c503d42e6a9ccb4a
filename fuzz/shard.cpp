// fuzz/shard.cpp — the binary index of a sharded store (src/store BrickIndex): the shard table
// (bricks/index.vxi) and a shard file (bricks/s-0-0-0.vxs: bricks, records, footer).
//
// The first input byte picks what the rest is, by its value mod 3: 0, a shard file of a one-shard
// store (16^3 uint8 voxels, depth 2, 1 level; the table's entry says the input's size and the
// brick count its footer claims); 1, the shard table of a store of depth 4 with shard depth 2
// (the manifest's counts are what the input's entries add up to, so the parser's own checks, not
// the totals, decide); 2, the packed file of a level above the bricks, bricks/u1.vxs of a
// 256 x 256 x 64 store of no wavelet levels (level 1: a grid of 2^3 bricks of 64 x 64 x 16; the
// manifest's brick count is what the input's footer claims, its byte total what the input's size
// leaves for them). A store it accepts is then read whole, every level (mode 2: level 1), through
// VolumeStore: every offset and size the index gave must stay inside the file, and errors must
// be voxwall's.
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

void readWhole(const std::filesystem::path& dir, int from = 0) {
    const VolumeStore s(dir);
    for (int k = from; k <= s.manifest().maxLevel(); ++k) s.readLevel(k, nullptr, 1);
}

uint64_t u64At(std::span<const uint8_t> in, size_t at) {
    return uint64_t(u32At(in, at)) | (uint64_t(u32At(in, at + 4)) << 32);
}

// Mode 2: a sharded store of no stored bricks whose one level above them is the input.
void writeUpperStore(std::span<const uint8_t> in, const std::filesystem::path& dir) {
    Manifest m;
    m.dims = {256, 256, 64};
    m.depth = 2;
    m.levels = 0;
    m.brickSize = brickSizeFor(m.dims, m.depth, m.levels);
    m.layout = BrickLayout::Shards;
    m.formatVersion = kFormatVersionUpperIndex;
    m.sharded.shardDepth = 2;
    m.sharded.levelBytes = {0};
    m.topVoxels = uint64_t(128 * 128 * 32);  // level 1 only
    UpperLevel u;
    u.stored = std::clamp<uint64_t>(in.size() >= 16 ? u64At(in, in.size() - 16) : 1, 1, 8);
    const uint64_t index = u.stored * kUpperRecordBytes + kUpperFooter;
    u.bytes = in.size() > index ? in.size() - index : 0;
    u.maxValue = 255;
    m.upperLevels = {u};
    fuzz::writeInput(in, "shard-store/bricks/u1.vxs");
    const auto table = encodeShardTable(2, m.shardGrid(), {});
    fuzz::writeInput({reinterpret_cast<const uint8_t*>(table.data()), table.size()},
                     "shard-store/bricks/index.vxi");
    m.saveAtomic(dir);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    if (size < 1) return 0;
    const std::span<const uint8_t> in(data + 1, size - 1);
    const auto dir = fuzz::scratchDir() / "shard-store";
    std::filesystem::create_directories(dir / "bricks");
    fuzz::expectOnlyInputErrors([&] {
        if (data[0] % 3 == 2) {
            writeUpperStore(in, dir);
            readWhole(dir, 1);
            return;
        }
        if (data[0] % 3 == 0) {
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
