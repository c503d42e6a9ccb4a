// voxwall/store/LevelReader.h — the load stage's tolerant read: a box at a level, or at the first
// coarser level that reads. A brick that cannot be read at level k (corrupt, truncated) is tried
// at k+1, k+2, ... with a warning, because a coarser level reads a shorter prefix of every brick
// file; a box too large for the renderer (maxEdge, e.g. GL_MAX_3D_TEXTURE_SIZE) is read at the
// first level where it fits, the store's own level k+1 (no second definition of a level).
#pragma once

#include <climits>
#include <string>
#include <vector>

#include "voxwall/store/VolumeStore.h"

namespace voxwall::store {

struct LevelReadOptions {
    unsigned threads = 0;   ///< reader threads (0: all cores)
    int maxEdge = INT_MAX;  ///< largest edge of the level box the consumer takes
};

/// What a tolerant read returns besides the samples.
struct LevelReadResult {
    LevelVolume volume;
    std::vector<std::string> warnings;  ///< one per level given up
    ReadStats stats;                    ///< of every attempt
    double ms = 0;                      ///< reading and decoding
};

/// The level-k box of level-0 box box0, as readBox returns it (clamped to the level's dims).
Box3i levelBox(const Manifest& m, const Box3i& box0, int level);

/// Reads box0 (level-0 voxels) at `level`, or at the first coarser level whose box fits
/// options.maxEdge and reads without a FormatError. Rethrows the last error if none does.
LevelReadResult readLevelOrCoarser(const VolumeStore& store, int level, const Box3i& box0,
                                   const LevelReadOptions& options = {});

}  // namespace voxwall::store
