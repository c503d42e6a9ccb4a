// voxwall/store/Manifest.h — the store's table of contents (manifest.json at its root).
//
// A store is a folder: manifest.json plus one brick file per non-empty octree leaf, in
// bricks/<octant path>.vxb. The manifest is written last and atomically, so a folder without it
// is not a store. Levels: 0 is full resolution, level k is downsampled by 2^k per axis, with dims
// ceil(dim/2^k); levels 0..levels are available. Brick boxes are in level-0 voxels, half-open,
// on a regular grid of brickSize (a multiple of 2^levels), clamped to the volume.
//
// Channels (docs/ARCHITECTURE.md, "Channels"): a store holds C = 1..16 channels of one sample type,
// named in "channels" ([{"name", "colour": "#rrggbb"}]) with an "interpretation" (grey: C = 1, rgb:
// C = 3, rgba: C = 4, multichannel: any C) and a "colour_transform" ("rct": rgb/rgba 8-bit bricks
// hold Y, Cb, Cr instead of R, G, B; "none"). Single-channel stores are format_version 1 (readable
// by voxwall before channels existed; a manifest without "channels" is one grey channel); stores
// with C > 1 are format_version 2, and their brick records carry per-channel value ranges
// ("channel_min", "channel_max"; "min"/"max" are the range over all channels).
#pragma once

#include <algorithm>
#include <array>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

#include "voxwall/core/SampleType.h"
#include "voxwall/core/Vec3.h"
#include "voxwall/io/VolumeReader.h"

namespace voxwall {
class Directory;
}

namespace voxwall::store {

struct BrickHeader;

inline constexpr int kFormatVersion = 5;          ///< the newest version this voxwall reads
inline constexpr int kFormatVersionSingle = 1;    ///< what single-channel stores are written as
inline constexpr int kFormatVersionChannels = 2;  ///< C > 1, no levels above the bricks
/// Stores with levels above the brick pyramids ("upper_levels") are written as version 3.
inline constexpr int kFormatVersionUpper = 3;
/// Sharded stores (BrickIndex.h) that list the bricks of their levels above the brick pyramids in
/// the manifest, one file each: version 4 (read, no longer written).
inline constexpr int kFormatVersionShards = 4;
/// Sharded stores whose levels above the bricks are packed too, one file a level with a binary
/// index (BrickIndex.h), so that the manifest lists no brick at all: written as version 5.
inline constexpr int kFormatVersionUpperIndex = 5;
inline constexpr int kMaxStoreChannels = 16;
inline constexpr size_t kMaxChannelName = 64;
inline constexpr const char* kManifestName = "manifest.json";
/// Largest octree depth a store may have (what convert writes). Nothing is sized by the grid
/// (8^depth cells): the manifest lists no brick (shards), the shard table lists stored shards,
/// a box's bricks are found among the stored ones, the empty-space map merges bricks into at
/// most 2^24 cells. At depth 12 (4096^3 cells, 256^3 shards of 16^3 bricks; a shard cell still
/// fits the table's u64 and a brick's cell in its shard the index's u32) a volume of checkDims'
/// most voxels (2^48) has bricks of 16^3 = 4096 voxels; deeper, bricks would be smaller than
/// their records, headers and zstd frames are worth.
inline constexpr int kMaxDepth = 12;
/// Largest number of wavelet levels inside a brick: a brick's edge is a multiple of 2^levels, so
/// 8 levels need bricks of at least 256 voxels an edge. Coarser levels are the levels above the
/// bricks, not bounded by this: they go on until the coarsest has at most top_voxels voxels.
inline constexpr int kMaxLevels = 8;
/// Level-k voxels per brick of a level above the brick pyramids (k > levels); the far bricks of a
/// level are cut at its dims.
inline constexpr Vec3i kUpperBrickSize{64, 64, 16};
/// Levels are added above the bricks while the coarsest one has more voxels than this (a
/// store's "top_voxels", convert's default): 64^3, 256 KiB of 8-bit samples, below any budget.
inline constexpr uint64_t kDefaultTopVoxels = uint64_t{1} << 18;

/// One stored brick of a level above the brick pyramids: a brick file of one band (levels 0,
/// BrickFile.h) holding that level's samples of its box, every channel, nothing transformed.
struct UpperBrick {
    Vec3i index;                          ///< grid index on the level's kUpperBrickSize grid
    Box3i box;                            ///< level-k voxels covered (cut at the level's dims)
    uint64_t bytes = 0;                   ///< the brick file's size
    uint32_t minValue = 0, maxValue = 0;  ///< value range of its samples, all channels
    uint64_t offset = 0;  ///< where its bytes start in its level's file (0: a file of its own)
};
struct UpperLevel {
    /// Stored (not all-zero) bricks in grid order (z, y, x), as the manifest lists them (files
    /// layout, and format_version 3-4); empty where the level is packed (Manifest::upperPacked:
    /// BrickIndex::upperBricks reads them from the level's file).
    std::vector<UpperBrick> bricks;
    uint64_t stored = 0;                  ///< stored bricks
    uint64_t bytes = 0;                   ///< their bytes, all together
    uint32_t minValue = 0, maxValue = 0;  ///< value range of every stored brick (0, 0: none)
};

/// Sets u's totals (stored, bytes, value range) from its listed bricks.
void summarizeUpperLevel(UpperLevel& u);

struct BrickRecord {
    std::string path;                     ///< octant path, also the file name stem
    Vec3i index;                          ///< grid index (0 .. 2^depth-1 per axis)
    Box3i box;                            ///< level-0 voxels covered, clamped to the volume
    uint32_t minValue = 0, maxValue = 0;  ///< value range of the brick's voxels (level 0), all
                                          ///< channels
    /// Per-channel ranges (C entries each) for C > 1; empty for single-channel stores.
    std::vector<uint32_t> channelMin, channelMax;
    /// prefixBytes[k]: bytes of the brick file to read for level k (k = 0..levels).
    /// prefixBytes[levels] is the coarsest; prefixBytes[0] is the whole file.
    std::vector<uint64_t> prefixBytes;
    uint64_t fileBytes() const { return prefixBytes.empty() ? 0 : prefixBytes.front(); }
    /// Shards layout: the slot of its shard in the shard table and where its bytes start in the
    /// shard file (BrickIndex.h); 0 and 0 for a brick file of its own.
    uint32_t shard = 0;
    uint64_t offset = 0;
};

/// Where a store's bricks are: one file each, or packed into shard files (BrickIndex.h).
enum class BrickLayout { Files, Shards };
const char* layoutName(BrickLayout layout);
/// The layout convert picks when none is asked for: shards from this depth on (a grid of 2^18
/// cells; at depth 6 a 4096x4096x1024 volume was already 90,713 brick files and an 11 MB
/// manifest, which every node parsed whole at start-up).
inline constexpr int kShardsFromDepth = 6;
/// Octree levels inside one shard: a shard holds the bricks of a cube of 2^kShardDepth bricks
/// per axis (at most 4096 bricks; a depth-8 store has 16^3 = 4096 shards).
inline constexpr int kShardDepth = 4;

/// What the manifest says of a sharded store's bricks (its "layout"): the totals that `info`,
/// `plan` and the renderers need without reading any shard.
struct ShardLayout {
    int shardDepth = kShardDepth;         ///< bricks per shard: 2^shardDepth per axis (<= depth)
    uint64_t shards = 0;                  ///< shard files (entries of bricks/index.vxi)
    uint64_t bricks = 0;                  ///< stored bricks in all shards
    std::vector<uint64_t> levelBytes;     ///< [k]: bytes of every brick's level-k prefix
    uint32_t minValue = 0, maxValue = 0;  ///< value range of every stored brick
};

/// One channel of a store: its name and display colour.
struct StoreChannel {
    std::string name;
    std::array<uint8_t, 3> colour{255, 255, 255};
    bool operator==(const StoreChannel&) const = default;
};

/// "#rrggbb"; parseColour is nullopt unless the text is exactly that (hex digits either case).
std::string colourText(const std::array<uint8_t, 3>& rgb);
std::optional<std::array<uint8_t, 3>> parseColour(std::string_view text);

struct Manifest {
    int formatVersion = kFormatVersionSingle;
    Vec3i dims;
    SampleType sampleType = SampleType::UInt8;
    std::array<double, 3> spacing{1, 1, 1};
    int depth = 0;
    int levels = 0;
    Vec3i brickSize;          ///< level-0 voxels per brick, each a multiple of 2^levels
    uint32_t background = 0;  ///< bricks with all voxels <= background were not stored
    uint32_t threshold = 0;   ///< detail coefficients with |c| <= threshold were zeroed
    uint32_t maxError = 0;    ///< max |stored - original| at level 0 (0: lossless)
    io::ValueMapping mapping;
    std::vector<StoreChannel> channels{{"intensity", {255, 255, 255}}};  ///< 1..16
    io::Interpretation interpretation = io::Interpretation::Grey;        ///< "interpretation"
    bool rct = false;       ///< colour_transform "rct" (BrickFile.h)
    nlohmann::json source;  ///< how the store was made (input, format, tool version, time)
    /// Stored (non-empty) bricks, sorted by path: the files layout only (a sharded store's are
    /// in its shards' indexes, BrickIndex.h).
    std::vector<BrickRecord> bricks;
    BrickLayout layout = BrickLayout::Files;
    ShardLayout sharded;  ///< the shards layout's totals
    /// Levels levels+1 .. levels+upperLevels.size(): upperLevels[i] is level levels+1+i, the
    /// integer Haar low-pass (HaarPyramid.h's, offsets by the level's own voxel coordinates) of
    /// the level below, its odd far edges replicated.
    std::vector<UpperLevel> upperLevels;
    uint64_t topVoxels = kDefaultTopVoxels;  ///< what upperLevels were made for (upperLevelCount)

    /// The coarsest level: levels 0..maxLevel() are readable, 0..levels inside the bricks.
    int maxLevel() const { return levels + int(upperLevels.size()); }
    bool isUpperLevel(int level) const { return level > levels && level <= maxLevel(); }
    /// The levels above the bricks are packed, one file a level with its binary index (sharded
    /// stores of format_version 5), rather than one file and one manifest record a brick.
    bool upperPacked() const {
        return layout == BrickLayout::Shards && formatVersion >= kFormatVersionUpperIndex;
    }
    /// A packed level's file size: its bricks, then a record each and the footer (0: no file).
    uint64_t upperFileBytes(int level) const;
    const UpperLevel& upperLevel(int level) const {
        return upperLevels.at(size_t(level - levels - 1));
    }
    /// Brick grid of a level above the bricks: ceil(levelDims / kUpperBrickSize).
    Vec3i upperGrid(int level) const {
        const Vec3i d = levelDims(level);
        return {ceilDiv(d.x, kUpperBrickSize.x), ceilDiv(d.y, kUpperBrickSize.y),
                ceilDiv(d.z, kUpperBrickSize.z)};
    }

    /// Bricks of level 0 that cover the volume, per axis: ceil(dims / brickSize) (at most
    /// gridSize() each; the octree's grid beyond them lies outside the volume).
    Vec3i volumeGrid() const {
        return {ceilDiv(dims.x, brickSize.x), ceilDiv(dims.y, brickSize.y),
                ceilDiv(dims.z, brickSize.z)};
    }
    int64_t gridSize() const { return int64_t{1} << depth; }
    int64_t bricksTotal() const { return gridSize() * gridSize() * gridSize(); }
    Vec3i levelDims(int level) const { return ceilDiv(dims, int64_t{1} << level); }
    Box3i volumeBox() const { return {{0, 0, 0}, dims}; }
    /// Level-0 box of the brick at grid index idx, clamped to the volume (may be empty).
    Box3i brickBox(Vec3i idx) const;
    int channelCount() const { return int(channels.size()); }
    /// Bytes of one voxel: every channel's sample (what byte budgets count per voxel).
    uint64_t voxelBytes() const { return sampleBytes(sampleType) * channels.size(); }
    uint64_t bytesRaw() const { return uint64_t(dims.product()) * voxelBytes(); }
    uint64_t bytesStored() const;
    /// Bytes to read for level k from every stored brick (of that level, above the bricks).
    uint64_t bytesForLevel(int level) const;
    /// Stored brick files, brick pyramids and levels above them (a shard file counts once,
    /// bricks/index.vxi too).
    uint64_t filesStored() const;
    /// Stored bricks of the brick pyramids (not the levels above them), either layout.
    uint64_t storedBricks() const;
    /// The largest stored value (0 when no brick is stored).
    uint32_t valueMax() const;
    /// Bytes of the binary index of a sharded store: bricks/index.vxi, every shard's records and
    /// footer, and those of the packed levels above the bricks (0 for the files layout).
    uint64_t indexBytes() const;
    /// Octree levels inside one shard's cube, and the shard grid: 2^(depth - shardDepth) per axis.
    int shardDepth() const { return sharded.shardDepth; }
    int64_t shardGrid() const { return int64_t{1} << (depth - shardDepth()); }

    /// Bytes a brick file of this store can have at most (its coefficients and zstd's and the
    /// header's overhead).
    uint64_t maxBrickFileBytes() const;
    /// The same for a brick of a level above the bricks covering `box` (its level's voxels).
    uint64_t maxUpperBrickBytes(const Box3i& box) const;
    /// "" when a brick record is one this store can hold (value ranges within the sample type
    /// and agreeing with the channel ranges, prefix sizes shrinking toward the coarsest level,
    /// at least a header, at most maxBrickFileBytes); else what is wrong with it.
    std::string recordProblem(const BrickRecord& b) const;

    nlohmann::json toJson() const;
    static Manifest fromJson(const nlohmann::json& j, const std::filesystem::path& where);
    /// Loads STORE/manifest.json and checks it (every count and size bounded, integers strict);
    /// IoError / FormatError naming the file. Reads nothing else: `plan` and `info` need no
    /// bricks; a reader checks its first brick (checkFirstBrick) before allocating for it.
    static Manifest load(const std::filesystem::path& storeDir);
    /// The same, from an open store folder (see openStoreDir).
    static Manifest load(const Directory& storeDir);
    /// FormatError / IoError naming the brick file unless the first stored brick's file has the
    /// size, dims, levels and prefix sizes this manifest says (what readers allocate for). Files
    /// layout only; VolumeStore checks a sharded store's first brick the same way (checkBrick).
    void checkFirstBrick(const Directory& storeDir) const;
    /// The same for brick `b` at `offset` of file `relative` (which must be fileBytes long).
    void checkBrick(const Directory& storeDir, const BrickRecord& b,
                    const std::filesystem::path& relative, uint64_t fileBytes) const;
    /// "" when brick `b`'s header `h` is what this manifest says (dims, levels, sample size,
    /// channels, colour transform, and the prefix sizes up to `level`, or every one when -1);
    /// else each field that differs, both values: "channels 3, the manifest says 1".
    std::string headerDisagreement(const BrickHeader& h, const BrickRecord& b,
                                   int level = -1) const;
    void saveAtomic(const std::filesystem::path& storeDir) const;
};

/// Opens a store's folder; IoError "no such store" unless it is one. A reader that reads the
/// manifest and the bricks through it sees one store even while convert --force replaces it.
std::shared_ptr<const Directory> openStoreDir(const std::filesystem::path& storeDir);

/// A record's brick file relative to the store folder: bricks/<path>.vxb
std::filesystem::path brickFileName(const std::string& octant);
/// The brick file of a record: STORE/bricks/<path>.vxb
std::filesystem::path brickFilePath(const std::filesystem::path& storeDir,
                                    const std::string& octant);

/// The brick file of a level above the brick pyramids: bricks/u<level>-<x>-<y>-<z>.vxb
std::filesystem::path upperBrickFileName(int level, Vec3i index);
/// How many levels above the bricks a store of these dims and brick levels has: until the
/// coarsest holds at most topVoxels voxels (>= 1).
int upperLevelCount(Vec3i dims, int levels, uint64_t topVoxels = kDefaultTopVoxels);

/// Default octree depth: the smallest depth whose bricks hold at most 64^3 voxels (README).
int defaultDepth(Vec3i dims);
/// Brick size for (dims, depth, levels): ceil(dim / 2^depth) rounded up to a multiple of 2^levels.
Vec3i brickSizeFor(Vec3i dims, int depth, int levels);

}  // namespace voxwall::store
