// ShardWriter.h (store-internal) — packs a convert's bricks into shard files (BrickIndex.h).
//
// The converter hands over each stored brick with its file's bytes, the bricks of one shard in
// grid order (layer by layer in z, each layer's row by row): a shard file is the bricks' bytes
// appended as they come, and once the last brick layer of its cube is done, its index and footer.
// Memory: the records of the shards of one layer of shards (at most 16^2 x 16 per shard at depth
// 8), never a brick's bytes after it is written.
#pragma once

#include <cstdint>
#include <filesystem>
#include <map>
#include <span>
#include <vector>

#include "voxwall/store/BrickIndex.h"
#include "voxwall/store/Manifest.h"

namespace voxwall::store {

/// A new file for writing front to back (never one already there: O_EXCL); IoError naming it.
int createNewFile(const std::filesystem::path& file);
/// All of `data` at fd's position (short writes resumed), then close; IoError naming `file`.
void writeAll(int fd, std::span<const std::byte> data, const std::filesystem::path& file);
void closeFile(int fd, const std::filesystem::path& file);

class ShardWriter {
  public:
    /// For a store of m's depth, levels and channels (its shard depth: m.shardDepth()); files go
    /// to workDir/shardFileName(...) and workDir/shardTableFileName().
    ShardWriter(const Manifest& m, std::filesystem::path workDir);
    ~ShardWriter();
    ShardWriter(const ShardWriter&) = delete;
    ShardWriter& operator=(const ShardWriter&) = delete;

    /// Appends a brick (record: index, ranges, prefix sizes) and its file's bytes to its shard.
    void add(BrickRecord record, std::span<const std::byte> bytes);
    /// Brick layer gz is complete: the shards whose cube ends with it (or every open one, when
    /// `last`) get their index and are closed.
    void finishLayer(int64_t gz, bool last);
    /// What the shards written so far hold: their table entries and totals.
    struct Totals {
        std::vector<ShardEntry> entries;
        std::vector<uint64_t> levelBytes;
        uint32_t minValue = UINT32_MAX, maxValue = 0;
    };
    /// Closes every open shard; the totals of all shards this writer wrote.
    Totals close();
    /// close(), then writeShardTable.
    void finish(Manifest& m);

  private:
    struct Open {
        int fd = -1;
        std::filesystem::path file;
        uint64_t bytes = 0;  ///< written so far: where the next brick starts
        std::vector<BrickRecord> records;
        uint32_t minValue = UINT32_MAX, maxValue = 0;
    };
    void closeShard(int64_t cell, Open& open);

    Manifest mManifest;  ///< geometry only (no brick list)
    std::filesystem::path mWorkDir;
    std::map<int64_t, Open> mOpen;  ///< by linear shard cell
    Totals mTotals;                 ///< closed shards, and every brick's prefix bytes and values
};

/// Writes bricks/index.vxi of `totals` (the entries of every shard of the store, any order) and
/// the totals into m (layout, m.sharded, format version: the levels above the bricks packed).
void writeShardTable(Manifest& m, const std::filesystem::path& workDir, ShardWriter::Totals totals);

}  // namespace voxwall::store
