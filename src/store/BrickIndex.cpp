#include "voxwall/store/BrickIndex.h"

#include <algorithm>
#include <cstring>
#include <mutex>

#include "voxwall/core/Checked.h"
#include "voxwall/core/Error.h"
#include "voxwall/core/FileUtil.h"
#include "voxwall/store/BrickFile.h"
#include "voxwall/store/OctantPath.h"

namespace voxwall::store {

namespace fs = std::filesystem;

namespace {

constexpr char kTableMagic[4] = {'V', 'X', 'S', 'I'};
constexpr char kShardMagic[4] = {'V', 'X', 'S', 'H'};
constexpr char kUpperMagic[4] = {'V', 'X', 'S', 'U'};
constexpr uint32_t kIndexVersion = 1;

template <class T>
void put(std::vector<std::byte>& out, T v) {
    for (size_t i = 0; i < sizeof(T); ++i)
        out.push_back(std::byte((uint64_t(v) >> (8 * i)) & 0xff));
}

template <class T>
T get(std::span<const std::byte> in, size_t at) {
    uint64_t v = 0;
    for (size_t i = 0; i < sizeof(T); ++i) v |= uint64_t(uint8_t(in[at + i])) << (8 * i);
    return T(v);
}

void putMagic(std::vector<std::byte>& out, const char (&magic)[4]) {
    for (char c : magic) out.push_back(std::byte(c));
}

bool hasMagic(std::span<const std::byte> in, size_t at, const char (&magic)[4]) {
    return std::memcmp(in.data() + at, magic, 4) == 0;
}

int64_t linearCell(Vec3i c, int64_t grid) {
    return (c.z * grid + c.y) * grid + c.x;
}

Vec3i cellOf(int64_t linear, int64_t grid) {
    return {linear % grid, (linear / grid) % grid, linear / (grid * grid)};
}

}  // namespace

uint64_t shardRecordBytes(int levels, int channels) {
    return 24 + 8 * uint64_t(levels + 1) + (channels > 1 ? 8 * uint64_t(channels) : 0);
}

fs::path shardFileName(Vec3i c) {
    return fs::path("bricks") / fmt::format("s-{}-{}-{}.vxs", c.x, c.y, c.z);
}

fs::path shardTableFileName() {
    return fs::path("bricks") / kShardTableName;
}

fs::path upperLevelFileName(int level) {
    return fs::path("bricks") / fmt::format("u{}.vxs", level);
}

// bricks/index.vxi: "VXSI" u32 version u32 shardDepth u32 entryBytes u64 count u64 0, then per
// shard (ascending cell): u64 cell (linear z, y, x on the shard grid) u32 bricks u32 min u32 max
// u32 0 u64 fileBytes. Little-endian.
std::vector<std::byte> encodeShardTable(int shardDepth, int64_t shardGrid,
                                        const std::vector<ShardEntry>& entries) {
    std::vector<std::byte> out;
    out.reserve(kShardTableHeader + entries.size() * kShardTableEntry);
    putMagic(out, kTableMagic);
    put<uint32_t>(out, kIndexVersion);
    put<uint32_t>(out, uint32_t(shardDepth));
    put<uint32_t>(out, uint32_t(kShardTableEntry));
    put<uint64_t>(out, entries.size());
    put<uint64_t>(out, 0);
    for (const auto& e : entries) {
        put<uint64_t>(out, uint64_t(linearCell(e.cell, shardGrid)));
        put<uint32_t>(out, e.bricks);
        put<uint32_t>(out, e.minValue);
        put<uint32_t>(out, e.maxValue);
        put<uint32_t>(out, 0);
        put<uint64_t>(out, e.fileBytes);
    }
    return out;
}

std::vector<ShardEntry> parseShardTable(std::span<const std::byte> in, const Manifest& m,
                                        const fs::path& file) {
    const ShardLayout& s = m.sharded;
    const uint64_t want = kShardTableHeader + s.shards * kShardTableEntry;  // shards <= 2^24
    if (in.size() != want)
        fail<FormatError>(file, "shard table is {} bytes, {} shards need {}", in.size(), s.shards,
                          want);
    if (!hasMagic(in, 0, kTableMagic) || get<uint32_t>(in, 4) != kIndexVersion)
        fail<FormatError>(file, "not a voxwall shard table (version {})", kIndexVersion);
    if (get<uint32_t>(in, 8) != uint32_t(s.shardDepth) ||
        get<uint32_t>(in, 12) != kShardTableEntry || get<uint64_t>(in, 16) != s.shards)
        fail<FormatError>(file,
                          "shard table header (shard depth {}, {}-byte entries, {} shards) "
                          "disagrees with the manifest ({}, {}, {})",
                          get<uint32_t>(in, 8), get<uint32_t>(in, 12), get<uint64_t>(in, 16),
                          s.shardDepth, kShardTableEntry, s.shards);
    const int64_t grid = m.shardGrid();
    const int64_t cells = grid * grid * grid;
    const uint64_t side = uint64_t(1) << m.shardDepth();
    const uint64_t maxBricks = side * side * side;
    const uint64_t record = shardRecordBytes(m.levels, m.channelCount());
    const uint64_t headerBytes = BrickHeader::headerBytes(m.levels, m.channelCount());
    const uint32_t maxv = sampleMax(m.sampleType);
    std::vector<ShardEntry> out;
    out.reserve(size_t(s.shards));
    int64_t last = -1;
    uint64_t bricks = 0;
    for (uint64_t i = 0; i < s.shards; ++i) {
        const size_t at = size_t(kShardTableHeader + i * kShardTableEntry);
        const uint64_t cell = get<uint64_t>(in, at);
        ShardEntry e;
        e.bricks = get<uint32_t>(in, at + 8);
        e.minValue = get<uint32_t>(in, at + 12);
        e.maxValue = get<uint32_t>(in, at + 16);
        e.fileBytes = get<uint64_t>(in, at + 24);
        if (cell >= uint64_t(cells) || int64_t(cell) <= last)
            fail<FormatError>(file,
                              "shard entry {}: cell {} is outside the {}^3 shard grid, listed "
                              "twice or out of order",
                              i, cell, grid);
        last = int64_t(cell);
        e.cell = cellOf(int64_t(cell), grid);
        if (e.bricks < 1 || e.bricks > maxBricks)
            fail<FormatError>(file, "shard {}: {} bricks, a shard holds 1..{}", toString(e.cell),
                              e.bricks, maxBricks);
        if (e.minValue > e.maxValue || e.maxValue > maxv)
            fail<FormatError>(file, "shard {}: value range {}..{} is not in 0..{}",
                              toString(e.cell), e.minValue, e.maxValue, maxv);
        // Every brick is at least a header and a record; at most the largest brick and a record.
        const uint64_t least = kShardFooter + e.bricks * (record + headerBytes);
        const auto most = mulChecked(int64_t(e.bricks), int64_t(m.maxBrickFileBytes()));
        if (e.fileBytes < least ||
            (most && e.fileBytes > uint64_t(*most) + e.bricks * record + kShardFooter))
            fail<FormatError>(file, "shard {}: {} bytes cannot hold {} bricks", toString(e.cell),
                              e.fileBytes, e.bricks);
        bricks += e.bricks;
        out.push_back(e);
    }
    if (bricks != s.bricks)
        fail<FormatError>(file, "shards hold {} bricks, the manifest says {}", bricks, s.bricks);
    return out;
}

// A shard file: the bricks' files, then per brick (grid order): u32 cell (linear z, y, x in the
// shard's cube) u32 min u32 max u32 0 u64 offset u64 prefixBytes[levels + 1] (u32 channelMin[C]
// u32 channelMax[C] when C > 1), then the footer "VXSH" u32 version u32 count u32 recordBytes
// u64 indexOffset u64 0.
std::vector<std::byte> encodeShardIndex(const std::vector<BrickRecord>& records,
                                        uint64_t indexOffset, const Manifest& m) {
    const int64_t side = int64_t{1} << m.shardDepth();
    const uint64_t recordBytes = shardRecordBytes(m.levels, m.channelCount());
    std::vector<std::byte> out;
    out.reserve(records.size() * recordBytes + kShardFooter);
    for (const auto& r : records) {
        const Vec3i local{r.index.x % side, r.index.y % side, r.index.z % side};
        put<uint32_t>(out, uint32_t(linearCell(local, side)));
        put<uint32_t>(out, r.minValue);
        put<uint32_t>(out, r.maxValue);
        put<uint32_t>(out, 0);
        put<uint64_t>(out, r.offset);
        for (uint64_t p : r.prefixBytes) put<uint64_t>(out, p);
        if (m.channelCount() > 1) {
            for (uint32_t v : r.channelMin) put<uint32_t>(out, v);
            for (uint32_t v : r.channelMax) put<uint32_t>(out, v);
        }
    }
    putMagic(out, kShardMagic);
    put<uint32_t>(out, kIndexVersion);
    put<uint32_t>(out, uint32_t(records.size()));
    put<uint32_t>(out, uint32_t(recordBytes));
    put<uint64_t>(out, indexOffset);
    put<uint64_t>(out, 0);
    return out;
}

std::vector<BrickRecord> parseShardIndex(std::span<const std::byte> tail, uint64_t tailOffset,
                                         const ShardEntry& entry, uint32_t shardSlot,
                                         const Manifest& m, const fs::path& file) {
    const uint64_t recordBytes = shardRecordBytes(m.levels, m.channelCount());
    const uint64_t indexBytes = uint64_t(entry.bricks) * recordBytes;
    if (tail.size() != indexBytes + kShardFooter)
        fail<FormatError>(file, "shard index is {} bytes, {} bricks need {}", tail.size(),
                          entry.bricks, indexBytes + kShardFooter);
    const size_t f = size_t(indexBytes);
    if (!hasMagic(tail, f, kShardMagic) || get<uint32_t>(tail, f + 4) != kIndexVersion)
        fail<FormatError>(file, "no voxwall shard footer (version {}) at its end", kIndexVersion);
    if (get<uint32_t>(tail, f + 8) != entry.bricks || get<uint32_t>(tail, f + 12) != recordBytes ||
        get<uint64_t>(tail, f + 16) != tailOffset)
        fail<FormatError>(file,
                          "shard footer ({} bricks, {}-byte records, index at {}) disagrees with "
                          "the shard table ({}, {}, {})",
                          get<uint32_t>(tail, f + 8), get<uint32_t>(tail, f + 12),
                          get<uint64_t>(tail, f + 16), entry.bricks, recordBytes, tailOffset);
    const int64_t side = int64_t{1} << m.shardDepth();
    const Vec3i origin = entry.cell * side;
    const size_t nch = size_t(m.channelCount());
    std::vector<BrickRecord> out;
    out.reserve(entry.bricks);
    int64_t lastCell = -1;
    uint64_t end = 0;  // where the previous brick ends: records neither overlap nor go back
    for (size_t i = 0; i < entry.bricks; ++i) {
        const size_t at = i * size_t(recordBytes);
        const uint32_t local = get<uint32_t>(tail, at);
        if (local >= uint64_t(side * side * side) || int64_t(local) <= lastCell)
            fail<FormatError>(file,
                              "record {}: cell {} is outside the shard's {}^3 bricks, listed "
                              "twice or out of order",
                              i, local, side);
        lastCell = local;
        BrickRecord b;
        b.index = origin + cellOf(local, side);
        b.box = m.brickBox(b.index);
        if (b.index.x >= m.gridSize() || b.index.y >= m.gridSize() || b.index.z >= m.gridSize() ||
            b.box.empty())
            fail<FormatError>(file, "record {}: brick {} lies outside the volume", i,
                              toString(b.index));
        b.path = octantPath(b.index, m.depth);
        b.minValue = get<uint32_t>(tail, at + 4);
        b.maxValue = get<uint32_t>(tail, at + 8);
        b.offset = get<uint64_t>(tail, at + 16);
        b.shard = shardSlot;
        for (int k = 0; k <= m.levels; ++k)
            b.prefixBytes.push_back(get<uint64_t>(tail, at + 24 + 8 * size_t(k)));
        const size_t ch = at + 24 + 8 * size_t(m.levels + 1);
        if (nch > 1)
            for (size_t c = 0; c < nch; ++c) {
                b.channelMin.push_back(get<uint32_t>(tail, ch + 4 * c));
                b.channelMax.push_back(get<uint32_t>(tail, ch + 4 * (nch + c)));
            }
        const std::string problem = m.recordProblem(b);
        if (!problem.empty()) fail<FormatError>(file, "brick '{}': {}", b.path, problem);
        if (b.minValue < entry.minValue || b.maxValue > entry.maxValue)
            fail<FormatError>(file, "brick '{}': range {}..{} is outside the shard table's {}..{}",
                              b.path, b.minValue, b.maxValue, entry.minValue, entry.maxValue);
        const auto bEnd = addChecked(b.offset, b.fileBytes());
        if (b.offset < end || !bEnd || *bEnd > tailOffset)
            fail<FormatError>(file,
                              "brick '{}': bytes {}..{} overlap the brick before it (ends at {}) "
                              "or run into the index (at {})",
                              b.path, b.offset, bEnd.value_or(UINT64_MAX), end, tailOffset);
        end = *bEnd;
        out.push_back(std::move(b));
    }
    return out;
}

// A packed level above the bricks: its bricks' files, then per brick (grid order): u64 cell
// (linear z, y, x on the level's brick grid) u32 min u32 max u64 offset u64 bytes, then the
// footer "VXSU" u32 version u32 level u32 recordBytes u64 count u64 indexOffset.
std::vector<std::byte> encodeUpperIndex(const std::vector<UpperBrick>& bricks, uint64_t indexOffset,
                                        int level, const Manifest& m) {
    const Vec3i grid = m.upperGrid(level);
    std::vector<std::byte> out;
    out.reserve(bricks.size() * kUpperRecordBytes + kUpperFooter);
    for (const auto& b : bricks) {
        put<uint64_t>(out, uint64_t((b.index.z * grid.y + b.index.y) * grid.x + b.index.x));
        put<uint32_t>(out, b.minValue);
        put<uint32_t>(out, b.maxValue);
        put<uint64_t>(out, b.offset);
        put<uint64_t>(out, b.bytes);
    }
    putMagic(out, kUpperMagic);
    put<uint32_t>(out, kIndexVersion);
    put<uint32_t>(out, uint32_t(level));
    put<uint32_t>(out, uint32_t(kUpperRecordBytes));
    put<uint64_t>(out, bricks.size());
    put<uint64_t>(out, indexOffset);
    return out;
}

std::vector<UpperBrick> parseUpperIndex(std::span<const std::byte> tail, uint64_t tailOffset,
                                        int level, const Manifest& m, const fs::path& file) {
    const UpperLevel& u = m.upperLevel(level);
    const uint64_t indexBytes = u.stored * kUpperRecordBytes;  // stored <= the level's grid
    if (tail.size() != indexBytes + kUpperFooter)
        fail<FormatError>(file, "level index is {} bytes, {} bricks need {}", tail.size(), u.stored,
                          indexBytes + kUpperFooter);
    const size_t f = size_t(indexBytes);
    if (!hasMagic(tail, f, kUpperMagic) || get<uint32_t>(tail, f + 4) != kIndexVersion)
        fail<FormatError>(file, "no voxwall level footer (version {}) at its end", kIndexVersion);
    if (get<uint32_t>(tail, f + 8) != uint32_t(level) ||
        get<uint32_t>(tail, f + 12) != kUpperRecordBytes ||
        get<uint64_t>(tail, f + 16) != u.stored || get<uint64_t>(tail, f + 24) != tailOffset)
        fail<FormatError>(file,
                          "level footer (level {}, {}-byte records, {} bricks, index at {}) "
                          "disagrees with the manifest ({}, {}, {}, {})",
                          get<uint32_t>(tail, f + 8), get<uint32_t>(tail, f + 12),
                          get<uint64_t>(tail, f + 16), get<uint64_t>(tail, f + 24), level,
                          kUpperRecordBytes, u.stored, tailOffset);
    const Vec3i grid = m.upperGrid(level);
    const Box3i levelBox{{0, 0, 0}, m.levelDims(level)};
    const uint64_t headerBytes = BrickHeader::headerBytes(0, m.channelCount());
    std::vector<UpperBrick> out;
    out.reserve(size_t(u.stored));
    int64_t last = -1;
    uint64_t end = 0;  // where the previous brick ends: bricks neither overlap nor go back
    for (size_t i = 0; i < u.stored; ++i) {
        const size_t at = i * size_t(kUpperRecordBytes);
        const uint64_t cell = get<uint64_t>(tail, at);
        if (cell >= uint64_t(grid.product()) || int64_t(cell) <= last)
            fail<FormatError>(file,
                              "record {}: cell {} is outside the level's {} bricks, listed twice "
                              "or out of order",
                              i, cell, toString(grid));
        last = int64_t(cell);
        UpperBrick b;
        b.index = {int64_t(cell) % grid.x, (int64_t(cell) / grid.x) % grid.y,
                   int64_t(cell) / (grid.x * grid.y)};
        const Vec3i lo{b.index.x * kUpperBrickSize.x, b.index.y * kUpperBrickSize.y,
                       b.index.z * kUpperBrickSize.z};
        b.box = intersect({lo, lo + kUpperBrickSize}, levelBox);
        b.minValue = get<uint32_t>(tail, at + 8);
        b.maxValue = get<uint32_t>(tail, at + 12);
        b.offset = get<uint64_t>(tail, at + 16);
        b.bytes = get<uint64_t>(tail, at + 24);
        const uint64_t most = m.maxUpperBrickBytes(b.box);
        if (b.bytes < headerBytes || b.bytes > most)
            fail<FormatError>(file, "brick {}: {} bytes is not in {}..{}", toString(b.index),
                              b.bytes, headerBytes, most);
        if (b.minValue > b.maxValue || b.minValue < u.minValue || b.maxValue > u.maxValue)
            fail<FormatError>(file, "brick {}: range {}..{} is not inside the level's {}..{}",
                              toString(b.index), b.minValue, b.maxValue, u.minValue, u.maxValue);
        const auto bEnd = addChecked(b.offset, b.bytes);
        if (b.offset < end || !bEnd || *bEnd > tailOffset)
            fail<FormatError>(file,
                              "brick {}: bytes {}..{} overlap the brick before it (ends at {}) "
                              "or run into the index (at {})",
                              toString(b.index), b.offset, bEnd.value_or(UINT64_MAX), end,
                              tailOffset);
        end = *bEnd;
        out.push_back(b);
    }
    // The bricks lie in [0, tailOffset) without overlapping: adding up to it, they fill it.
    if (end != tailOffset)
        fail<FormatError>(file, "the bricks end at byte {}, the manifest's {} bytes do not", end,
                          tailOffset);
    return out;
}

struct BrickIndex::Slot {
    std::once_flag once;
    std::vector<BrickRecord> records;
};

struct BrickIndex::UpperSlot {
    std::once_flag once;
    std::vector<UpperBrick> bricks;
};

BrickIndex::BrickIndex(const Manifest& m, std::shared_ptr<const Directory> dir)
    : mManifest(m), mDir(std::move(dir)) {
    if (m.upperPacked()) mUpperSlots = std::make_unique<UpperSlot[]>(m.upperLevels.size());
    if (m.layout == BrickLayout::Files) {
        // Indexed once: a box then touches only its own grid cells, whatever the store's size.
        mFilesIndex.reserve(m.bricks.size());
        for (size_t i = 0; i < m.bricks.size(); ++i)
            mFilesIndex.emplace(linearCell(m.bricks[i].index, m.gridSize()), i);
        return;
    }
    VOXWALL_CHECK(mDir != nullptr);
    const InputFile in(*mDir, shardTableFileName());
    const uint64_t want = kShardTableHeader + m.sharded.shards * kShardTableEntry;
    if (in.size() != want)
        fail<FormatError>(in.path(), "shard table is {} bytes, {} shards need {}", in.size(),
                          m.sharded.shards, want);
    std::vector<std::byte> bytes(
        static_cast<size_t>(want));  // bounded by the manifest's shard count
    in.readAt(0, bytes);
    mBytesRead += want;
    mShards = parseShardTable(bytes, m, in.path());
    mSlots = std::make_unique<Slot[]>(mShards.size());
    mBytesHeld += mShards.capacity() * sizeof(ShardEntry) + mShards.size() * sizeof(Slot);
}

BrickIndex::~BrickIndex() = default;

size_t BrickIndex::groupCount() const {
    if (mManifest.layout == BrickLayout::Files) return mManifest.bricks.empty() ? 0 : 1;
    return mShards.size();
}

Box3i BrickIndex::groupBox(size_t g) const {
    if (mManifest.layout == BrickLayout::Files) return mManifest.volumeBox();
    const int64_t side = int64_t{1} << mManifest.shardDepth();
    const Vec3i lo = mShards.at(g).cell * side;
    const Vec3i b = mManifest.brickSize;
    const Vec3i lo0{lo.x * b.x, lo.y * b.y, lo.z * b.z};
    const Vec3i hi0{(lo.x + side) * b.x, (lo.y + side) * b.y, (lo.z + side) * b.z};
    return intersect({lo0, hi0}, mManifest.volumeBox());
}

const std::vector<BrickRecord>& BrickIndex::groupBricks(size_t g) const {
    if (mManifest.layout == BrickLayout::Files) return mManifest.bricks;
    return load(g);
}

const std::vector<BrickRecord>& BrickIndex::load(size_t g) const {
    Slot& slot = mSlots[g];
    std::call_once(slot.once, [&] {
        const ShardEntry& e = mShards.at(g);
        const InputFile in(*mDir, shardFileName(e.cell));
        if (in.size() != e.fileBytes)
            fail<FormatError>(in.path(),
                              "shard file is {} bytes, the shard table says {} (truncated or "
                              "replaced?)",
                              in.size(), e.fileBytes);
        // The table bounds the file by its brick count: the index is what that count needs.
        const uint64_t tail =
            e.bricks * shardRecordBytes(mManifest.levels, mManifest.channelCount()) + kShardFooter;
        if (tail > e.fileBytes)
            fail<FormatError>(in.path(), "shard file of {} bytes cannot hold a {}-byte index",
                              e.fileBytes, tail);
        std::vector<std::byte> bytes(static_cast<size_t>(tail));
        in.readAt(e.fileBytes - tail, bytes);
        std::vector<BrickRecord> records =
            parseShardIndex(bytes, e.fileBytes - tail, e, uint32_t(g), mManifest, in.path());
        uint64_t held = records.capacity() * sizeof(BrickRecord);
        for (const auto& r : records)
            held += (r.prefixBytes.capacity() + r.channelMin.capacity() + r.channelMax.capacity()) *
                    sizeof(uint64_t);
        slot.records = std::move(records);
        mBytesRead += tail;
        mShardsLoaded += 1;
        mRecordsHeld += slot.records.size();
        mBytesHeld += held;
    });
    return slot.records;
}

int64_t BrickIndex::shardAt(Vec3i cell) const {
    const int64_t grid = mManifest.shardGrid();
    const int64_t want = linearCell(cell, grid);
    auto it = std::lower_bound(
        mShards.begin(), mShards.end(), want,
        [&](const ShardEntry& e, int64_t v) { return linearCell(e.cell, grid) < v; });
    if (it == mShards.end() || linearCell(it->cell, grid) != want) return -1;
    return it - mShards.begin();
}

std::vector<const BrickRecord*> BrickIndex::touching(const Box3i& box0In,
                                                     uint64_t* emptyTouched) const {
    const Manifest& m = mManifest;
    const Box3i box0 = intersect(box0In, m.volumeBox());
    std::vector<const BrickRecord*> touched;
    if (emptyTouched) *emptyTouched = 0;
    if (box0.empty()) return touched;
    const Vec3i g0{box0.lo.x / m.brickSize.x, box0.lo.y / m.brickSize.y, box0.lo.z / m.brickSize.z};
    const Vec3i g1{(box0.hi.x - 1) / m.brickSize.x, (box0.hi.y - 1) / m.brickSize.y,
                   (box0.hi.z - 1) / m.brickSize.z};
    const uint64_t cells = uint64_t((g1 - g0 + Vec3i{1, 1, 1}).product());
    auto inBox = [&](Vec3i i) {
        return i.x >= g0.x && i.x <= g1.x && i.y >= g0.y && i.y <= g1.y && i.z >= g0.z &&
               i.z <= g1.z;
    };
    // A box of more grid cells than the store has stored bricks (or shards): those are looked
    // at instead of every cell, so a deep, sparse store costs what it holds, not its grid.
    if (m.layout == BrickLayout::Files && cells > m.bricks.size()) {
        for (const auto& b : m.bricks)
            if (inBox(b.index)) touched.push_back(&b);
        std::sort(touched.begin(), touched.end(), [&](const BrickRecord* a, const BrickRecord* b) {
            return linearCell(a->index, m.gridSize()) < linearCell(b->index, m.gridSize());
        });
    } else if (m.layout == BrickLayout::Files) {
        for (int64_t z = g0.z; z <= g1.z; ++z)
            for (int64_t y = g0.y; y <= g1.y; ++y)
                for (int64_t x = g0.x; x <= g1.x; ++x) {
                    auto it = mFilesIndex.find(linearCell({x, y, z}, m.gridSize()));
                    if (it != mFilesIndex.end()) touched.push_back(&m.bricks[it->second]);
                }
    } else {
        // The shards the box touches, and in each the records inside the box (grid order).
        const int sd = m.shardDepth();
        const Vec3i s0{g0.x >> sd, g0.y >> sd, g0.z >> sd}, s1{g1.x >> sd, g1.y >> sd, g1.z >> sd};
        auto add = [&](size_t slot) {
            for (const auto& r : load(slot))
                if (inBox(r.index)) touched.push_back(&r);
        };
        if (uint64_t((s1 - s0 + Vec3i{1, 1, 1}).product()) > mShards.size()) {
            for (size_t slot = 0; slot < mShards.size(); ++slot) {  // ascending cells
                const Vec3i c = mShards[slot].cell;
                if (c.x >= s0.x && c.x <= s1.x && c.y >= s0.y && c.y <= s1.y && c.z >= s0.z &&
                    c.z <= s1.z)
                    add(slot);
            }
        } else {
            for (int64_t z = s0.z; z <= s1.z; ++z)
                for (int64_t y = s0.y; y <= s1.y; ++y)
                    for (int64_t x = s0.x; x <= s1.x; ++x)
                        if (const int64_t slot = shardAt({x, y, z}); slot >= 0) add(size_t(slot));
        }
    }
    if (emptyTouched) *emptyTouched = cells - touched.size();
    return touched;
}

fs::path BrickIndex::fileOf(const BrickRecord& b) const {
    if (mManifest.layout == BrickLayout::Files) return brickFileName(b.path);
    return shardFileName(mShards.at(b.shard).cell);
}

uint64_t BrickIndex::fileBytesOf(const BrickRecord& b) const {
    if (mManifest.layout == BrickLayout::Files) return b.fileBytes();
    return mShards.at(b.shard).fileBytes;
}

const std::vector<UpperBrick>& BrickIndex::upperBricks(int level) const {
    const Manifest& m = mManifest;
    if (!m.upperPacked()) return m.upperLevel(level).bricks;
    (void)m.upperLevel(level);  // a level the store has
    UpperSlot& slot = mUpperSlots[size_t(level - m.levels - 1)];
    std::call_once(slot.once, [&] {
        if (m.upperLevel(level).stored == 0) return;  // no file
        VOXWALL_CHECK(mDir != nullptr);
        const InputFile in(*mDir, upperLevelFileName(level));
        const uint64_t want = m.upperFileBytes(level);
        if (in.size() != want)
            fail<FormatError>(in.path(),
                              "level file is {} bytes, the manifest's {} bricks of {} bytes need "
                              "{} (truncated or replaced?)",
                              in.size(), m.upperLevel(level).stored, m.upperLevel(level).bytes,
                              want);
        const uint64_t offset = m.upperLevel(level).bytes;
        std::vector<std::byte> tail(static_cast<size_t>(want - offset));  // bounded by the grid
        in.readAt(offset, tail);
        slot.bricks = parseUpperIndex(tail, offset, level, m, in.path());
        mBytesRead += tail.size();
        mShardsLoaded += 1;
        mRecordsHeld += slot.bricks.size();
        mBytesHeld += slot.bricks.capacity() * sizeof(UpperBrick);
    });
    return slot.bricks;
}

fs::path BrickIndex::upperFileOf(int level, const UpperBrick& b) const {
    return mManifest.upperPacked() ? upperLevelFileName(level) : upperBrickFileName(level, b.index);
}

uint64_t BrickIndex::upperFileBytesOf(int level, const UpperBrick& b) const {
    return mManifest.upperPacked() ? mManifest.upperFileBytes(level) : b.bytes;
}

uint64_t BrickIndex::upperBytes(int level, const Box3i& box0) const {
    const Manifest& m = mManifest;
    const Box3i box = intersect(toLevel(box0, level), {{0, 0, 0}, m.levelDims(level)});
    uint64_t n = 0;
    for (const auto& b : upperBricks(level))
        if (!intersect(b.box, box).empty()) n += b.bytes;
    return n;
}

BrickIndex::Stats BrickIndex::stats() const {
    return {mBytesRead.load(), mShardsLoaded.load(), mRecordsHeld.load(), mBytesHeld.load()};
}

}  // namespace voxwall::store
