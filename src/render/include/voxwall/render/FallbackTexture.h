// voxwall/render/FallbackTexture.h — the paper's resident fallback volume: the whole volume at
// the finest level within a budget, loaded once and shown while the view moves (section 5.2).
// Held by the node's TileBackend (a GL texture, or the samples on the CPU).
//
// The read is the store's tolerant one (store::readLevelOrCoarser): a coarser level where a
// brick is bad or the volume exceeds the backend's largest edge.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "voxwall/render/TileBackend.h"
#include "voxwall/store/LevelReader.h"
#include "voxwall/store/VolumeStore.h"

namespace voxwall::render {

struct LoadTimes {
    double loadMs = 0;    ///< reading and decoding brick prefixes
    double uploadMs = 0;  ///< the backend's copy (a texture upload until the driver is done)
};

/// The samples of a store's level volume as a backend takes them (moved, not copied).
LevelData levelData(store::LevelVolume&& v);

class FallbackTexture {
  public:
    /// The level is the finest with at most voxelBudget voxels and byteBudget bytes (the
    /// store's coarsest level if none fits).
    FallbackTexture(const store::VolumeStore& store, TileBackend& backend, uint64_t voxelBudget,
                    uint64_t byteBudget = UINT64_MAX);

    const TileVolume& texture() const { return *mVolume; }
    int level() const { return mVolume->level(); }
    const LoadTimes& times() const { return mTimes; }
    const std::vector<std::string>& warnings() const { return mWarnings; }

    /// Level chosen for these budgets (what the constructor loads, barring corrupt bricks).
    static int levelFor(const store::Manifest& m, uint64_t voxelBudget, uint64_t byteBudget);

  private:
    std::vector<std::string> mWarnings;
    LoadTimes mTimes;
    std::unique_ptr<TileVolume> mVolume;
};

}  // namespace voxwall::render
