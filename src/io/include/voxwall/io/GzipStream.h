// voxwall/io/GzipStream.h — forward reading of a byte stream that may be gzip-compressed, from
// a starting offset in a file, with errors that name the file.
//
// Auto lets zlib decide (gzip magic, else the bytes as they are); Raw never decompresses (raw
// samples may start with the gzip magic by chance); Gzip insists on compressed data.
#pragma once

#include <cstdint>
#include <filesystem>
#include <span>
#include <vector>

#include "voxwall/core/Vec3.h"
#include "voxwall/io/ReadLimits.h"

namespace voxwall::io {

class GzipStream {
  public:
    enum class Mode { Auto, Raw, Gzip };
    explicit GzipStream(const std::filesystem::path& path, uint64_t start = 0,
                        Mode mode = Mode::Auto);
    ~GzipStream();
    GzipStream(const GzipStream&) = delete;
    GzipStream& operator=(const GzipStream&) = delete;

    /// Reads exactly dst.size() bytes; FormatError if the data ends first or is corrupt.
    void read(std::span<std::byte> dst);
    /// Reads up to dst.size() bytes; returns how many (fewer only at the end).
    size_t readSome(std::span<std::byte> dst);
    /// Moves to an offset of the (uncompressed) stream; cheap forward, a rewind backward.
    void seek(uint64_t offset);
    uint64_t tell() const { return mPos; }
    bool compressed() const { return mCompressed; }
    /// The most stream bytes the file can hold from the start: its remaining size for raw data,
    /// maxInflated of it for gzip. A header needing more is truncated, known before reading.
    uint64_t maxSize() const;
    const std::filesystem::path& path() const { return mPath; }

  private:
    std::filesystem::path mPath;
    void* mGz = nullptr;  // gzFile, kept out of the header so zlib.h stays private
    int mFd = -1;         // Raw mode
    uint64_t mStart = 0;
    uint64_t mPos = 0;
    uint64_t mFileSize = 0;
    bool mCompressed = false;
};

/// Reads `count` z-slices of `samples` voxels from `in` at stream offset `offset` into dst. Each
/// voxel is `channels` interleaved samples of `sampleBytes` bytes; channels keep[0..] are kept,
/// interleaved in that order (all of them in order: the slices are read straight into dst).
/// `scratch` holds one interleaved slice between calls. Bytes are left in file order: the caller
/// swaps them if needed.
void readChannelSlices(GzipStream& in, uint64_t offset, size_t samples, size_t sampleBytes,
                       size_t channels, std::span<const int> keep, int64_t count,
                       std::span<std::byte> dst, LazyBuffer& scratch);

/// readChannelSlices for a box of a volume of `dims` voxels that starts at stream offset
/// `offset` (a Raw stream: seeks are free), into dst in box order; `scratch` holds one row.
void readChannelRegion(GzipStream& in, uint64_t offset, Vec3i dims, size_t sampleBytes,
                       size_t channels, std::span<const int> keep, const Box3i& box,
                       std::span<std::byte> dst, LazyBuffer& scratch);

}  // namespace voxwall::io
