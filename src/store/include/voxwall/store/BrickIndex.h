// voxwall/store/BrickIndex.h — which bricks a store holds, and where each one's bytes are.
//
// Two layouts (docs/FORMATS.md, "Shards"):
// - files (format_version 1-3, and `convert --layout files`): one file per stored brick,
//   bricks/<octant path>.vxb, every brick listed in the manifest's "bricks";
// - shards (format_version 4-5): the brick grid is cut into cubes of 2^shardDepth bricks per
//   axis (subtrees of the octree); the stored bricks of one cube are one shard file,
//   bricks/s-<x>-<y>-<z>.vxs: the bricks' files one after the other, then the shard's binary
//   index (per brick: grid cell, value range, offset, prefix sizes), then a footer. The shard
//   files are listed in bricks/index.vxi (per shard: cell, brick count, value range, file size).
//   From format_version 5 each level above the brick pyramids is packed the same way into one
//   file, bricks/u<level>.vxs (its bricks, a record each: cell, value range, offset, size; a
//   footer), whose totals the manifest holds: the manifest lists no brick at all.
//
// Opening a sharded store reads the manifest and bricks/index.vxi only (tens of bytes a shard); a
// shard's (or packed level's) index is read, in one pread, the first time a brick of it is asked
// for, and checked as untrusted: counts, offsets and sizes are bounded by the shard file before
// anything is sized by them, records are in grid order and do not overlap, every brick lies before
// the index. What a hostile index says is one FormatError naming the shard file, never a read
// outside it.
#pragma once

#include <atomic>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <span>
#include <unordered_map>
#include <vector>

#include "voxwall/store/Manifest.h"

namespace voxwall {
class Directory;
}

namespace voxwall::store {

/// One shard file as bricks/index.vxi lists it.
struct ShardEntry {
    Vec3i cell;                           ///< on the shard grid (2^(depth - shardDepth) per axis)
    uint32_t bricks = 0;                  ///< stored bricks in it (1 .. 8^shardDepth)
    uint32_t minValue = 0, maxValue = 0;  ///< value range of its bricks, all channels
    uint64_t fileBytes = 0;               ///< the shard file's size
};

/// Sizes of the binary index (docs/FORMATS.md): the shard table's header and entries, a shard's
/// footer and its per-brick record for `levels` levels and `channels` channels.
inline constexpr uint64_t kShardTableHeader = 32;
inline constexpr uint64_t kShardTableEntry = 32;
inline constexpr uint64_t kShardFooter = 32;
inline constexpr const char* kShardTableName = "index.vxi";
uint64_t shardRecordBytes(int levels, int channels);
/// A packed level above the bricks: its per-brick record and footer.
inline constexpr uint64_t kUpperRecordBytes = 32;
inline constexpr uint64_t kUpperFooter = 32;

/// bricks/s-<x>-<y>-<z>.vxs for shard-grid cell c; bricks/index.vxi.
std::filesystem::path shardFileName(Vec3i cell);
std::filesystem::path shardTableFileName();
/// bricks/u<level>.vxs: a packed level above the bricks.
std::filesystem::path upperLevelFileName(int level);

/// The shard table's bytes for `entries` (ascending cells) of a store with `shardDepth`.
std::vector<std::byte> encodeShardTable(int shardDepth, int64_t shardGrid,
                                        const std::vector<ShardEntry>& entries);
/// Parses and checks bricks/index.vxi's bytes against the manifest (its shard depth, shard and
/// brick counts); FormatError naming `file`.
std::vector<ShardEntry> parseShardTable(std::span<const std::byte> bytes, const Manifest& m,
                                        const std::filesystem::path& file);
/// Parses and checks a shard's index: `tail` is the file from byte `tailOffset` to its end (the
/// records and the footer), `entry` what the table says of the shard. Records come back in grid
/// order; FormatError naming `file`.
std::vector<BrickRecord> parseShardIndex(std::span<const std::byte> tail, uint64_t tailOffset,
                                         const ShardEntry& entry, uint32_t shardSlot,
                                         const Manifest& m, const std::filesystem::path& file);
/// The bytes of a shard's index and footer for its records (grid order, offsets ascending), to be
/// written after the bricks' bytes, which end at `indexOffset`.
std::vector<std::byte> encodeShardIndex(const std::vector<BrickRecord>& records,
                                        uint64_t indexOffset, const Manifest& m);

/// The bytes of a packed level's index and footer for its bricks (grid order, offsets ascending,
/// each one's bytes right after the one before), written after them, at `indexOffset`.
std::vector<std::byte> encodeUpperIndex(const std::vector<UpperBrick>& bricks, uint64_t indexOffset,
                                        int level, const Manifest& m);
/// Parses and checks a packed level's index: `tail` is its file from byte `tailOffset` (the
/// manifest's byte total of the level) to its end. Bricks come back in grid order, each inside
/// the level and the file; FormatError naming `file`.
std::vector<UpperBrick> parseUpperIndex(std::span<const std::byte> tail, uint64_t tailOffset,
                                        int level, const Manifest& m,
                                        const std::filesystem::path& file);

class BrickIndex {
  public:
    /// Files layout: over m.bricks (m must outlive this; dir may be null). Shards layout: reads
    /// and checks bricks/index.vxi through dir. FormatError / IoError naming the file.
    BrickIndex(const Manifest& m, std::shared_ptr<const Directory> dir);
    ~BrickIndex();
    BrickIndex(const BrickIndex&) = delete;
    BrickIndex& operator=(const BrickIndex&) = delete;

    const Manifest& manifest() const { return mManifest; }
    /// Groups of bricks: the files layout has one (every brick, box the volume), the shards
    /// layout one per shard file (box: its cube of the grid, clamped to the volume).
    size_t groupCount() const;
    Box3i groupBox(size_t group) const;
    /// The group's stored bricks in grid order; a shard's index is read and checked the first
    /// time (thread-safe; records stay where they are while this index lives).
    const std::vector<BrickRecord>& groupBricks(size_t group) const;
    /// Shard files as the table lists them (empty for the files layout).
    const std::vector<ShardEntry>& shards() const { return mShards; }

    /// The stored bricks that level-0 box `box0` touches, and how many touched grid cells hold
    /// no stored brick. Reads the index of every shard the box touches, no other.
    std::vector<const BrickRecord*> touching(const Box3i& box0,
                                             uint64_t* emptyTouched = nullptr) const;

    /// The file holding a brick's bytes, relative to the store (its brick file or its shard),
    /// the size that file must have, and where the brick starts in it.
    std::filesystem::path fileOf(const BrickRecord& b) const;
    uint64_t fileBytesOf(const BrickRecord& b) const;

    /// The stored bricks of a level above the brick pyramids, in grid order: the manifest's list,
    /// or a packed level's index, read and checked the first time (thread-safe, like a shard's).
    const std::vector<UpperBrick>& upperBricks(int level) const;
    /// The file of such a brick (relative to the store) and the size that file must have.
    std::filesystem::path upperFileOf(int level, const UpperBrick& b) const;
    uint64_t upperFileBytesOf(int level, const UpperBrick& b) const;
    /// Bytes to read for level-0 box box0 at a level above the bricks.
    uint64_t upperBytes(int level, const Box3i& box0) const;

    /// What opening and reading the index has cost: bytes read from index files (the table, shard
    /// and packed levels' indexes), those indexes loaded, records held and the bytes they take.
    struct Stats {
        uint64_t bytesRead = 0;
        uint64_t shardsLoaded = 0;
        uint64_t recordsHeld = 0;
        uint64_t bytesHeld = 0;
    };
    Stats stats() const;

  private:
    struct Slot;
    struct UpperSlot;
    const std::vector<BrickRecord>& load(size_t shard) const;
    /// The table's slot of shard-grid cell c, or -1.
    int64_t shardAt(Vec3i cell) const;

    const Manifest& mManifest;
    std::shared_ptr<const Directory> mDir;
    std::vector<ShardEntry> mShards;
    std::unique_ptr<Slot[]> mSlots;
    std::unique_ptr<UpperSlot[]> mUpperSlots;  ///< packed levels: one a level above the bricks
    std::unordered_map<int64_t, size_t> mFilesIndex;  ///< files layout: grid cell -> m.bricks slot
    mutable std::atomic<uint64_t> mBytesRead{0}, mShardsLoaded{0}, mRecordsHeld{0}, mBytesHeld{0};
};

}  // namespace voxwall::store
