#include "voxwall/store/VolumeStore.h"

#if defined(__linux__)
#include <sys/mman.h>
#endif

#include <atomic>
#include <cstring>
#include <limits>
#include <list>
#include <mutex>
#include <type_traits>
#include <unordered_map>

#include "voxwall/core/Error.h"
#include "voxwall/core/FileUtil.h"
#include "voxwall/core/ThreadPool.h"
#include "voxwall/store/BrickFile.h"

namespace voxwall::store {

namespace fs = std::filesystem;

namespace {

// A box of tens of megabytes is written brick by brick in rows far apart, then zero-filled and
// faulted in page by page: transparent huge pages (where the kernel has them on request) make
// that 512 times fewer faults. Advice only: nothing changes where it is not honoured.
void adviseHugePages(void* data, size_t bytes) {
#if defined(__linux__) && defined(MADV_HUGEPAGE)
    constexpr uintptr_t kHuge = uintptr_t{2} << 20;
    if (bytes < 4 * kHuge) return;
    const uintptr_t lo = (reinterpret_cast<uintptr_t>(data) + kHuge - 1) & ~(kHuge - 1);
    const uintptr_t hi = (reinterpret_cast<uintptr_t>(data) + bytes) & ~(kHuge - 1);
    if (hi > lo) ::madvise(reinterpret_cast<void*>(lo), hi - lo, MADV_HUGEPAGE);
#else
    (void)data;
    (void)bytes;
#endif
}

template <class T, class C>
void copyOut(const C* brick, Vec3i brickDims, Vec3i brickOrigin, const Box3i& region,
             LevelVolume& out) {
    copyBrickRegion(brick, brickDims, brickOrigin, region, reinterpret_cast<T*>(out.data.data()),
                    out.box, int32_t(std::numeric_limits<T>::max()), out.channels);
}

}  // namespace

/// The files a sharded store reads its bricks from (shards, level files), kept open: a brick's
/// read is then one pread, not openat, fstat, pread and close (four calls a brick; a level read
/// of a large store makes hundreds of thousands). The kOpen most recently used stay open: a box's
/// bricks come shard by shard (BrickIndex::touching), and a process that holds many stores holds
/// at most kOpen descriptors for each. A file stays as it was opened: a store replaced at its
/// path while this one reads is never mixed into it (as the folder, see mStoreDir).
class VolumeStore::OpenFiles {
  public:
    static constexpr size_t kOpen = 16;

    std::shared_ptr<const InputFile> get(const Directory& dir, const fs::path& relative) {
        const std::string key = relative.native();
        {
            const std::lock_guard lock(mMutex);
            if (auto f = find(key)) return f;
        }
        auto opened = std::make_shared<const InputFile>(dir, relative);  // not under the lock
        const std::lock_guard lock(mMutex);
        if (auto f = find(key)) return f;  // another thread opened it meanwhile
        ++mOpened;
        mRecent.emplace_front(key, opened);
        if (mRecent.size() > kOpen) mRecent.pop_back();
        return opened;
    }
    uint64_t opened() const {
        const std::lock_guard lock(mMutex);
        return mOpened;
    }
    void countOne() {
        const std::lock_guard lock(mMutex);
        ++mOpened;
    }

  private:
    /// The open file of `key`, moved to the front; null if none. Under mMutex.
    std::shared_ptr<const InputFile> find(const std::string& key) {
        for (auto it = mRecent.begin(); it != mRecent.end(); ++it)
            if (it->first == key) {
                mRecent.splice(mRecent.begin(), mRecent, it);
                return mRecent.front().second;
            }
        return nullptr;
    }

    mutable std::mutex mMutex;
    std::list<std::pair<std::string, std::shared_ptr<const InputFile>>> mRecent;  ///< newest first
    uint64_t mOpened = 0;
};

VolumeStore::VolumeStore(fs::path dir)
    : mDir(std::move(dir)),
      mStoreDir(openStoreDir(mDir)),
      mOpenFiles(std::make_shared<OpenFiles>()) {
    mManifest = std::make_shared<const Manifest>(Manifest::load(*mStoreDir));
    mManifestBytes = InputFile(*mStoreDir, kManifestName).size();
    mIndex = std::make_shared<const BrickIndex>(*mManifest, mStoreDir);
    // What readBox allocates for, shown by a real file: a sharded store's first brick of its
    // first shard (that shard's index is read for it).
    if (mManifest->layout == BrickLayout::Files) {
        mManifest->checkFirstBrick(*mStoreDir);
    } else if (mIndex->groupCount() > 0) {
        const BrickRecord& b = mIndex->groupBricks(0).front();
        mManifest->checkBrick(*mStoreDir, b, mIndex->fileOf(b), mIndex->fileBytesOf(b));
    }
}

std::shared_ptr<const InputFile> VolumeStore::brickInput(const fs::path& relative) const {
    if (mManifest->layout == BrickLayout::Shards) return mOpenFiles->get(*mStoreDir, relative);
    mOpenFiles->countOne();
    return std::make_shared<const InputFile>(*mStoreDir, relative);
}

uint64_t VolumeStore::filesOpened() const {
    return mOpenFiles->opened();
}

VolumeStore::BrickPrefix VolumeStore::readPrefix(const BrickRecord& brick, int level,
                                                 ReadStats* stats) const {
    BrickPrefix p;
    p.file = brickFile(brick);
    p.header = readPrefixInto(brick, level, p.file, p.bytes, stats);
    return p;
}

BrickHeader VolumeStore::readPrefixInto(const BrickRecord& brick, int level, const fs::path& file,
                                        std::vector<std::byte>& bytes, ReadStats* stats) const {
    const Manifest& m = *mManifest;
    if (level < 0 || level > m.levels)
        throw ValueError(
            fmt::format("level {} is not in the store (levels 0..{})", level, m.levels));
    const auto input = brickInput(mIndex->fileOf(brick));
    const InputFile& in = *input;
    const uint64_t want = brick.prefixBytes[size_t(level)];
    if (in.size() != mIndex->fileBytesOf(brick))
        fail<FormatError>(file, "{} file is {} bytes, the {} says {} (truncated or replaced?)",
                          m.layout == BrickLayout::Shards ? "shard" : "brick", in.size(),
                          m.layout == BrickLayout::Shards ? "shard table" : "manifest",
                          mIndex->fileBytesOf(brick));
    if (bytes.size() < want) bytes.resize(want);
    const std::span<std::byte> prefix(bytes.data(), want);
    in.readAt(brick.offset, prefix);
    BrickHeader header = parseBrickHeader(prefix, file);
    const std::string differs = m.headerDisagreement(header, brick, level);
    if (!differs.empty())
        fail<FormatError>(file, "{}brick header disagrees with the manifest: {}",
                          m.layout == BrickLayout::Shards ? "brick '" + brick.path + "': " : "",
                          differs);
    if (stats) {
        stats->bytesRead += want;
        stats->bricksRead += 1;
    }
    return header;
}

template <class C>
std::vector<C> VolumeStore::decodeBrickAt(const BrickRecord& brick, int level,
                                          ReadStats* stats) const {
    const BrickPrefix p = readPrefix(brick, level, stats);
    return decodeBrick<C>(p.bytes, p.header, level, mManifest->sampleType, p.file);
}

std::vector<int32_t> VolumeStore::readBrick(const BrickRecord& brick, int level,
                                            ReadStats* stats) const {
    if (mManifest->channelCount() > 1) {
        // Interleaved samples, colour transform undone (decodeBrick is one stored channel).
        const Vec3i d = ceilDiv(mManifest->brickSize, int64_t{1} << level);
        const size_t n = size_t(d.product()) * size_t(mManifest->channelCount());
        if (mManifest->sampleType == SampleType::UInt8) {
            std::vector<uint8_t> v(n);
            decodeSamplesAt<uint8_t>(brick, level, v.data(), d.x, d.x * d.y, stats);
            return {v.begin(), v.end()};
        }
        std::vector<uint16_t> v(n);
        decodeSamplesAt<uint16_t>(brick, level, v.data(), d.x, d.x * d.y, stats);
        return {v.begin(), v.end()};
    }
    if (mManifest->sampleType == SampleType::UInt8) {
        const auto v = decodeBrickAt<int16_t>(brick, level, stats);
        return {v.begin(), v.end()};
    }
    return decodeBrickAt<int32_t>(brick, level, stats);
}

template <class T>
void VolumeStore::decodeSamplesAt(const BrickRecord& brick, int level, T* out, int64_t rowStride,
                                  int64_t planeStride, ReadStats* stats) const {
    // The prefix goes to per-thread scratch that only grows: no allocation or zero-fill per brick.
    thread_local std::vector<std::byte> bytes;
    const fs::path file = brickFile(brick);
    const BrickHeader header = readPrefixInto(brick, level, file, bytes, stats);
    decodeBrickSamples<T>(
        std::span<const std::byte>(bytes.data(), brick.prefixBytes[size_t(level)]), header, level,
        mManifest->sampleType, file, out, rowStride, planeStride);
}

template <class T>
void VolumeStore::decodeOut(const BrickRecord& brick, int level, Vec3i brickDims, Vec3i origin,
                            const Box3i& region, LevelVolume& out, ReadStats* stats) const {
    const Vec3i od = out.box.size();
    const int64_t nch = out.channels;
    T* base = reinterpret_cast<T*>(out.data.data());
    if (region == Box3i{origin, origin + brickDims}) {
        // The common case, a brick wholly inside the box: its last inverse step writes the output.
        T* at =
            base + (((region.lo.z - out.box.lo.z) * od.y + (region.lo.y - out.box.lo.y)) * od.x +
                    (region.lo.x - out.box.lo.x)) *
                       nch;
        decodeSamplesAt<T>(brick, level, at, od.x, od.x * od.y, stats);
        return;
    }
    // A brick cut by the box (or padded at the volume's far edge): decode whole, copy its part.
    thread_local std::vector<T> scratch;
    const size_t brickSamples = size_t(brickDims.product()) * size_t(nch);
    if (scratch.size() < brickSamples) scratch.resize(brickSamples);
    decodeSamplesAt<T>(brick, level, scratch.data(), brickDims.x, brickDims.x * brickDims.y, stats);
    const int64_t w = region.hi.x - region.lo.x;
    for (int64_t z = region.lo.z; z < region.hi.z; ++z)
        for (int64_t y = region.lo.y; y < region.hi.y; ++y)
            std::memcpy(
                base + (((z - out.box.lo.z) * od.y + (y - out.box.lo.y)) * od.x +
                        (region.lo.x - out.box.lo.x)) *
                           nch,
                scratch.data() + (((z - origin.z) * brickDims.y + (y - origin.y)) * brickDims.x +
                                  (region.lo.x - origin.x)) *
                                     nch,
                size_t(w * nch) * sizeof(T));
}

template <class T>
BrickCache::Samples VolumeStore::cachedSamples(const BrickRecord& brick, int level,
                                               ReadStats* stats) const {
    if (auto hit = mCache->find(brick.path, level)) {
        if (stats) stats->cacheHits += 1;
        return hit;
    }
    const Vec3i d = ceilDiv(mManifest->brickSize, int64_t{1} << level);
    auto samples = std::make_shared<std::vector<std::byte>>(
        size_t(d.product()) * size_t(mManifest->channelCount()) * sizeof(T));
    decodeSamplesAt<T>(brick, level, reinterpret_cast<T*>(samples->data()), d.x, d.x * d.y, stats);
    if (stats) stats->cacheMisses += 1;
    mCache->insert(brick.path, level, samples);
    return samples;
}

void VolumeStore::prefetch(int level, const Box3i& box0, ReadStats* stats) const {
    if (!mCache || level < 0 || level > mManifest->levels) return;
    const auto touched = bricksTouching(box0);
    std::mutex statsMutex;
    ThreadPool::shared().parallelFor(touched.size(), [&](size_t i) {
        if (mCache->contains(touched[i]->path, level)) return;
        ReadStats local;
        if (mManifest->sampleType == SampleType::UInt8)
            cachedSamples<uint8_t>(*touched[i], level, &local);
        else
            cachedSamples<uint16_t>(*touched[i], level, &local);
        if (stats) {
            std::lock_guard lock(statsMutex);
            stats->bytesRead += local.bytesRead;
            stats->bricksRead += local.bricksRead;
            stats->cacheMisses += local.cacheMisses;
        }
    });
}

template <class T>
void VolumeStore::readUpper(LevelVolume& out, ReadStats* stats, unsigned threads) const {
    const Manifest& m = *mManifest;
    const int level = out.level;
    std::vector<const UpperBrick*> touched;
    for (const auto& b : mIndex->upperBricks(level))
        if (!intersect(b.box, out.box).empty()) touched.push_back(&b);
    const int64_t nch = m.channelCount();
    const Vec3i od = out.box.size();
    T* base = reinterpret_cast<T*>(out.data.data());
    std::mutex statsMutex;
    auto work = [&](size_t i) {
        const UpperBrick& b = *touched[i];
        const auto input = brickInput(mIndex->upperFileOf(level, b));
        const InputFile& in = *input;
        const fs::path& file = in.path();
        if (in.size() != mIndex->upperFileBytesOf(level, b))
            fail<FormatError>(
                file, "{} file is {} bytes, the manifest says {} (truncated or replaced?)",
                m.upperPacked() ? "level" : "brick", in.size(), mIndex->upperFileBytesOf(level, b));
        std::vector<std::byte> bytes(size_t(b.bytes));  // bounded by the index's checks
        in.readAt(b.offset, bytes);
        const BrickHeader h = parseBrickHeader(bytes, file);
        const Vec3i d = b.box.size();
        if (h.dims != d || h.levels != 0 || h.sampleBytes != int(sampleBytes(m.sampleType)) ||
            h.channels != m.channelCount() || h.rct || h.prefixBytes(0) != b.bytes)
            fail<FormatError>(file, "brick header disagrees with the manifest");
        std::vector<T> samples(size_t(d.product()) * size_t(nch));
        decodeBrickSamples<T>(bytes, h, 0, m.sampleType, file, samples.data(), d.x, d.x * d.y);
        const Box3i region = intersect(b.box, out.box);
        const int64_t w = (region.hi.x - region.lo.x) * nch;
        for (int64_t z = region.lo.z; z < region.hi.z; ++z)
            for (int64_t y = region.lo.y; y < region.hi.y; ++y)
                std::memcpy(base + (((z - out.box.lo.z) * od.y + (y - out.box.lo.y)) * od.x +
                                    (region.lo.x - out.box.lo.x)) *
                                       nch,
                            samples.data() + (((z - b.box.lo.z) * d.y + (y - b.box.lo.y)) * d.x +
                                              (region.lo.x - b.box.lo.x)) *
                                                 nch,
                            size_t(w) * sizeof(T));
        if (stats) {
            std::lock_guard lock(statsMutex);
            stats->bytesRead += b.bytes;
            stats->bricksRead += 1;
        }
    };
    if (threads == 1 || touched.size() <= 1)
        for (size_t i = 0; i < touched.size(); ++i) work(i);
    else
        ThreadPool::shared().parallelFor(touched.size(), work);
}

LevelVolume VolumeStore::readBox(int level, const Box3i& box0In, ReadStats* stats,
                                 unsigned threads) const {
    const Manifest& m = *mManifest;
    if (level < 0 || level > m.maxLevel())
        throw ValueError(fmt::format("{}: level {} is not in the store (levels 0..{})",
                                     mDir.string(), level, m.maxLevel()));
    const Box3i box0 = intersect(box0In, m.volumeBox());
    LevelVolume out;
    out.level = level;
    out.sampleType = m.sampleType;
    out.channels = m.channelCount();
    out.box = intersect(toLevel(box0, level), {{0, 0, 0}, m.levelDims(level)});
    if (box0.empty()) {
        out.box = {};
        return out;
    }
    const size_t outBytes = size_t(out.box.volume()) * size_t(m.voxelBytes());
    out.data.reserve(outBytes);
    adviseHugePages(out.data.data(), outBytes);
    out.data.assign(outBytes, std::byte{0});
    if (m.isUpperLevel(level)) {
        if (m.sampleType == SampleType::UInt8)
            readUpper<uint8_t>(out, stats, threads);
        else
            readUpper<uint16_t>(out, stats, threads);
        return out;
    }

    uint64_t empty = 0;
    const std::vector<const BrickRecord*> touched = bricksTouching(box0, &empty);

    const int64_t s = int64_t{1} << level;
    const Vec3i brickDims = ceilDiv(m.brickSize, s);
    std::mutex statsMutex;
    auto work = [&](size_t i) {
        const BrickRecord& b = *touched[i];
        ReadStats local;
        const Vec3i origin{b.index.x * brickDims.x, b.index.y * brickDims.y,
                           b.index.z * brickDims.z};
        const Box3i region = intersect(out.box, {origin, origin + brickDims});
        const bool u8 = m.sampleType == SampleType::UInt8;
        if (mCache) {
            const auto samples = u8 ? cachedSamples<uint8_t>(b, level, &local)
                                    : cachedSamples<uint16_t>(b, level, &local);
            if (u8)
                copyOut<uint8_t>(reinterpret_cast<const uint8_t*>(samples->data()), brickDims,
                                 origin, region, out);
            else
                copyOut<uint16_t>(reinterpret_cast<const uint16_t*>(samples->data()), brickDims,
                                  origin, region, out);
        } else if (u8) {
            decodeOut<uint8_t>(b, level, brickDims, origin, region, out, &local);
        } else {
            decodeOut<uint16_t>(b, level, brickDims, origin, region, out, &local);
        }
        if (stats) {
            std::lock_guard lock(statsMutex);
            *stats += local;  // local.bricksEmpty stays 0: empty bricks are counted below
        }
    };
    if (threads == 1 || touched.size() <= 1) {
        for (size_t i = 0; i < touched.size(); ++i) work(i);
    } else if (threads == 0 || threads >= touched.size()) {
        ThreadPool::shared().parallelFor(touched.size(), work);
    } else {
        // `threads` tasks, each a stride of the bricks: at most that many read at once (the
        // shared pool has one thread per core; --load-threads 3 means 3, not all of them).
        ThreadPool::shared().parallelFor(threads, [&](size_t t) {
            for (size_t i = t; i < touched.size(); i += threads) work(i);
        });
    }
    if (stats) stats->bricksEmpty += empty;
    return out;
}

}  // namespace voxwall::store
