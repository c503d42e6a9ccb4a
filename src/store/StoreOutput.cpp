#include "voxwall/store/StoreOutput.h"

#include <fcntl.h>
#include <spdlog/spdlog.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <string>

#include <nlohmann/json.hpp>

#include "voxwall/core/Error.h"
#include "voxwall/core/FileUtil.h"
#include "voxwall/core/JsonFile.h"
#include "voxwall/store/Manifest.h"

namespace voxwall::store {

namespace fs = std::filesystem;

namespace {

bool isTemporaryOf(const std::string& name, const std::string& base) {
    return name.size() > base.size() + 5 && name.compare(0, base.size() + 5, base + ".tmp-") == 0;
}

// A brick file (.vxb), a shard (.vxs) or the shard table (.vxi), or a temporary name of one.
bool isBrickFileName(const std::string& name) {
    for (const char* ext : {".vxb", ".vxs", ".vxi"}) {
        const auto dot = name.find(ext);
        if (dot != std::string::npos && dot > 0 &&
            (dot + 4 == name.size() || isTemporaryOf(name, name.substr(0, dot + 4))))
            return true;
    }
    return false;
}

// Deletes a store's own files in `dir` (the manifest first, so it stops reading as complete at
// once), never anything else; the marker is the lock holder's to delete.
void removeStoreFiles(const fs::path& dir) {
    std::error_code ec;
    fs::remove(dir / kManifestName, ec);
    for (const auto& e : fs::directory_iterator(dir, ec)) {
        const std::string name = e.path().filename().string();
        if (isTemporaryOf(name, kManifestName) &&
            e.symlink_status().type() == fs::file_type::regular)
            fs::remove(e.path(), ec);
    }
    const fs::path bricks = dir / "bricks";
    if (fs::symlink_status(bricks, ec).type() == fs::file_type::directory) {
        for (const auto& e : fs::directory_iterator(bricks, ec))
            if (isBrickFileName(e.path().filename().string()) &&
                e.symlink_status().type() == fs::file_type::regular)
                fs::remove(e.path(), ec);
        fs::remove(bricks, ec);  // only if empty
    }
}

[[noreturn]] void failErrno(const fs::path& where, const char* what, int err) {
    fail<IoError>(where, "{}: {}", what, std::strerror(err));
}

}  // namespace

std::optional<fs::path> firstForeignEntry(const fs::path& dir) {
    std::error_code ec;
    for (const auto& e : fs::directory_iterator(dir, ec)) {
        const std::string name = e.path().filename().string();
        const auto type = e.symlink_status().type();
        if (name == kManifestName || isTemporaryOf(name, kManifestName) || name == kConvertMarker) {
            if (type != fs::file_type::regular) return e.path();
            continue;
        }
        if (name == "bricks" && type == fs::file_type::directory) {
            for (const auto& b : fs::directory_iterator(e.path(), ec))
                if (!isBrickFileName(b.path().filename().string()) ||
                    b.symlink_status().type() != fs::file_type::regular)
                    return b.path();
            continue;
        }
        return e.path();
    }
    if (ec) return dir;  // unreadable: nothing proves it is a store
    return std::nullopt;
}

bool hasStoreManifest(const fs::path& dir) {
    try {
        const auto j = readJsonFile(dir / kManifestName, kJsonManifest);
        return j.is_object() && j.value("format", "") == "voxwall-store";
    } catch (const std::exception&) {
        return false;
    }
}

namespace {

// May `target` be replaced? Only if absent, an empty folder, or a store of only its own files.
void checkReplaceable(const fs::path& target, bool replace) {
    std::error_code ec;
    const auto st = fs::symlink_status(target, ec);
    if (!fs::exists(st)) return;
    if (!replace) fail<IoError>(target, "already exists (use `replace` to replace it)");
    if (!fs::is_directory(st))
        fail<IoError>(target, "exists and is not a folder; not replacing it");
    if (fs::is_empty(target, ec)) return;
    if (!hasStoreManifest(target))
        fail<IoError>(target, "is not a voxwall store (no voxwall {}); not replacing it",
                      kManifestName);
    if (const auto f = firstForeignEntry(target))
        fail<IoError>(target,
                      "holds {}, which is not a store's file; not replacing it (`replace` deletes "
                      "only a store's manifest and bricks)",
                      f->string());
}

}  // namespace

StoreOutput::StoreOutput(fs::path target, bool replace)
    : mTarget(std::move(target)), mReplace(replace) {
    while (!mTarget.has_filename() && mTarget.has_relative_path())  // "out/" is "out"
        mTarget = mTarget.parent_path();
    if (!mTarget.has_filename())
        fail<IoError>(mTarget, "is not a folder a store can be written to");
    mDir = mTarget.string() + ".partial";
    checkReplaceable(mTarget, replace);
    const fs::path marker = mDir / kConvertMarker;
    for (int attempt = 0;; ++attempt) {
        if (::mkdir(mDir.c_str(), 0755) != 0 && errno != EEXIST)
            failErrno(mTarget, "cannot create its .partial folder", errno);
        struct stat ds {};
        if (::lstat(mDir.c_str(), &ds) != 0 || !S_ISDIR(ds.st_mode))
            fail<IoError>(mDir, "exists and is not a folder; not touching it");
        std::error_code ec;
        if (!fs::exists(fs::symlink_status(marker, ec)) && !fs::is_empty(mDir, ec))
            fail<IoError>(mDir,
                          "exists without a {} marker (another convert finishing, or not "
                          "voxwall's); not touching it",
                          kConvertMarker);
        mFd = ::open(marker.c_str(), O_RDWR | O_CREAT | O_CLOEXEC | O_NOFOLLOW | O_NONBLOCK, 0644);
        if (mFd < 0) {
            if (errno == ENOENT && attempt < 3) continue;  // the folder was just renamed away
            failErrno(marker, "cannot create the convert marker", errno);
        }
        struct stat a {
        }, b{};
        if (::fstat(mFd, &a) != 0 || !S_ISREG(a.st_mode)) {
            release();
            fail<IoError>(marker, "is not a regular file; not touching {}", mDir.string());
        }
        if (::flock(mFd, LOCK_EX | LOCK_NB) != 0) {
            const int err = errno;
            release();
            if (err == EWOULDBLOCK)
                fail<IoError>(mTarget, "is being written by another convert ({} is locked)",
                              marker.string());
            failErrno(marker, "cannot lock", err);
        }
        // Locked; but the marker may have been moved away (a finished convert) or replaced
        // between open and flock: the lock counts only on the file still at that path.
        if (::stat(marker.c_str(), &b) == 0 && a.st_ino == b.st_ino && a.st_dev == b.st_dev) break;
        release();
        if (attempt >= 3)
            fail<IoError>(mTarget, "is being written by another convert ({} keeps changing)",
                          mDir.string());
    }
    // The folder is ours. What a killed convert left in it may be deleted, and nothing else.
    if (const auto f = firstForeignEntry(mDir)) {
        release();
        fail<IoError>(mDir, "holds {}, which is not a store's file; not touching it", f->string());
    }
    removeStoreFiles(mDir);
    const std::string note = fmt::format("voxwall convert, pid {}, writing {}\n", ::getpid(),
                                         fs::absolute(mTarget).string());
    if (::ftruncate(mFd, 0) != 0 || ::pwrite(mFd, note.data(), note.size(), 0) < 0)
        spdlog::debug("{}: cannot write the marker: {}", marker.string(), std::strerror(errno));
    std::error_code ec;
    fs::create_directory(mDir / "bricks", ec);
    if (ec) {
        ::unlink(marker.c_str());
        ::rmdir(mDir.c_str());
        release();
        fail<IoError>(mTarget, "cannot create {}: {}", (mDir / "bricks").string(), ec.message());
    }
}

void StoreOutput::release() {
    if (mFd >= 0) ::close(mFd);  // closing releases the lock
    mFd = -1;
}

StoreOutput::~StoreOutput() {
    if (mFd < 0) return;
    removeStoreFiles(mDir);
    ::unlink((mDir / kConvertMarker).c_str());
    ::rmdir(mDir.c_str());  // only if empty
    release();
}

void StoreOutput::commit() {
    VOXWALL_CHECK(mFd >= 0);
    checkReplaceable(mTarget, mReplace);  // again: it may have changed while we converted
    std::error_code ec;
    bool exchanged = false;
    if (!fs::exists(fs::symlink_status(mTarget, ec)) || fs::is_empty(mTarget, ec)) {
        // rename(2) replaces a missing or empty folder in one step.
        if (::rename(mDir.c_str(), mTarget.c_str()) != 0)
            failErrno(mTarget, "cannot move the new store into place", errno);
    } else if (::renameat2(AT_FDCWD, mDir.c_str(), AT_FDCWD, mTarget.c_str(), RENAME_EXCHANGE) ==
               0) {
        exchanged = true;  // the old store is now at mDir
    } else {
        // No RENAME_EXCHANGE on this file system (NFS): move the old store aside first. STORE is
        // missing for a moment (a reader then sees "no such store", never a mix).
        const fs::path aside = mTarget.string() + ".old-" + std::to_string(::getpid());
        if (::rename(mTarget.c_str(), aside.c_str()) != 0)
            failErrno(mTarget, "cannot move the old store aside", errno);
        if (::rename(mDir.c_str(), mTarget.c_str()) != 0) {
            const int err = errno;
            ::rename(aside.c_str(), mTarget.c_str());
            failErrno(mTarget, "cannot move the new store into place", err);
        }
        removeStoreFiles(aside);
        if (::rmdir(aside.c_str()) != 0)
            spdlog::warn("{}: the old store's folder is not empty; left in place", aside.string());
    }
    if (exchanged) {
        removeStoreFiles(mDir);
        ::unlink((mDir / kConvertMarker).c_str());  // a marker the old store still held
        if (::rmdir(mDir.c_str()) != 0)
            spdlog::warn("{}: the old store's folder is not empty; left in place", mDir.string());
    }
    ::unlink((mTarget / kConvertMarker).c_str());
    release();
}

}  // namespace voxwall::store
