// voxwall/store/BrickFile.h — the on-disk layout of one brick (an octree leaf).
//
//   "VXWB"  u8 version  u8 levels  u8 sampleBytes  u8 0
//   u32 dims.x  u32 dims.y  u32 dims.z          (padded brick dims, multiples of 2^levels)
//   u32 chunkCount (= levels + 1)  u64 chunkBytes[chunkCount]
//   chunk 0: the coarsest low-pass (level `levels`), chunk j: the detail coefficients that refine
//   level (levels-j+1) to (levels-j); each chunk one zstd frame (see CoefficientCodec.h).
//
// Reading level k needs the header and chunks 0..levels-k: a prefix of the file and nothing else.
// All integers little-endian.
#pragma once

#include <algorithm>
#include <cstdint>
#include <filesystem>
#include <span>
#include <type_traits>
#include <vector>

#include "voxwall/core/SampleType.h"
#include "voxwall/core/Vec3.h"

namespace voxwall::store {

struct BrickHeader {
    Vec3i dims;
    int levels = 0;
    int sampleBytes = 1;
    std::vector<uint64_t> chunkBytes;

    static size_t headerBytes(int levels) { return 24 + 8 * size_t(levels + 1); }
    /// Bytes of the file prefix that level k needs.
    uint64_t prefixBytes(int level) const;
};

struct EncodedBrick {
    std::vector<std::byte> bytes;
    BrickHeader header;
    uint32_t maxError = 0;  ///< max |decoded - original| at level 0 (0 unless threshold > 0)
};

/// Coefficient type for a sample type: int16_t holds every coefficient of 8-bit data.
template <SampleType T>
using CoefficientFor = std::conditional_t<T == SampleType::UInt8, int16_t, int32_t>;

/// Encodes a brick (samples in `values`, padded dims; used as scratch). Detail coefficients with
/// |c| <= threshold are zeroed (threshold 0: lossless). C: int16_t for uint8, int32_t for uint16.
template <class C>
EncodedBrick encodeBrick(std::vector<C>& values, Vec3i dims, int levels, SampleType type,
                         uint32_t threshold, int zstdLevel);

/// Parses and checks the header at the start of `prefix`; FormatError naming `file`.
BrickHeader parseBrickHeader(std::span<const std::byte> prefix, const std::filesystem::path& file);

/// Decodes level k from a prefix of at least header.prefixBytes(k) bytes: dims ceil(dims/2^k),
/// values clamped to the sample range unless `clamp` is false (a lossy store's coarse levels are
/// refined further from their unclamped values). FormatError naming `file` on corrupt data.
template <class C>
std::vector<C> decodeBrick(std::span<const std::byte> prefix, const BrickHeader& header, int level,
                           SampleType type, const std::filesystem::path& file, bool clamp = true);

/// decodeBrick (clamped) straight into samples T (uint8_t, uint16_t) of a larger volume: voxel
/// (x, y, z) of the level-k brick goes to out[x + y * rowStride + z * planeStride]. The same values
/// as decodeBrick then copyBrickRegion of the whole brick, without the intermediate brick.
template <class T>
void decodeBrickSamples(std::span<const std::byte> prefix, const BrickHeader& header, int level,
                        SampleType type, const std::filesystem::path& file, T* out,
                        int64_t rowStride, int64_t planeStride);

/// Copies `region` (level-k voxels) of a decoded brick whose level-k origin is `origin` into the
/// samples of `out` (dims outDims, origin outOrigin), clamping to [0, maxValue].
template <class T, class C>
void copyBrickRegion(const C* brick, Vec3i brickDims, Vec3i origin, const Box3i& region, T* out,
                     const Box3i& outBox, int32_t maxValue) {
    const Vec3i od = outBox.size();
    for (int64_t z = region.lo.z; z < region.hi.z; ++z)
        for (int64_t y = region.lo.y; y < region.hi.y; ++y) {
            const C* s = brick + ((z - origin.z) * brickDims.y + (y - origin.y)) * brickDims.x +
                         (region.lo.x - origin.x);
            T* d = out + ((z - outBox.lo.z) * od.y + (y - outBox.lo.y)) * od.x +
                   (region.lo.x - outBox.lo.x);
            for (int64_t x = 0; x < region.hi.x - region.lo.x; ++x)
                d[x] = T(std::clamp<int32_t>(int32_t(s[x]), 0, maxValue));
        }
}

}  // namespace voxwall::store
