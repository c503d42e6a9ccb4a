// voxwall/store/StoreOutput.h — where a convert writes a store, and how it replaces an old one.
//
// A store is written into STORE.partial, a folder next to STORE, and moved into place by one
// rename at the end (rename(2) onto a missing or empty STORE, renameat2(RENAME_EXCHANGE) onto an
// old store, which is then deleted): at every moment, STORE is the old complete store, the new
// complete store, or absent, never a mix. STORE.partial holds a marker file, `.voxwall-convert`,
// on which the writer holds an exclusive flock(2) for its whole run: a second convert into the
// same STORE finds the lock taken and stops with one IoError line; a convert killed with -9 leaves
// an unlocked marker, which proves the folder is a convert's own, so the next convert takes it
// over and deletes what is in it (only a store's own files; anything else stops it).
//
// --force replaces only a folder that proves to be a store: one with a manifest.json whose
// "format" is "voxwall-store" (or an empty folder), and then only if every entry in it is a
// store's own file: manifest.json, bricks/*.vxb, their temporary names, and the marker. Anything
// else in it stops the convert before anything is written. Bricks/*.vxs (shards) and
// bricks/index.vxi (the shard table) are a store's own files too.
#pragma once

#include <filesystem>
#include <optional>

namespace voxwall::store {

inline constexpr const char* kConvertMarker = ".voxwall-convert";

/// The first entry of `dir` that is not a store's own file (see above), or nullopt.
std::optional<std::filesystem::path> firstForeignEntry(const std::filesystem::path& dir);

/// True when dir/manifest.json is a regular file whose JSON says it is a voxwall store.
bool hasStoreManifest(const std::filesystem::path& dir);

class StoreOutput {
  public:
    /// Checks that `target` may be written (absent; or with `replace`, an empty folder or a store
    /// of only its own files), then creates and locks target.partial. IoError naming the folder
    /// otherwise, or if another convert holds the lock.
    StoreOutput(std::filesystem::path target, bool replace);
    /// Unless committed: deletes what was written (the store's own files), the marker and the
    /// folder, and releases the lock.
    ~StoreOutput();
    StoreOutput(const StoreOutput&) = delete;
    StoreOutput& operator=(const StoreOutput&) = delete;

    /// The folder to write into (target.partial).
    const std::filesystem::path& dir() const { return mDir; }
    /// Moves the finished store (its manifest written last) into place in one rename, deletes
    /// the old store's files, and releases the lock.
    void commit();

  private:
    void release();

    std::filesystem::path mTarget, mDir;
    bool mReplace = false;
    int mFd = -1;  ///< the marker, flock-ed exclusively while this object lives
};

}  // namespace voxwall::store
