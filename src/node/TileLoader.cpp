// TileLoader.cpp — the worker: cache-or-progressive per tile and level, then the idle prefetch.
#include "voxwall/node/TileLoader.h"

#include <algorithm>
#include <cstring>

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include "voxwall/core/Error.h"
#include "voxwall/core/Stopwatch.h"
#include "voxwall/store/LevelReader.h"

namespace voxwall::node {

Box3i TileLoader::levelBox(const store::Manifest& m, const Box3i& box0, int level) {
    return store::levelBox(m, box0, level);
}

store::LevelVolume TileLoader::crop(const store::LevelVolume& v, const Box3i& b) {
    VOXWALL_CHECK(v.box.contains(b));
    if (b == v.box) return v;
    store::LevelVolume out;
    out.level = v.level;
    out.box = b;
    out.sampleType = v.sampleType;
    out.channels = v.channels;
    const size_t sb = sampleBytes(v.sampleType) * size_t(v.channels);  // bytes per voxel
    out.data.resize(size_t(b.volume()) * sb);
    const Vec3i vd = v.box.size(), od = b.size();
    const size_t rowBytes = size_t(od.x) * sb;
    for (int64_t z = 0; z < od.z; ++z)
        for (int64_t y = 0; y < od.y; ++y) {
            const int64_t sz = z + b.lo.z - v.box.lo.z, sy = y + b.lo.y - v.box.lo.y,
                          sx = b.lo.x - v.box.lo.x;
            std::memcpy(&out.data[size_t((z * od.y + y) * od.x) * sb],
                        &v.data[size_t((sz * vd.y + sy) * vd.x + sx) * sb], rowBytes);
        }
    return out;
}

TileLoader::TileLoader(const store::VolumeStore& store, std::shared_ptr<store::BrickCache> cache,
                       bool prefetch, unsigned threads)
    : mStore(store), mPrefetch(prefetch), mThreads(threads) {
    mStore.setCache(std::move(cache));  // before the thread that reads it starts
    mThread = std::thread([this] { run(); });
}

TileLoader::~TileLoader() {
    {
        std::lock_guard lock(mMutex);
        mQuit = true;
        ++mGeneration;
    }
    mCv.notify_all();
    mThread.join();
}

uint64_t TileLoader::start(std::vector<TileRequest> tiles, int startLevel) {
    uint64_t g;
    {
        std::lock_guard lock(mMutex);
        g = ++mGeneration;
        mJobTiles = std::move(tiles);
        mJobStart = startLevel;
        mHasJob = true;
        mReady.clear();
    }
    mCv.notify_all();
    return g;
}

void TileLoader::cancel() {
    {
        std::lock_guard lock(mMutex);
        ++mGeneration;
        mHasJob = false;
        mReady.clear();
    }
    mCv.notify_all();
}

std::optional<LevelBatch> TileLoader::take() {
    std::optional<LevelBatch> b;
    {
        std::lock_guard lock(mMutex);
        while (!mReady.empty() && mReady.front().generation != mGeneration.load())
            mReady.pop_front();
        if (!mReady.empty()) {
            b = std::move(mReady.front());
            mReady.pop_front();
        }
    }
    if (b) mCv.notify_all();
    return b;
}

LevelBatch TileLoader::wait() {
    std::unique_lock lock(mMutex);
    for (;;) {
        while (!mReady.empty() && mReady.front().generation != mGeneration.load())
            mReady.pop_front();
        if (!mReady.empty()) {
            LevelBatch b = std::move(mReady.front());
            mReady.pop_front();
            lock.unlock();
            mCv.notify_all();  // the worker goes on with the next level
            return b;
        }
        if (mError) {
            std::exception_ptr e;
            std::swap(e, mError);
            std::rethrow_exception(e);
        }
        mCv.wait(lock);
    }
}

std::optional<PrefetchReport> TileLoader::takePrefetchReport() {
    std::lock_guard lock(mMutex);
    std::optional<PrefetchReport> r;
    std::swap(r, mPrefetchReport);
    return r;
}

void TileLoader::rethrow() {
    std::exception_ptr e;
    {
        std::lock_guard lock(mMutex);
        std::swap(e, mError);
    }
    if (e) std::rethrow_exception(e);
}

void TileLoader::run() {
    for (;;) {
        std::vector<TileState> tiles;
        int startLevel;
        uint64_t generation;
        {
            std::unique_lock lock(mMutex);
            mCv.wait(lock, [&] { return mQuit || mHasJob; });
            if (mQuit) return;
            mHasJob = false;
            generation = mGeneration.load();
            for (auto& r : mJobTiles) tiles.emplace_back().request = r;
            startLevel = mJobStart;
        }
        try {
            mState = State::Loading;
            refine(tiles, startLevel, generation);
            if (mPrefetch && mStore.cache() && !cancelled(generation)) {
                mState = State::Prefetching;
                prefetch(tiles, startLevel, generation);
            }
        } catch (...) {
            std::lock_guard lock(mMutex);
            mError = std::current_exception();
            mCv.notify_all();
        }
        mState = State::Idle;
    }
}

int TileLoader::cacheBricks(const store::LevelVolume& v, const Box3i& box0) {
    const auto& cache = mStore.cache();
    if (!cache) return 0;
    const auto& m = mStore.manifest();
    const int k = v.level;
    if (m.isUpperLevel(k)) return 0;  // not bricks of the octree: never cached
    const Vec3i bd = ceilDiv(m.brickSize, int64_t{1} << k);
    // Bytes per voxel: a cache entry holds every channel, interleaved (BrickCache.h).
    const size_t sb = sampleBytes(v.sampleType) * size_t(v.channels);
    const Vec3i vd = v.box.size();
    int inserted = 0;
    for (const auto* b : mStore.bricksTouching(box0)) {
        if (cache->contains(b->path, k)) continue;
        const Vec3i origin{b->index.x * bd.x, b->index.y * bd.y, b->index.z * bd.z};
        const Box3i region = intersect({origin, origin + bd}, v.box);
        // Only whole bricks (box0 is brick-aligned, so all of them): the entry is the brick's
        // padded extent at level k; the padding past the volume's edge is never read.
        if (region != intersect({origin, origin + bd}, {{0, 0, 0}, m.levelDims(k)})) continue;
        auto samples =
            std::make_shared<std::vector<std::byte>>(size_t(bd.product()) * sb, std::byte{0});
        const Vec3i rd = region.size();
        for (int64_t z = 0; z < rd.z; ++z)
            for (int64_t y = 0; y < rd.y; ++y) {
                const int64_t vz = region.lo.z + z - v.box.lo.z, vy = region.lo.y + y - v.box.lo.y,
                              vx = region.lo.x - v.box.lo.x;
                const int64_t bz = region.lo.z + z - origin.z, by = region.lo.y + y - origin.y,
                              bx = region.lo.x - origin.x;
                std::memcpy(&(*samples)[size_t((bz * bd.y + by) * bd.x + bx) * sb],
                            &v.data[size_t((vz * vd.y + vy) * vd.x + vx) * sb], size_t(rd.x) * sb);
            }
        cache->insert(b->path, k, std::move(samples));
        ++inserted;
    }
    return inserted;
}

bool TileLoader::allCached(const Box3i& box0, int level) const {
    const auto& cache = mStore.cache();
    if (!cache || mStore.manifest().isUpperLevel(level)) return false;
    for (const auto* b : mStore.bricksTouching(box0))
        if (!cache->contains(b->path, level)) return false;
    return true;
}

void TileLoader::refine(std::vector<TileState>& tiles, int startLevel, uint64_t generation) {
    if (tiles.empty()) return;
    const auto& m = mStore.manifest();
    const Vec3i dims = m.dims;
    int finest = startLevel;
    for (const auto& t : tiles) finest = std::min(finest, t.request.budgetLevel);
    for (int target = startLevel; target >= finest; --target) {
        LevelBatch batch;
        batch.generation = generation;
        batch.level = target;
        const Stopwatch batchTime;
        for (auto& t : tiles) {
            if (cancelled(generation)) return;
            const int k = std::max(target, t.request.budgetLevel);
            if (k == t.produced || t.broken) {
                batch.tileLevels.push_back(t.shown);
                batch.tiles.emplace_back(std::nullopt);
                batch.tileMs.push_back(0);
                batch.tileWarnings.emplace_back();
                continue;
            }
            const Stopwatch tileTime;
            const size_t warningsBefore = batch.warnings.size();
            const Box3i box = store::widenBox(t.request.box, k, dims);
            store::ReadStats stats;
            try {
                if (allCached(box, k)) {
                    batch.tiles.emplace_back(mStore.readBox(k, box, &stats, mThreads));
                    ++batch.fromCache;
                } else {
                    if (!t.progressive || t.progressive->level() < k) {
                        // Widened at the tile's first level, which covers every finer widening,
                        // and grown to whole bricks so that every level it decodes can go into
                        // the cache.
                        const int first = std::max(startLevel, t.request.budgetLevel);
                        t.progressiveBox = store::widenBox(t.request.box, first, dims);
                        for (const auto* b : mStore.bricksTouching(t.progressiveBox))
                            t.progressiveBox = unite(t.progressiveBox, b->box);
                        t.progressive.emplace(mStore, t.progressiveBox, k, &stats);
                    } else {
                        t.progressive->refineTo(k, &stats);
                    }
                    batch.cachedBricks += cacheBricks(t.progressive->volume(), t.progressiveBox);
                    batch.tiles.emplace_back(crop(t.progressive->volume(), levelBox(m, box, k)));
                    ++batch.progressive;
                }
            } catch (const FormatError& e) {
                // A corrupt or truncated brick: the first coarser level that reads (a shorter
                // prefix of every file), as the renderer does; this tile refines no further.
                batch.warnings.push_back(fmt::format("tile ({},{}) level {}: {}", t.request.col,
                                                     t.request.row, k, e.what()));
                t.progressive.reset();
                t.broken = true;
                auto read = store::readLevelOrCoarser(mStore, k, box, {.threads = mThreads});
                batch.warnings.insert(batch.warnings.end(), read.warnings.begin(),
                                      read.warnings.end());
                stats += read.stats;
                batch.tiles.emplace_back(std::move(read.volume));
            }
            t.shown = batch.tiles.back()->level;
            batch.tileLevels.push_back(t.shown);
            batch.tileMs.push_back(tileTime.ms());
            batch.tileWarnings.emplace_back(batch.warnings.begin() + std::ptrdiff_t(warningsBefore),
                                            batch.warnings.end());
            batch.stats += stats;
            t.produced = k;
        }
        batch.loadMs = batchTime.ms();
        std::unique_lock lock(mMutex);
        if (cancelled(generation)) return;
        mReady.push_back(std::move(batch));
        mCv.notify_all();  // a caller in wait()
        // One level ahead of the screen at most: the next level's detail, not the whole pyramid.
        mCv.wait(lock, [&] { return mQuit || cancelled(generation) || mReady.empty(); });
        if (mQuit || cancelled(generation)) return;
    }
}

void TileLoader::prefetch(const std::vector<TileState>& tiles, int startLevel,
                          uint64_t generation) {
    const auto& m = mStore.manifest();
    const auto& cache = mStore.cache();
    PrefetchReport report;
    report.generation = generation;
    const uint64_t evictions0 = cache->stats().evictions;
    const Stopwatch prefetchTime;
    auto fetch = [&](const Box3i& box0, int k) {
        // Levels above the bricks are small and read whole: nothing of them is cached.
        if (cancelled(generation) || report.cacheFull || m.isUpperLevel(k)) return;
        // Bytes the missing bricks will take: stop rather than evict what the wall shows.
        const Vec3i bd = ceilDiv(m.brickSize, int64_t{1} << k);
        uint64_t missing = 0;
        for (const auto* b : mStore.bricksTouching(box0))
            if (!cache->contains(b->path, k)) ++missing;
        if (missing == 0) return;
        const uint64_t need = missing * uint64_t(bd.product()) * m.voxelBytes();
        if (cache->stats().bytesCached + need > cache->byteLimit()) {
            report.cacheFull = true;
            return;
        }
        store::ReadStats s;
        mStore.prefetch(k, box0, &s);
        report.stats += s;
        ++report.boxes;
    };
    // First what the wall shows now (the same view again is free), then the hull.
    for (const auto& t : tiles)
        for (int k = t.request.budgetLevel; k <= std::max(startLevel, t.request.budgetLevel); ++k)
            fetch(store::widenBox(t.request.box, k, m.dims), k);
    for (const auto& t : tiles) {
        // The ring of bricks around those the tile reads (its box widened by a voxel already
        // reaches into the neighbouring bricks).
        for (int k = t.request.budgetLevel; k <= std::max(startLevel, t.request.budgetLevel); ++k) {
            const Box3i w = store::widenBox(t.request.box, k, m.dims);
            fetch(intersect(Box3i{w.lo - m.brickSize, w.hi + m.brickSize}, m.volumeBox()), k);
        }
    }
    report.ms = prefetchTime.ms();
    report.evictions = cache->stats().evictions - evictions0;
    report.cancelled = cancelled(generation);
    // Reported even when cancelled: what it read was read.
    std::lock_guard lock(mMutex);
    mPrefetchReport = report;
}

}  // namespace voxwall::node
