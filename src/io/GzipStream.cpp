// GzipStream.cpp — zlib gzFile wrapper; gzread reads plain files as they are.
#include "voxwall/io/GzipStream.h"

#include <zlib.h>

#include <cerrno>
#include <cstring>

#include "voxwall/core/Error.h"

namespace voxwall::io {

namespace {
gzFile gz(void* f) { return static_cast<gzFile>(f); }
}  // namespace

GzipStream::GzipStream(const std::filesystem::path& path) : mPath(path) {
    std::error_code ec;
    if (std::filesystem::is_directory(path, ec)) fail<IoError>(path, "is a directory, expected a file");
    mFile = gzopen(path.c_str(), "rb");
    if (!mFile) fail<IoError>(path, "cannot open: {}", std::strerror(errno));
    gzbuffer(gz(mFile), 1 << 18);  // larger than the 8 KiB default: fewer syscalls
    mCompressed = gzdirect(gz(mFile)) == 0;
}

GzipStream::~GzipStream() {
    if (mFile) gzclose(gz(mFile));
}

size_t GzipStream::readSome(std::span<std::byte> dst) {
    size_t done = 0;
    while (done < dst.size()) {
        const unsigned want = unsigned(std::min<size_t>(dst.size() - done, 1u << 30));
        const int n = gzread(gz(mFile), dst.data() + done, want);
        if (n < 0) {
            int err = 0;
            const char* msg = gzerror(gz(mFile), &err);
            fail<FormatError>(mPath, "corrupt compressed data at byte {}: {}", mPos + done,
                              err == Z_ERRNO ? std::strerror(errno) : msg);
        }
        if (n == 0) break;
        done += size_t(n);
    }
    mPos += done;
    return done;
}

void GzipStream::read(std::span<std::byte> dst) {
    const uint64_t start = mPos;
    const size_t n = readSome(dst);
    if (n != dst.size()) {
        int err = 0;
        const char* msg = gzerror(gz(mFile), &err);
        if (err != Z_OK && err != Z_BUF_ERROR)
            fail<FormatError>(mPath, "corrupt compressed data: {}", msg);
        fail<FormatError>(mPath, "truncated: needed {} bytes at offset {}, data ends at {}",
                          dst.size(), start, start + n);
    }
}

void GzipStream::seek(uint64_t offset) {
    if (offset == mPos) return;
    const z_off_t r = gzseek(gz(mFile), z_off_t(offset), SEEK_SET);
    if (r < 0 || uint64_t(r) != offset) {
        int err = 0;
        const char* msg = gzerror(gz(mFile), &err);
        fail<FormatError>(mPath, "truncated or corrupt: cannot reach byte {} ({})", offset,
                          err == Z_OK ? "end of data" : msg);
    }
    mPos = offset;
}

}  // namespace voxwall::io
