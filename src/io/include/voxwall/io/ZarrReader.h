// voxwall/io/ZarrReader.h — Zarr v2 and v3 arrays in a local folder, plain or as OME-Zarr
// (NGFF 0.4 `multiscales` in .zattrs, NGFF 0.5 under zarr.json's attributes.ome).
//
// Convention: the array's axes are named t, c, z, y, x (NGFF `axes`, v3 `dimension_names`, else
// by rank: yx, zyx, czyx, tczyx); x and y are required, z is 1 where absent. Level 0 of the
// first multiscale is read unless options.scaleLevel says otherwise; the voxel size is the
// product of the dataset's and the multiscale's `scale` transforms, converted to mm by the axes'
// units. A `t` axis of more than one point needs options.time; a `c` axis gives its channels
// (options.channels chooses some, names and colours from `omero.channels`).
//
// Streaming: readSlices decodes only the chunks that intersect the z range asked for; when a
// slab covers part of a z-row of compressed chunks, that row's decoded chunks are kept (at most
// one row, and none when a row would take more than kMaxRowCacheBytes) so the next slab does not
// decode them again; uncompressed chunks are read again instead. Codecs: blosc (every inner codec,
// shuffle and bitshuffle), zstd, gzip, zlib, none; v3 also `bytes` (endian) and `transpose`.
// Missing chunk files are the fill value: the chunk files present are listed once at open (one
// directory walk, no stat per chunk), so a sparse array costs what its files cost, and
// knownValue() tells a region no file covers without reading it. Every size is checked before
// allocation: shape and chunk products, the chunk file's size, and the size a chunk decompresses to
// against the chunk's size.
#pragma once

#include <array>
#include <cstdint>
#include <filesystem>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "voxwall/io/ReadLimits.h"
#include "voxwall/io/SourceReader.h"
#include "voxwall/io/VolumeReader.h"

namespace voxwall::io {

class ZarrReader final : public SourceReader {
  public:
    ZarrReader(const std::filesystem::path& path, const ReaderOptions& options);
    ~ZarrReader() override;
    const SourceInfo& info() const override { return mInfo; }
    void readSlices(int64_t z0, int64_t count, std::span<std::byte> dst) override;
    const std::filesystem::path& source() const override { return mPath; }
    /// Regions decode the chunk files that meet them (none kept between regions).
    bool readsRegions() const override { return true; }
    void readRegion(const Box3i& box, std::span<std::byte> dst) override;

    /// True for a folder holding .zarray, .zgroup or zarr.json, or a name ending in .zarr.
    static bool looksLike(const std::filesystem::path& path);
    /// True for http(s)://, s3:// and gs:// names: they are refused (only local folders).
    static bool isUrl(const std::string& input);
    /// The fill value where no chunk file of the time point and channels read covers `box`.
    std::optional<double> knownValue(const Box3i& box) const override;
    /// Chunk files opened so far (missing chunks cost nothing).
    uint64_t chunkFilesOpened() const { return mChunkFilesOpened; }
    /// Chunk files present (of the time point and channels read), listed at open.
    uint64_t chunkFilesPresent() const { return mPresent.size(); }

    /// Largest decoded chunk, and largest z-row of decoded chunks kept between slabs.
    static constexpr uint64_t kMaxChunkBytes = uint64_t{1} << 31;
    static constexpr uint64_t kMaxRowCacheBytes = uint64_t{1} << 30;

    struct Array;  // the array's metadata (ZarrReader.cpp)

  private:
    void listChunks();
    // Whether a chunk file of z-row `row` has a (c, y, x) key in [lo, hi].
    bool anyPresent(int64_t row, uint64_t lo, uint64_t hi) const;
    void decodeChunk(const std::vector<int64_t>& index, LazyBuffer& out, bool& present);
    // The part of a decoded chunk inside `box` into dst (box's voxels, channels interleaved).
    void copyChunk(const std::vector<int64_t>& index, const std::byte* chunk, const Box3i& box,
                   std::span<std::byte> dst);
    // `samples` fill values at out.
    void fill(std::byte* out, size_t samples) const;

    std::filesystem::path mPath;
    std::unique_ptr<Array> mArray;
    SourceInfo mInfo;
    std::vector<int> mChannels;  // the c indices read, in output order (one entry: {0} if no c)
    std::array<int, 5> mDimOf{-1, -1, -1, -1, -1};  // array axis of t, c, z, y, x (-1: none)
    int64_t mTime = 0;
    // The decoded chunks of one z-row, by chunk index (empty buffer: the chunk is missing).
    int64_t mCachedRow = -1;
    std::map<std::vector<int64_t>, LazyBuffer> mRowCache;
    std::vector<LazyBuffer> mSpare;  // buffers of the previous row, reused
    LazyBuffer mChunk;
    // The chunk files present, as (z-row, (c * ny + y) * nx + x) in chunk indices, sorted.
    std::vector<std::pair<int64_t, uint64_t>> mPresent;
    std::vector<int64_t> mCChunks;               // c-chunk indices of the channels read
    int64_t mGridX = 1, mGridY = 1, mGridZ = 1;  // chunks along x, y, z
    uint64_t mChunkFilesOpened = 0;
    std::vector<std::byte> mFile;
};

}  // namespace voxwall::io
