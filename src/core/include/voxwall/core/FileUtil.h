// voxwall/core/FileUtil.h — whole-file and positional I/O with errors that name the file,
// and atomic writes (temporary name, then rename).
#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <span>
#include <string>
#include <vector>

namespace voxwall {

/// Reads the whole file; IoError if it cannot be opened or read.
std::vector<std::byte> readFile(const std::filesystem::path& path);
std::string readTextFile(const std::filesystem::path& path);

/// Writes data to path via path.tmp-<pid> and rename, so readers never see a partial file.
void writeFileAtomic(const std::filesystem::path& path, std::span<const std::byte> data);
void writeFileAtomic(const std::filesystem::path& path, const std::string& text);

/// IoError naming the file unless it is a regular file (missing, a folder, a FIFO, a socket or a
/// device): call before handing a path to a library that opens it itself (libtiff, GDCM, zlib),
/// since opening a FIFO blocks forever.
void checkRegularFile(const std::filesystem::path& path);

/// A read-only file descriptor with positional reads; only regular files are opened.
class InputFile {
  public:
    explicit InputFile(const std::filesystem::path& path);
    ~InputFile();
    InputFile(InputFile&& o) noexcept;
    InputFile& operator=(InputFile&&) = delete;
    InputFile(const InputFile&) = delete;

    uint64_t size() const { return mSize; }
    const std::filesystem::path& path() const { return mPath; }
    /// Reads exactly dst.size() bytes at offset; FormatError("truncated") if the file is shorter.
    void readAt(uint64_t offset, std::span<std::byte> dst) const;

  private:
    std::filesystem::path mPath;
    int mFd = -1;
    uint64_t mSize = 0;
};

}  // namespace voxwall
