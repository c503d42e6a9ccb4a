// voxwall/node/LevelVolumes.h — where the store's data meets a render backend: a store's volume
// description, its level volumes as a backend takes them, its empty-space map, and the resident
// fallback volume (the paper's fallback texture: the whole volume at the finest level within a
// budget, loaded once and shown while the view moves, section 5.2). `render` never includes a
// store header; the node engine does this translation.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "voxwall/render/EmptySpaceMap.h"
#include "voxwall/render/Sampling.h"
#include "voxwall/render/TileBackend.h"
#include "voxwall/store/LevelReader.h"
#include "voxwall/store/VolumeStore.h"

namespace voxwall::node {

/// VolumeInfo of a store: dims, spacing, sample type, value range of the stored bricks.
render::VolumeInfo volumeInfo(const store::Manifest& m);
/// The samples of a store's level volume as a backend takes them (moved, not copied).
render::LevelData levelData(store::LevelVolume&& v);
/// Cell value ranges from the manifest's bricks (a cell per brick; unstored bricks read 0).
render::EmptySpaceMap emptySpaceMap(const store::Manifest& m);

struct LoadTimes {
    double loadMs = 0;    ///< reading and decoding brick prefixes
    double uploadMs = 0;  ///< the backend's copy (a texture upload until the driver is done)
};

class FallbackVolume {
  public:
    /// The level is the finest with at most voxelBudget voxels and byteBudget bytes (the
    /// store's coarsest level if none fits), or coarser where a brick is bad or the volume
    /// exceeds the backend's largest edge (store::readLevelOrCoarser).
    FallbackVolume(const store::VolumeStore& store, render::TileBackend& backend,
                   uint64_t voxelBudget, uint64_t byteBudget = UINT64_MAX);

    const render::TileVolume& volume() const { return *mVolume; }
    int level() const { return mVolume->level(); }
    const LoadTimes& times() const { return mTimes; }
    const std::vector<std::string>& warnings() const { return mWarnings; }

    /// Level chosen for these budgets (what the constructor loads, barring corrupt bricks).
    static int levelFor(const store::Manifest& m, uint64_t voxelBudget, uint64_t byteBudget);

  private:
    std::vector<std::string> mWarnings;
    LoadTimes mTimes;
    std::unique_ptr<render::TileVolume> mVolume;
};

}  // namespace voxwall::node
