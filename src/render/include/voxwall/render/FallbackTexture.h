// voxwall/render/FallbackTexture.h — the paper's resident fallback texture: the whole volume at
// the finest level within a budget, loaded once and shown while the view moves (section 5.2).
//
// Also home of readLevelOrCoarser, the loader both the fallback and the tile textures use: a
// brick that cannot be read at level k (corrupt, truncated) is tried at k+1, k+2, ... with a
// warning, because a coarser level reads a shorter prefix of every brick file.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "voxwall/render/VolumeTexture.h"
#include "voxwall/store/VolumeStore.h"

namespace voxwall::render {

struct LoadTimes {
    double loadMs = 0;    ///< reading and decoding brick prefixes
    double uploadMs = 0;  ///< glTexSubImage3D until the driver is done
};

/// Reads box0 (level-0 voxels) at `level`, or at the first coarser level that reads without a
/// FormatError (each failure appended to warnings). Rethrows the last error if none does.
store::LevelVolume readLevelOrCoarser(const store::VolumeStore& store, int level, const Box3i& box0,
                                      std::vector<std::string>& warnings, double* loadMs = nullptr,
                                      unsigned threads = 0);

/// Uploads v; if the driver refuses it (too large), halves it on the CPU and retries, warning.
VolumeTexture uploadOrCoarser(store::LevelVolume v, Vec3i volumeDims,
                              std::vector<std::string>& warnings, double* uploadMs = nullptr);

class FallbackTexture {
  public:
    /// The level is the finest with at most voxelBudget voxels and byteBudget bytes (the
    /// store's coarsest level if none fits).
    FallbackTexture(const store::VolumeStore& store, uint64_t voxelBudget,
                    uint64_t byteBudget = UINT64_MAX);

    const VolumeTexture& texture() const { return mTexture; }
    int level() const { return mTexture.level(); }
    const LoadTimes& times() const { return mTimes; }
    const std::vector<std::string>& warnings() const { return mWarnings; }

    /// Level chosen for these budgets (what the constructor loads, barring corrupt bricks).
    static int levelFor(const store::Manifest& m, uint64_t voxelBudget, uint64_t byteBudget);

  private:
    std::vector<std::string> mWarnings;
    LoadTimes mTimes;
    VolumeTexture mTexture;
};

}  // namespace voxwall::render
