// GzipStream.cpp — zlib gzFile over a file descriptor positioned at the stream's start; plain
// pread for raw streams.
#include "voxwall/io/GzipStream.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>
#include <zlib.h>

#include <algorithm>
#include <cerrno>
#include <cstring>

#include "ChannelCopy.h"
#include "voxwall/core/Error.h"
#include "voxwall/io/Regions.h"

namespace voxwall::io {

namespace {
gzFile gz(void* f) {
    return static_cast<gzFile>(f);
}
}  // namespace

GzipStream::GzipStream(const std::filesystem::path& path, uint64_t start, Mode mode)
    : mPath(path), mStart(start) {
    // O_NONBLOCK: a FIFO would otherwise block this open until a writer comes; the fstat then
    // refuses anything but a regular file. (Regular files ignore the flag.)
    const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC | O_NONBLOCK);
    if (fd < 0) fail<IoError>(path, "cannot open: {}", std::strerror(errno));
    struct stat st {};
    if (::fstat(fd, &st) != 0 || !S_ISREG(st.st_mode)) {
        const bool dir = S_ISDIR(st.st_mode);
        ::close(fd);
        if (dir) fail<IoError>(path, "is a directory, expected a file");
        fail<IoError>(path, "not a regular file (a FIFO, socket or device)");
    }
    mFileSize = uint64_t(st.st_size);
    if (mode == Mode::Raw) {
        mFd = fd;
        return;
    }
    // gzdopen remembers the descriptor's current offset as the stream start (for rewinds).
    if (::lseek(fd, off_t(start), SEEK_SET) < 0) {
        ::close(fd);
        fail<IoError>(path, "cannot seek to byte {}", start);
    }
    mGz = gzdopen(fd, "rb");
    if (!mGz) {
        ::close(fd);
        fail<IoError>(path, "cannot open");
    }
    gzbuffer(gz(mGz), 1 << 18);  // larger than the 8 KiB default: fewer syscalls
    // gzdirect only knows after the first read: peek by reading nothing useful.
    std::byte probe;
    const int n = gzread(gz(mGz), &probe, 1);
    mCompressed = n >= 0 && gzdirect(gz(mGz)) == 0;
    gzrewind(gz(mGz));
    if (mode == Mode::Gzip && n > 0 && !mCompressed) {
        gzclose(gz(mGz));
        mGz = nullptr;
        fail<FormatError>(path, "expected gzip-compressed data at byte {}", start);
    }
}

uint64_t GzipStream::maxSize() const {
    const uint64_t rest = mFileSize > mStart ? mFileSize - mStart : 0;
    return mCompressed ? maxInflated(rest) : rest;
}

GzipStream::~GzipStream() {
    if (mGz) gzclose(gz(mGz));
    if (mFd >= 0) ::close(mFd);
}

size_t GzipStream::readSome(std::span<std::byte> dst) {
    size_t done = 0;
    if (mFd >= 0) {
        while (done < dst.size()) {
            const ssize_t n =
                ::pread(mFd, dst.data() + done, dst.size() - done, off_t(mStart + mPos + done));
            if (n < 0) {
                if (errno == EINTR) continue;
                fail<IoError>(mPath, "read error at byte {}: {}", mStart + mPos + done,
                              std::strerror(errno));
            }
            if (n == 0) break;
            done += size_t(n);
        }
        mPos += done;
        return done;
    }
    while (done < dst.size()) {
        const unsigned want = unsigned(std::min<size_t>(dst.size() - done, 1u << 30));
        const int n = gzread(gz(mGz), dst.data() + done, want);
        if (n < 0) {
            int err = 0;
            const char* msg = gzerror(gz(mGz), &err);
            fail<FormatError>(mPath, "corrupt compressed data near byte {}: {}", mPos + done,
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
        if (mGz) {
            int err = 0;
            const char* msg = gzerror(gz(mGz), &err);
            if (err != Z_OK && err != Z_BUF_ERROR)
                fail<FormatError>(mPath, "corrupt compressed data: {}", msg);
        }
        fail<FormatError>(mPath, "truncated: needed {} bytes at offset {}, data ends at {}",
                          dst.size(), start, start + n);
    }
}

void GzipStream::seek(uint64_t offset) {
    if (offset == mPos) return;
    if (mFd >= 0) {
        mPos = offset;
        return;
    }
    const z_off_t r = gzseek(gz(mGz), z_off_t(offset), SEEK_SET);
    if (r < 0 || uint64_t(r) != offset) {
        int err = 0;
        const char* msg = gzerror(gz(mGz), &err);
        fail<FormatError>(mPath, "truncated or corrupt: cannot reach byte {} ({})", offset,
                          err == Z_OK ? "end of data" : msg);
    }
    mPos = offset;
}

void readChannelSlices(GzipStream& in, uint64_t offset, size_t samples, size_t sampleBytes,
                       size_t channels, std::span<const int> keep, int64_t count,
                       std::span<std::byte> dst, LazyBuffer& scratch) {
    in.seek(offset);
    bool all = keep.size() == channels;
    for (size_t j = 0; all && j < keep.size(); ++j) all = keep[j] == int(j);
    if (all) {
        in.read(dst);
        return;
    }
    scratch.resize(samples * channels * sampleBytes);
    const size_t outSlice = samples * keep.size() * sampleBytes;
    for (int64_t i = 0; i < count; ++i) {
        in.read(scratch.span());
        copyChannels(scratch.data(), channels, keep, samples, sampleBytes,
                     dst.data() + size_t(i) * outSlice, keep.size());
    }
}

void readChannelRegion(GzipStream& in, uint64_t offset, Vec3i dims, size_t sampleBytes,
                       size_t channels, std::span<const int> keep, const Box3i& box,
                       std::span<std::byte> dst, LazyBuffer& scratch) {
    bool all = keep.size() == channels;
    for (size_t j = 0; all && j < keep.size(); ++j) all = keep[j] == int(j);
    const uint64_t inVoxel = channels * sampleBytes, outVoxel = keep.size() * sampleBytes;
    forEachRegionRun(dims, box, all, [&](uint64_t at, uint64_t n, uint64_t out) {
        in.seek(offset + at * inVoxel);
        if (all) {
            in.read(dst.subspan(size_t(out * outVoxel), size_t(n * outVoxel)));
            return;
        }
        scratch.resize(std::max(scratch.size(), size_t(n * inVoxel)));
        in.read(scratch.span().first(size_t(n * inVoxel)));
        copyChannels(scratch.data(), channels, keep, size_t(n), sampleBytes,
                     dst.data() + out * outVoxel, keep.size());
    });
}

}  // namespace voxwall::io
