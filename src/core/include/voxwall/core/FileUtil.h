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

/// An open folder. Files opened through it (InputFile(dir, name)) are found in that folder even
/// after its path has been renamed or replaced: a reader that opened a store keeps reading that
/// store while `convert --force` swaps a new one into its place, never a mix of the two.
class Directory {
  public:
    /// IoError naming the path unless it is a folder that can be opened.
    explicit Directory(const std::filesystem::path& path);
    ~Directory();
    Directory(const Directory&) = delete;
    Directory& operator=(const Directory&) = delete;

    int fd() const { return mFd; }
    const std::filesystem::path& path() const { return mPath; }

  private:
    std::filesystem::path mPath;
    int mFd = -1;
};

/// A read-only file descriptor with positional reads; only regular files are opened.
class InputFile {
  public:
    explicit InputFile(const std::filesystem::path& path);
    /// `relative` inside `dir` (named dir.path() / relative in errors).
    InputFile(const Directory& dir, const std::filesystem::path& relative);
    ~InputFile();
    InputFile(InputFile&& o) noexcept;
    InputFile& operator=(InputFile&&) = delete;
    InputFile(const InputFile&) = delete;

    uint64_t size() const { return mSize; }
    const std::filesystem::path& path() const { return mPath; }
    /// Reads exactly dst.size() bytes at offset; FormatError("truncated") if the file is shorter.
    void readAt(uint64_t offset, std::span<std::byte> dst) const;
    /// Whether bytes [begin, end) may hold data: false only where the file system reports a
    /// hole of a sparse file (lseek SEEK_DATA), which reads as zeros. Safe beside readAt.
    bool mayHoldData(uint64_t begin, uint64_t end) const;

  private:
    void openAt(int dirFd, const char* name);

    std::filesystem::path mPath;
    int mFd = -1;
    uint64_t mSize = 0;
};

}  // namespace voxwall
