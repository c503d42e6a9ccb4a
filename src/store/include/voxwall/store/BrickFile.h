// voxwall/store/BrickFile.h — the on-disk layout of one brick (an octree leaf).
//
//   "VXWB"  u8 version  u8 levels  u8 sampleBytes  u8 channels
//   u32 dims.x  u32 dims.y  u32 dims.z          (padded brick dims, multiples of 2^levels)
//   u32 chunkCount (= (levels + 1) * C)  u64 chunkBytes[chunkCount]
//   chunks, coarsest level first and every channel at each level: the coarsest low-pass (level
//   `levels`) of channels 0..C-1, then the details that refine level `levels` to `levels`-1 of
//   channels 0..C-1, ... (chunk index j * C + c: band j of channel c); each chunk one zstd frame
//   (see CoefficientCodec.h).
//
// Version 1 (every single-channel brick, written exactly as before channels existed): the
// channels byte is 0 and C = 1. Version 2 (C > 1): bits 0-4 of the channels byte are C (2..16) and
// bit 7 says that channels 0-2 hold the reversible colour transform Y, Cb, Cr of R, G, B
// (ColourTransform.h; 8-bit data only); the low-pass of Cb and Cr is then signed and coded like
// details.
//
// Reading level k needs the header and chunks 0..(levels-k+1)*C-1: a prefix of the file, for all
// channels, and nothing else. All integers little-endian.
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

inline constexpr int kMaxChannels = 16;

struct BrickHeader {
    Vec3i dims;
    int levels = 0;
    int sampleBytes = 1;
    int channels = 1;
    bool rct = false;                  ///< channels 0-2 hold Y, Cb, Cr (ColourTransform.h)
    std::vector<uint64_t> chunkBytes;  ///< (levels + 1) * channels: index band * channels + c

    static size_t headerBytes(int levels, int channels = 1) {
        return 24 + 8 * size_t(levels + 1) * size_t(channels);
    }
    /// Bytes of the file prefix that level k needs (every channel).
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
/// With channels > 1, `values` holds the channels one after the other (planar: channel c at
/// c * dims.product()), already colour transformed when `rct` (then threshold must be 0).
template <class C>
EncodedBrick encodeBrick(std::vector<C>& values, Vec3i dims, int levels, SampleType type,
                         uint32_t threshold, int zstdLevel, int channels = 1, bool rct = false);

/// Parses and checks the header at the start of `prefix`; FormatError naming `file`.
BrickHeader parseBrickHeader(std::span<const std::byte> prefix, const std::filesystem::path& file);

/// Decodes level k of channel `channel` from a prefix of at least header.prefixBytes(k) bytes:
/// dims ceil(dims/2^k), values clamped to the sample range unless `clamp` is false (a lossy
/// store's coarse levels are refined further from their unclamped values). The values are the
/// stored ones: Y, Cb, Cr for channels 0-2 of an RCT brick (never clamped then). FormatError
/// naming `file` on corrupt data.
template <class C>
std::vector<C> decodeBrick(std::span<const std::byte> prefix, const BrickHeader& header, int level,
                           SampleType type, const std::filesystem::path& file, bool clamp = true,
                           int channel = 0);

/// The samples of every channel (colour transform undone, clamped) straight into samples T
/// (uint8_t, uint16_t) of a larger volume, interleaved: sample c of voxel (x, y, z) of the
/// level-k brick goes to out[(x + y * rowStride + z * planeStride) * C + c]. For C = 1 the same
/// values as decodeBrick then copyBrickRegion of the whole brick, without the intermediate brick.
template <class T>
void decodeBrickSamples(std::span<const std::byte> prefix, const BrickHeader& header, int level,
                        SampleType type, const std::filesystem::path& file, T* out,
                        int64_t rowStride, int64_t planeStride);

/// Copies `region` (level-k voxels) of a decoded brick whose level-k origin is `origin` into the
/// samples of `out` (box outBox), clamping to [0, maxValue]. Both hold `channels` interleaved
/// samples per voxel.
template <class T, class C>
void copyBrickRegion(const C* brick, Vec3i brickDims, Vec3i origin, const Box3i& region, T* out,
                     const Box3i& outBox, int32_t maxValue, int channels = 1) {
    const Vec3i od = outBox.size();
    const int64_t n = channels;
    for (int64_t z = region.lo.z; z < region.hi.z; ++z)
        for (int64_t y = region.lo.y; y < region.hi.y; ++y) {
            const C* s = brick + (((z - origin.z) * brickDims.y + (y - origin.y)) * brickDims.x +
                                  (region.lo.x - origin.x)) *
                                     n;
            T* d = out + (((z - outBox.lo.z) * od.y + (y - outBox.lo.y)) * od.x +
                          (region.lo.x - outBox.lo.x)) *
                             n;
            for (int64_t x = 0; x < (region.hi.x - region.lo.x) * n; ++x)
                d[x] = T(std::clamp<int32_t>(int32_t(s[x]), 0, maxValue));
        }
}

}  // namespace voxwall::store
