#include "voxwall/core/FileUtil.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

#include "voxwall/core/Error.h"

namespace voxwall {

namespace fs = std::filesystem;

void checkRegularFile(const fs::path& path) {
    struct stat st {};
    if (::stat(path.c_str(), &st) != 0)
        fail<IoError>(path, "cannot open: {}", std::strerror(errno));
    if (S_ISDIR(st.st_mode)) fail<IoError>(path, "is a directory, expected a file");
    if (!S_ISREG(st.st_mode)) fail<IoError>(path, "not a regular file (a FIFO, socket or device)");
}

Directory::Directory(const fs::path& path) : mPath(path) {
    mFd = ::open(path.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
    if (mFd < 0) fail<IoError>(path, "cannot open folder: {}", std::strerror(errno));
}

Directory::~Directory() {
    if (mFd >= 0) ::close(mFd);
}

InputFile::InputFile(const fs::path& path) : mPath(path) {
    openAt(AT_FDCWD, path.c_str());
}

InputFile::InputFile(const Directory& dir, const fs::path& relative)
    : mPath(dir.path() / relative) {
    openAt(dir.fd(), relative.c_str());
}

void InputFile::openAt(int dirFd, const char* name) {
    const fs::path& path = mPath;
    // O_NONBLOCK: opening a FIFO for reading would otherwise block until a writer comes; the
    // fstat below then refuses it. Regular files ignore the flag.
    mFd = ::openat(dirFd, name, O_RDONLY | O_CLOEXEC | O_NONBLOCK);
    if (mFd < 0) fail<IoError>(path, "cannot open: {}", std::strerror(errno));
    struct stat st {};
    const bool statted = ::fstat(mFd, &st) == 0;
    const int err = errno;
    if (!statted || !S_ISREG(st.st_mode)) {
        ::close(mFd);
        mFd = -1;
        if (!statted) fail<IoError>(path, "cannot stat: {}", std::strerror(err));
        if (S_ISDIR(st.st_mode)) fail<IoError>(path, "is a directory, expected a file");
        fail<IoError>(path, "not a regular file (a FIFO, socket or device)");
    }
    mSize = uint64_t(st.st_size);
}

InputFile::InputFile(InputFile&& o) noexcept
    : mPath(std::move(o.mPath)), mFd(o.mFd), mSize(o.mSize) {
    o.mFd = -1;
}

InputFile::~InputFile() {
    if (mFd >= 0) ::close(mFd);
}

void InputFile::readAt(uint64_t offset, std::span<std::byte> dst) const {
    size_t done = 0;
    while (done < dst.size()) {
        const ssize_t n = ::pread(mFd, dst.data() + done, dst.size() - done, off_t(offset + done));
        if (n < 0) {
            if (errno == EINTR) continue;
            fail<IoError>(mPath, "read error at byte {}: {}", offset + done, std::strerror(errno));
        }
        if (n == 0)
            fail<FormatError>(mPath, "truncated: needed {} bytes at offset {}, file has {}",
                              dst.size(), offset, mSize);
        done += size_t(n);
    }
}

bool InputFile::mayHoldData(uint64_t begin, uint64_t end) const {
    if (begin >= end || begin >= mSize) return false;
#if defined(SEEK_DATA)
    // lseek moves the descriptor's offset, which pread (readAt) neither uses nor changes.
    const off_t at = ::lseek(mFd, off_t(begin), SEEK_DATA);
    if (at < 0) return errno != ENXIO;  // ENXIO: only a hole after begin
    return uint64_t(at) < end;
#else
    return true;
#endif
}

std::vector<std::byte> readFile(const fs::path& path) {
    InputFile f(path);
    std::vector<std::byte> data(f.size());
    f.readAt(0, data);
    return data;
}

std::string readTextFile(const fs::path& path) {
    auto bytes = readFile(path);
    return std::string(reinterpret_cast<const char*>(bytes.data()), bytes.size());
}

void writeFileAtomic(const fs::path& path, std::span<const std::byte> data) {
    const fs::path tmp = path.string() + ".tmp-" + std::to_string(::getpid());
    const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
    if (fd < 0) fail<IoError>(path, "cannot create: {}", std::strerror(errno));
    size_t done = 0;
    while (done < data.size()) {
        const ssize_t n = ::write(fd, data.data() + done, data.size() - done);
        if (n < 0) {
            if (errno == EINTR) continue;
            const int err = errno;
            ::close(fd);
            ::unlink(tmp.c_str());
            fail<IoError>(path, "write failed: {}", std::strerror(err));
        }
        done += size_t(n);
    }
    if (::close(fd) != 0) {
        ::unlink(tmp.c_str());
        fail<IoError>(path, "write failed: {}", std::strerror(errno));
    }
    if (::rename(tmp.c_str(), path.c_str()) != 0) {
        const int err = errno;
        ::unlink(tmp.c_str());
        fail<IoError>(path, "cannot rename into place: {}", std::strerror(err));
    }
}

void writeFileAtomic(const fs::path& path, const std::string& text) {
    writeFileAtomic(path, std::as_bytes(std::span(text.data(), text.size())));
}

}  // namespace voxwall
