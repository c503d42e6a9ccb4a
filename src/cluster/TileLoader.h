// TileLoader.h — a render node's loader thread: tile subvolumes refined level by level.
//
// One thread per node, so that loads never stall the frame loop (the paper's timer keeps
// drawing while the next level streams in). Work comes in generations: a new still view starts
// a new one and the results of the old one are dropped as soon as they arrive. Within a
// generation every tile gets level k before any tile gets level k-1, because the front-end can
// only step once all tiles of all nodes have the next level.
#pragma once

#include <condition_variable>
#include <cstdint>
#include <exception>
#include <map>
#include <mutex>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "voxwall/store/VolumeStore.h"

namespace voxwall::cluster {

struct LoadRequest {
    size_t slot = 0;                     ///< the node's tile slot
    Box3i planBox;                       ///< level-0 box from the plan (unwidened)
    int startLevel = 0, finalLevel = 0;  ///< startLevel >= finalLevel
};

struct LoadedLevel {
    store::LevelVolume volume;  ///< the plan box widened by one voxel of its level
    double loadMs = 0;
    std::vector<std::string> warnings;
};

/// The plan's box widened by one level-k voxel per side, on the level-k grid, clamped to dims
/// (the texture box WallRenderer uses, so tiles join without seams).
Box3i widenForLevel(const Box3i& box, int level, Vec3i dims);

/// The part of v covering the level-k box `box` (which v must contain).
store::LevelVolume cropLevelVolume(const store::LevelVolume& v, const Box3i& box);

class TileLoader {
  public:
    explicit TileLoader(const store::VolumeStore& store);
    ~TileLoader();
    TileLoader(const TileLoader&) = delete;
    TileLoader& operator=(const TileLoader&) = delete;

    /// Drops everything loaded or loading and starts these requests.
    void start(std::vector<LoadRequest> requests);
    void cancel() { start({}); }

    bool has(size_t slot, int level) const;
    /// Waits for (slot, level) of the current generation, removes it and every coarser level of
    /// that slot, and returns it. Rethrows the loader's error.
    LoadedLevel take(size_t slot, int level);
    /// Rethrows an error the loader thread hit (an unreadable store), once.
    void rethrowIfFailed();

  private:
    void run();
    void load(uint64_t generation, std::vector<LoadRequest> requests);
    bool stale(uint64_t generation) const;

    const store::VolumeStore& mStore;
    mutable std::mutex mMutex;
    std::condition_variable mWork, mDone;
    uint64_t mGeneration = 0;
    std::vector<LoadRequest> mPending;
    bool mHasWork = false, mStop = false;
    std::map<std::pair<size_t, int>, LoadedLevel> mResults;
    std::exception_ptr mError;
    std::thread mThread;
};

}  // namespace voxwall::cluster
