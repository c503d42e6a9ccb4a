// voxwall/store/VolumeStore.h — reading a store: subvolumes at a wavelet level.
//
// readBox(level, box) assembles the level-`level` samples of a level-0 box from the bricks it
// touches, reading from each brick file only the prefix that level needs (the coarsest level
// first in every file, then each finer level's detail coefficients). Bricks that were not stored
// (empty) read as 0. A level above the brick pyramids (Manifest::isUpperLevel) reads that level's
// own bricks, whole. This is the loader the renderer uses for tile textures and the fallback.
//
// Channels: a store of C channels reads as C samples per voxel, interleaved: sample c of level-k
// voxel (x, y, z) of a LevelVolume is data[((z * ny + y) * nx + x) * C + c] (channel fastest,
// then x, y, z: the layout VolumeReader::readSlices hands to the converter). R, G, B come back
// as R, G, B whether or not the store holds them colour transformed.
#pragma once

#include <atomic>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <unordered_map>
#include <vector>

#include "voxwall/store/BrickCache.h"
#include "voxwall/store/BrickFile.h"
#include "voxwall/store/BrickIndex.h"
#include "voxwall/store/Manifest.h"

namespace voxwall {
class InputFile;
}

namespace voxwall::store {

/// What a read cost; fields add up over calls.
struct ReadStats {
    uint64_t bytesRead = 0;    ///< brick-file bytes read
    uint64_t bricksRead = 0;   ///< brick files opened
    uint64_t bricksEmpty = 0;  ///< touched bricks that were not stored (zeros)
    uint64_t cacheHits = 0;    ///< bricks served from the BrickCache (no file read)
    uint64_t cacheMisses = 0;  ///< bricks looked up in the cache and decoded from their file

    /// Field by field: what two reads read together, and what was read between two totals.
    ReadStats& operator+=(const ReadStats& o) {
        bytesRead += o.bytesRead;
        bricksRead += o.bricksRead;
        bricksEmpty += o.bricksEmpty;
        cacheHits += o.cacheHits;
        cacheMisses += o.cacheMisses;
        return *this;
    }
    friend ReadStats operator+(ReadStats a, const ReadStats& b) { return a += b; }
    friend ReadStats operator-(const ReadStats& a, const ReadStats& b) {
        return {a.bytesRead - b.bytesRead, a.bricksRead - b.bricksRead,
                a.bricksEmpty - b.bricksEmpty, a.cacheHits - b.cacheHits,
                a.cacheMisses - b.cacheMisses};
    }
    bool operator==(const ReadStats&) const = default;
};

/// The level-0 box widened by one level-k voxel on each side, on the level-k grid, clamped to
/// dims: what a tile reads at level k, so that the samples at its edges have their neighbours
/// (paper 6.2). The one definition of a box's margin (the plain render and the tile loader).
inline Box3i widenBox(const Box3i& box0, int level, Vec3i dims) {
    const int64_t s = int64_t{1} << level;
    Box3i b{{(box0.lo.x / s - 1) * s, (box0.lo.y / s - 1) * s, (box0.lo.z / s - 1) * s},
            {(ceilDiv(box0.hi.x, s) + 1) * s, (ceilDiv(box0.hi.y, s) + 1) * s,
             (ceilDiv(box0.hi.z, s) + 1) * s}};
    return intersect(b, {{0, 0, 0}, dims});
}

/// Samples of one subvolume at one level: channel fastest, then x; `box` is in level-`level`
/// voxels.
struct LevelVolume {
    int level = 0;
    Box3i box;  ///< level-k voxel box (half-open)
    SampleType sampleType = SampleType::UInt8;
    int channels = 1;             ///< samples per voxel
    std::vector<std::byte> data;  ///< box.volume() * channels samples
    Vec3i dims() const { return box.size(); }
};

class VolumeStore {
  public:
    /// Opens STORE (reads and validates the manifest). IoError / FormatError.
    explicit VolumeStore(std::filesystem::path dir);

    const Manifest& manifest() const { return *mManifest; }
    /// Which bricks the store holds and where (a sharded store's shard indexes, read lazily).
    const BrickIndex& index() const { return *mIndex; }
    /// Bytes of manifest.json read when the store was opened (BrickIndex::stats has the rest).
    uint64_t manifestBytes() const { return mManifestBytes; }
    const std::filesystem::path& dir() const { return mDir; }
    /// The store's folder as opened: read bricks through it (InputFile(dir, brickFileName(...))).
    const std::shared_ptr<const Directory>& storeDir() const { return mStoreDir; }

    /// The level-k samples covering level-0 box `box0` (clamped to the volume): the level-k box
    /// is toLevel(box0, k) clamped to levelDims(k). threads == 0: all cores. Throws FormatError
    /// naming the brick file if a brick is corrupt or truncated.
    LevelVolume readBox(int level, const Box3i& box0, ReadStats* stats = nullptr,
                        unsigned threads = 0) const;
    /// The whole volume at level k.
    LevelVolume readLevel(int level, ReadStats* stats = nullptr, unsigned threads = 0) const {
        return readBox(level, mManifest->volumeBox(), stats, threads);
    }
    /// Decoded bricks are kept in (and served from) `cache` from now on; null turns caching off.
    /// One cache may serve several stores only if their brick paths differ (one store per cache).
    void setCache(std::shared_ptr<BrickCache> cache) { mCache = std::move(cache); }
    const std::shared_ptr<BrickCache>& cache() const { return mCache; }
    /// Decodes the bricks a box touches at level k into the cache without assembling anything
    /// (prefetch, e.g. of a hull around a tile's frustum). No-op without a cache.
    void prefetch(int level, const Box3i& box0, ReadStats* stats = nullptr) const;
    /// The stored bricks that level-0 box `box0` touches (BrickIndex::touching).
    std::vector<const BrickRecord*> bricksTouching(const Box3i& box0,
                                                   uint64_t* emptyTouched = nullptr) const {
        return mIndex->touching(box0, emptyTouched);
    }
    /// Brick files opened so far (a shard or level file once while it stays open; a files-layout
    /// brick at each read).
    uint64_t filesOpened() const;
    /// The file of a stored brick (its own or its shard), named as in errors.
    std::filesystem::path brickFile(const BrickRecord& brick) const {
        return mDir / mIndex->fileOf(brick);
    }

    /// The checked file prefix that level k of a stored brick needs: its header agrees with the
    /// manifest and the file has the size the manifest records. FormatError / IoError naming it.
    struct BrickPrefix {
        std::filesystem::path file;
        BrickHeader header;
        std::vector<std::byte> bytes;
    };
    BrickPrefix readPrefix(const BrickRecord& brick, int level, ReadStats* stats = nullptr) const;

    /// Decoded samples of one stored brick at level k (its full padded brick extent at that level;
    /// C interleaved samples per voxel).
    std::vector<int32_t> readBrick(const BrickRecord& brick, int level,
                                   ReadStats* stats = nullptr) const;

  private:
    /// readPrefix into `bytes` (grown if needed; the prefix is its first prefixBytes[level] bytes).
    BrickHeader readPrefixInto(const BrickRecord& brick, int level,
                               const std::filesystem::path& file, std::vector<std::byte>& bytes,
                               ReadStats* stats) const;

    template <class C>
    std::vector<C> decodeBrickAt(const BrickRecord& brick, int level, ReadStats* stats) const;

    /// Decodes a brick at level k straight into samples (see decodeBrickSamples).
    template <class T>
    void decodeSamplesAt(const BrickRecord& brick, int level, T* out, int64_t rowStride,
                         int64_t planeStride, ReadStats* stats) const;
    /// Decodes a brick into `region` of `out`: in place when the region is the whole brick.
    template <class T>
    void decodeOut(const BrickRecord& brick, int level, Vec3i brickDims, Vec3i origin,
                   const Box3i& region, LevelVolume& out, ReadStats* stats) const;

    /// readBox at a level above the brick pyramids: from that level's own bricks.
    template <class T>
    void readUpper(LevelVolume& out, ReadStats* stats, unsigned threads) const;

    template <class T>
    BrickCache::Samples cachedSamples(const BrickRecord& brick, int level, ReadStats* stats) const;

    /// A brick's file (relative to the store), open for reading: kept open across reads in a
    /// sharded store (OpenFiles), opened for the read in a files-layout one.
    std::shared_ptr<const InputFile> brickInput(const std::filesystem::path& relative) const;

    std::filesystem::path mDir;
    /// The store's folder, opened once: the manifest and every brick are read through it, so a
    /// store replaced at mDir while this one reads is never mixed into it.
    std::shared_ptr<const Directory> mStoreDir;
    /// Held by pointer: the index refers to it, and a moved store keeps both where they are.
    std::shared_ptr<const Manifest> mManifest;
    std::shared_ptr<const BrickIndex> mIndex;
    uint64_t mManifestBytes = 0;
    std::shared_ptr<BrickCache> mCache;
    class OpenFiles;
    std::shared_ptr<OpenFiles> mOpenFiles;
};

}  // namespace voxwall::store
