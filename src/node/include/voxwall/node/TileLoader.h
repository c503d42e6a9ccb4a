// voxwall/node/TileLoader.h — loads tiles' subvolumes level by level on a worker thread, for
// the viewer's window and for every render node of a cluster, so that drawing never waits on a
// read (paper section 5.2).
//
// For target levels start, start-1, ..., finest it produces one LevelBatch: each tile's samples
// at max(target, its budget level), or "unchanged" where that level did not change. A tile's
// level comes from:
// - the BrickCache given to the loader (VolumeStore::readBox) when every brick it touches is
//   cached at that level;
// - otherwise its ProgressiveBox, which reads only the next level's detail chunk of each brick
//   (or, the first time, the coarse prefix of the start level). Its box is grown to whole
//   bricks, and each level it decodes is put into the cache brick by brick (the cache's entry
//   is a brick's padded extent at a level), so the same bricks are never read twice.
// It works at most one level ahead of what the window shows: computing level k-1 while k is on
// screen is the prefetch of the next level's detail. When every level is done, it prefetches
// into the cache, while idle, each tile's own box and a hull one brick wide around it, at every
// level of its refinement, so that a small rotation or pan (or the same view again) is read
// from RAM. Prefetch stops before it would evict (the cache's byte limit), so it never pushes
// out what the wall shows.
//
// A brick that does not decode (corrupt, truncated) makes that tile take the first coarser
// level that does (store::readLevelOrCoarser) and stay there, with a warning in the batch.
//
// Boxes: each tile's planned box is widened by one voxel of the level on each side (as
// the plain render does), so trilinear interpolation at a tile's edge matches its neighbour's.
#pragma once

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "voxwall/core/Vec3.h"
#include "voxwall/store/ProgressiveBox.h"
#include "voxwall/store/VolumeStore.h"

namespace voxwall::node {

struct TileRequest {
    int col = 0, row = 0;
    Box3i box;            ///< the plan's level-0 box
    int budgetLevel = 0;  ///< where this tile stops
};

struct LevelBatch {
    uint64_t generation = 0;
    int level = 0;  ///< the target level
    /// Per request: the samples at max(level, budgetLevel), or nullopt if unchanged.
    std::vector<std::optional<store::LevelVolume>> tiles;
    std::vector<int> tileLevels;        ///< per request: the level it shows after this batch
    std::vector<double> tileMs;         ///< per request: time spent loading it (0: unchanged)
    std::vector<std::string> warnings;  ///< bad bricks and the coarser levels used instead
    std::vector<std::vector<std::string>> tileWarnings;  ///< per request: its part of warnings
    store::ReadStats stats;                              ///< what producing this batch read
    int fromCache = 0, progressive = 0;
    int cachedBricks = 0;  ///< bricks the progressive tiles put into the cache
    double loadMs = 0;
};

struct PrefetchReport {
    uint64_t generation = 0;
    store::ReadStats stats;
    int boxes = 0;           ///< (box, level) pairs prefetched
    bool cacheFull = false;  ///< stopped early: the next box would have evicted
    uint64_t evictions = 0;  ///< cache evictions meanwhile (0 unless the wall read too)
    bool cancelled = false;  ///< an interaction stopped it part way
    double ms = 0;
};

class TileLoader {
  public:
    enum class State { Idle, Loading, Prefetching };

    /// cache: the decoded bricks the loads are served from and refined and prefetched into
    /// (null: none). The loader reads through its own copy of `store` that holds it (sharing the
    /// store's open folder), so the caller's store is never changed: what else reads it (a
    /// node's fallback texture) stays out of the cache. threads: reader threads of a read from
    /// the cache or after a bad brick (0: all cores).
    TileLoader(const store::VolumeStore& store, std::shared_ptr<store::BrickCache> cache,
               bool prefetch = true, unsigned threads = 0);
    ~TileLoader();
    TileLoader(const TileLoader&) = delete;
    TileLoader& operator=(const TileLoader&) = delete;

    /// Drops any work in progress and starts refining `tiles` from startLevel. Returns the new
    /// generation (batches of older ones are never handed out).
    uint64_t start(std::vector<TileRequest> tiles, int startLevel);
    /// Drops any work in progress (an interaction began).
    void cancel();

    /// The next finished level of the current generation, if there is one.
    std::optional<LevelBatch> take();
    /// Waits for the next level of the current generation (rethrows the worker's error). Only
    /// for a level that will come: after start(), one call per level from startLevel down to the
    /// finest budget level.
    LevelBatch wait();
    /// The last finished (or cancelled) prefetch, of any generation, once.
    std::optional<PrefetchReport> takePrefetchReport();
    State state() const { return mState.load(); }
    /// The cache given at construction (null: none).
    const std::shared_ptr<store::BrickCache>& cache() const { return mStore.cache(); }
    /// Worker errors (a corrupt brick, ...) are rethrown here, on the caller's thread.
    void rethrow();

    /// The level-k box of `box` (level-k voxels), clamped to the level's dims.
    static Box3i levelBox(const store::Manifest& m, const Box3i& box0, int level);
    /// The part of v inside levelBox (level-k voxels; must be inside v.box).
    static store::LevelVolume crop(const store::LevelVolume& v, const Box3i& levelBox);

  private:
    struct TileState {
        TileRequest request;
        std::optional<store::ProgressiveBox> progressive;
        Box3i progressiveBox;  ///< its level-0 box (whole bricks)
        int produced = -1;     ///< level last handed out (-1: none)
        int shown = -1;        ///< level of what was handed out (coarser after a bad brick)
        bool broken = false;   ///< a bad brick: kept at the coarser level it got
    };
    void run();
    bool cancelled(uint64_t generation) const { return mGeneration.load() != generation; }
    void refine(std::vector<TileState>& tiles, int startLevel, uint64_t generation);
    void prefetch(const std::vector<TileState>& tiles, int startLevel, uint64_t generation);
    bool allCached(const Box3i& box0, int level) const;
    /// Puts the whole bricks of v (level-0 box box0) into the store's cache; returns how many.
    int cacheBricks(const store::LevelVolume& v, const Box3i& box0);

    store::VolumeStore mStore;  ///< a copy of the caller's, holding the cache
    bool mPrefetch;
    unsigned mThreads;
    mutable std::mutex mMutex;
    std::condition_variable mCv;
    bool mQuit = false;
    bool mHasJob = false;
    std::vector<TileRequest> mJobTiles;
    int mJobStart = 0;
    std::atomic<uint64_t> mGeneration{0};
    std::atomic<State> mState{State::Idle};
    std::deque<LevelBatch> mReady;
    std::optional<PrefetchReport> mPrefetchReport;
    std::exception_ptr mError;
    std::thread mThread;  ///< last: started once everything it uses exists
};

}  // namespace voxwall::node
