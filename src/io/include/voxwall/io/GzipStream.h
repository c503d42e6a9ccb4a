// voxwall/io/GzipStream.h — forward reading of a file that may or may not be gzip-compressed
// (zlib's transparent mode), with errors that name the file.
#pragma once

#include <cstdint>
#include <filesystem>
#include <span>

namespace voxwall::io {

class GzipStream {
public:
    explicit GzipStream(const std::filesystem::path& path);
    ~GzipStream();
    GzipStream(const GzipStream&) = delete;
    GzipStream& operator=(const GzipStream&) = delete;

    /// Reads exactly dst.size() bytes; FormatError if the data ends first or is corrupt.
    void read(std::span<std::byte> dst);
    /// Reads up to dst.size() bytes; returns how many (fewer only at the end).
    size_t readSome(std::span<std::byte> dst);
    /// Moves to an uncompressed offset; cheap forward, a rewind and re-read backward.
    void seek(uint64_t offset);
    uint64_t tell() const { return mPos; }
    bool compressed() const { return mCompressed; }
    const std::filesystem::path& path() const { return mPath; }

private:
    std::filesystem::path mPath;
    void* mFile = nullptr;  // gzFile, kept out of the header so zlib.h stays private
    uint64_t mPos = 0;
    bool mCompressed = false;
};

}  // namespace voxwall::io
