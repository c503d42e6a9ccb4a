// voxwall/store/Manifest.h — the store's table of contents (manifest.json at its root).
//
// A store is a folder: manifest.json plus one brick file per non-empty octree leaf, in
// bricks/<octant path>.vxb. The manifest is written last and atomically, so a folder without it
// is not a store. Levels: 0 is full resolution, level k is downsampled by 2^k per axis, with dims
// ceil(dim/2^k); levels 0..levels are available. Brick boxes are in level-0 voxels, half-open,
// on a regular grid of brickSize (a multiple of 2^levels), clamped to the volume.
#pragma once

#include <array>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "voxwall/core/SampleType.h"
#include "voxwall/core/Vec3.h"
#include "voxwall/io/VolumeReader.h"

namespace voxwall {
class Directory;
}

namespace voxwall::store {

inline constexpr int kFormatVersion = 1;
inline constexpr const char* kManifestName = "manifest.json";
/// Largest octree depth and number of wavelet levels a store may have (what convert writes):
/// with dims bounded by checkDims they keep the grid, the padding and every brick size finite.
inline constexpr int kMaxDepth = 8;
inline constexpr int kMaxLevels = 8;

struct BrickRecord {
    std::string path;                     ///< octant path, also the file name stem
    Vec3i index;                          ///< grid index (0 .. 2^depth-1 per axis)
    Box3i box;                            ///< level-0 voxels covered, clamped to the volume
    uint32_t minValue = 0, maxValue = 0;  ///< value range of the brick's voxels (level 0)
    /// prefixBytes[k]: bytes of the brick file to read for level k (k = 0..levels).
    /// prefixBytes[levels] is the coarsest; prefixBytes[0] is the whole file.
    std::vector<uint64_t> prefixBytes;
    uint64_t fileBytes() const { return prefixBytes.empty() ? 0 : prefixBytes.front(); }
};

struct Manifest {
    int formatVersion = kFormatVersion;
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
    nlohmann::json source;  ///< how the store was made (input, format, tool version, time)
    std::vector<BrickRecord> bricks;  ///< stored (non-empty) bricks, sorted by path

    int64_t gridSize() const { return int64_t{1} << depth; }
    int64_t bricksTotal() const { return gridSize() * gridSize() * gridSize(); }
    Vec3i levelDims(int level) const { return ceilDiv(dims, int64_t{1} << level); }
    Box3i volumeBox() const { return {{0, 0, 0}, dims}; }
    /// Level-0 box of the brick at grid index idx, clamped to the volume (may be empty).
    Box3i brickBox(Vec3i idx) const;
    uint64_t bytesRaw() const { return uint64_t(dims.product()) * sampleBytes(sampleType); }
    uint64_t bytesStored() const;
    /// Bytes to read for level k from every stored brick.
    uint64_t bytesForLevel(int level) const;

    nlohmann::json toJson() const;
    static Manifest fromJson(const nlohmann::json& j, const std::filesystem::path& where);
    /// Loads STORE/manifest.json and checks it (every count and size bounded, integers strict);
    /// IoError / FormatError naming the file. Reads nothing else: `plan` and `info` need no
    /// bricks; a reader checks its first brick (checkFirstBrick) before allocating for it.
    static Manifest load(const std::filesystem::path& storeDir);
    /// The same, from an open store folder (see openStoreDir).
    static Manifest load(const Directory& storeDir);
    /// FormatError / IoError naming the brick file unless the first stored brick's file has the
    /// size, dims, levels and prefix sizes this manifest says (what readers allocate for).
    void checkFirstBrick(const Directory& storeDir) const;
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

/// Default octree depth: the smallest depth whose bricks hold at most 64^3 voxels (README).
int defaultDepth(Vec3i dims);
/// Brick size for (dims, depth, levels): ceil(dim / 2^depth) rounded up to a multiple of 2^levels.
Vec3i brickSizeFor(Vec3i dims, int depth, int levels);

}  // namespace voxwall::store
