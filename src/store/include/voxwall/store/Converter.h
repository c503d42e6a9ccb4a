// voxwall/store/Converter.h — slices in, octree-wavelet store out (the paper's VolCon + Compress
// in one streaming pass).
//
// The input is read one brick layer (a slab of brickSize.z slices) at a time, and the layer in
// regions (rows of bricks, or bricks of one row) where the slab does not fit the memory bound
// (ConvertOptions::memoryBytes) and the reader reads regions: two region buffers (the one being
// encoded and the next one being read) plus one brick of scratch per thread, a batch of coded
// bricks and the levels above the bricks' planes of a layer, whatever the volume size. Regions
// come in grid order, so the store is byte for byte the same whatever the bound. Bricks of a
// region are encoded in parallel. The store is
// written into STORE.partial, locked against a second convert, and moved into place by one rename
// after its manifest (StoreOutput.h): an interrupted convert never leaves a folder that reads as
// a store, a failed one removes what it wrote, and --force replaces only a proven store.
//
// Channels: every channel of the reader (samples interleaved, channel fastest) goes into the
// store; a brick is empty (not stored) only if every channel is at most the background. The
// threshold (lossy coding) is for single-channel input only.
#pragma once

#include <algorithm>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <optional>
#include <string>

#include <nlohmann/json.hpp>

#include "voxwall/io/VolumeReader.h"
#include "voxwall/store/BrickIndex.h"
#include "voxwall/store/Manifest.h"

namespace voxwall::store {

/// The reversible colour transform of 8-bit rgb/rgba input (ColourTransform.h): Auto tries it on
/// the first (up to 8) non-empty bricks and keeps it if they code smaller with it than without.
/// None is the default: with the transform, coarse levels are within 2 (not the 1.5 of
/// docs/ARCHITECTURE.md, "Levels") of the box mean, for ~2% of store size (docs/FORMATS.md, "Colour
/// transform").
enum class ColourTransformChoice { Auto, None, Rct };

/// --memory-mb's default.
inline constexpr uint64_t kDefaultConvertMemoryMb = 1024;
/// What a convert process holds besides its buffers (code, libraries, allocator), counted
/// against the memory bound.
inline constexpr uint64_t kConvertBaseBytes = uint64_t{48} << 20;

struct ConvertOptions {
    std::optional<int> depth;  ///< octree depth; default defaultDepth(dims)
    int levels = 3;            ///< wavelet steps: levels 0..levels are stored in every brick
    /// Levels above the bricks are added until the coarsest has at most this many voxels.
    uint64_t topVoxels = kDefaultTopVoxels;
    uint32_t background = 0;  ///< bricks with every voxel <= background are not stored
    uint32_t threshold = 0;   ///< zero detail coefficients with |c| <= threshold (0: lossless)
    unsigned threads = 0;     ///< 0: all cores
    int zstdLevel = 1;
    ColourTransformChoice colourTransform = ColourTransformChoice::None;
    /// One file a brick, or shards (BrickIndex.h); default: shards from kShardsFromDepth on.
    std::optional<BrickLayout> layout;
    /// The bound on the memory the convert holds, bytes (RegionPlan; --memory-mb N is N MiB);
    /// ValueError naming the input where its format cannot be read in parts and a whole slab
    /// does not fit.
    uint64_t memoryBytes = kDefaultConvertMemoryMb << 20;
    bool force = false;     ///< replace an existing store
    bool quiet = false;     ///< no progress output
    nlohmann::json source;  ///< recorded in the manifest (input path, format, ...)
    /// Called on the calling thread after each brick layer with the input bytes done (by this
    /// share, convertShare) and the total (a front-end's progress display). What it throws abandons
    /// the convert: the exception propagates and nothing of the store is left (how Python's Ctrl-C
    /// stops it).
    std::function<void(uint64_t done, uint64_t total)> onLayer;
};

/// How a convert's memory is spent: the regions each brick layer is read in, and the bytes
/// counted against the bound (ConvertOptions::memoryBytes): fixedBytes + 2 * regionBytes <= it.
struct RegionPlan {
    uint64_t budgetBytes = 0;  ///< ConvertOptions::memoryBytes
    uint64_t fixedBytes = 0;   ///< base, scratch per thread, coded batch, levels above
    uint64_t regionBytes = 0;  ///< one region buffer (the converter holds two)
    int64_t rows = 0;          ///< brick rows per region
    int64_t columns = 0;       ///< bricks per region row (all of them, or rows == 1)
    int64_t regionsPerLayer = 0;
    uint64_t batch = 0;  ///< coded bricks waiting for their shard at most
    /// Coding threads: ConvertOptions::threads (0: the cores), fewer where their scratch would
    /// leave no room for two regions of one brick.
    unsigned threads = 1;
};

/// The plan of a convert of `reader` into m (newManifest's) under options.memoryBytes; `share`: a
/// convert in shares (no levels above the bricks in the process). ValueError naming the input
/// when its format cannot be read in parts and two slabs do not fit, or naming the bound when
/// two regions of one brick do not beside one coding thread.
RegionPlan planRegions(const io::VolumeReader& reader, const ConvertOptions& options,
                       const Manifest& m, bool share);

struct ConvertStats {
    double seconds = 0;
    RegionPlan plan;
};

/// The manifest's "source" of a convert: {"input", "format", "tool", "created" (UTC, ISO 8601)}.
nlohmann::json sourceRecord(const std::string& input, const std::string& format,
                            const std::string& tool);

/// Converts `reader` into a new store at `storeDir`. Throws IoError if storeDir exists (unless
/// force, and then unless it is a store of only its own files) or another convert is writing it,
/// ValueError on bad options, and whatever the reader throws; never leaves a store behind on
/// failure.
Manifest convertVolume(io::VolumeReader& reader, const std::filesystem::path& storeDir,
                       const ConvertOptions& options, ConvertStats* stats = nullptr);

// A convert in shares, one per process of a job (the cluster module's `mpirun ... convert`):
// every process plans the same manifest, codes its share of the layers into the one output
// folder (its own shard files), and one process merges the shares' parts, makes the levels
// above the bricks and writes the table and the manifest. The store is byte for byte the one
// convertVolume writes (the manifest's "created" time aside).

/// Share `index` of `count`: the shards of shareShards (whole shards: a shard file is written
/// by one process).
struct ConvertShare {
    int index = 0;
    int count = 1;
};

/// The shards of a share, [first, end) of the volume's shards numbered in z, y, x order (x
/// fastest; the shards the volume's bricks fill, not the whole shard grid): the shards cut into
/// `count` contiguous runs whose sizes differ by at most one, so that up to as many shares as
/// there are shards all have work. A share reads only the regions of its shards.
struct ShareShards {
    int64_t first = 0, end = 0;
    int64_t perRow = 0, perLayer = 0;  ///< shards along x, in a layer of shards
    int shardDepth = 0;                ///< brick layers in a layer of shards: 2^shardDepth
    bool holds(Vec3i shard) const {
        const int64_t i = shard.z * perLayer + shard.y * perRow + shard.x;
        return i >= first && i < end;
    }
    /// [a, b) of the layer's shards (numbered y, then x, in it): the share's part of the layer
    /// of shards that brick layer gz lies in; empty (a == b) where it holds none of them.
    struct Run {
        int64_t a = 0, b = 0;
        bool empty() const { return a >= b; }
    };
    Run layerRun(int64_t gz) const {
        const int64_t layer0 = (gz >> shardDepth) * perLayer;
        const int64_t a = std::clamp(first - layer0, int64_t{0}, perLayer);
        return {a, std::clamp(end - layer0, a, perLayer)};
    }
};
ShareShards shareShards(const Manifest& m, ConvertShare share);

/// What a share wrote into the output folder: its shards' table entries and its totals. The
/// level-`levels` planes of its brick layers (what the levels above are made from) wait in the
/// folder as bricks/p<layer>.vxb.tmp-planes until finishShares.
struct SharePart {
    std::vector<ShardEntry> shards;
    std::vector<uint64_t> levelBytes;
    uint32_t minValue = UINT32_MAX, maxValue = 0;
    uint32_t maxError = 0;
    nlohmann::json toJson() const;
    /// InternalError unless j is what toJson wrote (parts pass between the job's processes).
    static SharePart fromJson(const nlohmann::json& j);
};

/// The manifest convertVolume would write for this input, before any brick (the shards layout:
/// a share writes shards), with the checks convertVolume makes. The colour transform must be
/// chosen (rct or none): auto decides on the first bricks of one process.
Manifest planConvert(const io::VolumeReader& reader, const ConvertOptions& options);
/// Codes `share` of the layers of `m` (planConvert's) into workDir, another process's
/// StoreOutput folder. onLayer is called after each layer of the share.
SharePart convertShare(io::VolumeReader& reader, const Manifest& m,
                       const std::filesystem::path& workDir, const ConvertOptions& options,
                       ConvertShare share);
/// Merges every share's part into m, makes the levels above the bricks from the planes files in
/// z order (deleting them; afterLayer is called after each), and writes the shard table. The
/// caller then writes m and commits the folder.
void finishShares(Manifest& m, const std::filesystem::path& workDir, const ConvertOptions& options,
                  const std::vector<SharePart>& parts, const std::function<void()>& afterLayer);

}  // namespace voxwall::store
