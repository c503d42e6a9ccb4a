// UpperLevels.h (store-internal) — the levels above the brick pyramids, made while converting.
//
// The converter hands over the coarsest level inside the bricks (level `levels`, as readBox
// returns it: decoded from the bricks just coded, zero where a brick is empty) one z-slab of
// planes at a time, in z order. Each level above is the low-pass of the one below
// (wavelet::lowPassPlane), made plane by plane as pairs of planes arrive, and is written as
// kUpperBrickSize bricks once a slab of kUpperBrickSize.z planes of it is complete. Memory: per
// level one plane waiting for its pair and one slab of planes.
#pragma once

#include <filesystem>
#include <memory>

#include "voxwall/core/ThreadPool.h"
#include "voxwall/store/Manifest.h"

namespace voxwall::store {

class UpperLevelWriter {
  public:
    /// For m.upperLevels' levels (upperLevelCount(m.dims, m.levels, m.topVoxels) of them;
    /// m.upperLevels is filled by finish()). Files go to workDir/upperBrickFileName(...).
    UpperLevelWriter(const Manifest& m, std::filesystem::path workDir, int zstdLevel,
                     ThreadPool& pool);
    ~UpperLevelWriter();
    /// `n` consecutive planes of level m.levels (levelDims x, y; channels interleaved; uint8_t or
    /// uint16_t samples as the store's type).
    void addPlanes(const std::byte* planes, int64_t n);
    /// The last planes (odd counts replicated), the last slabs; the levels into m.upperLevels.
    void finish(Manifest& m);
    /// Bytes held (what the pyramid above the bricks costs a convert's memory).
    uint64_t bytesHeld() const;
    /// What a writer for m holds at most, before making one: bytesHeld, and (packed) the coded
    /// bytes of a row of bricks waiting to be appended.
    static uint64_t bytesFor(const Manifest& m);

  private:
    struct Impl;
    std::unique_ptr<Impl> mImpl;
};

}  // namespace voxwall::store
