// voxwall/store/ProgressiveBox.h — a subvolume refined one wavelet level at a time.
//
// The paper's progressive refinement (section 5.2): load a tile's subvolume at a coarse level,
// show it, then refine to level-1, level-2, ... 0 by reading only the next detail coefficients of
// each brick (the next chunk of each file, from where the previous read stopped) and applying one
// inverse Haar step to what is already decoded. Nothing is read twice: after refining from level
// k to 0, exactly the level-0 prefix of every touched brick has been read, once. A store of C
// channels refines every channel (the next chunk holds each channel's details, BrickFile.h) and
// hands out C interleaved samples per voxel, the colour transform undone, as readBox does.
// Levels above the brick pyramids (Manifest::isUpperLevel) have no details to refine with: each
// of them is read whole (its own bricks, small), and refining below them starts the brick prefixes
// at the bricks' coarsest level.
#pragma once

#include <memory>

#include "voxwall/store/VolumeStore.h"

namespace voxwall::store {

class ProgressiveBox {
  public:
    /// Loads level-0 box `box0` (clamped to the volume) at `startLevel`. Throws like readBox.
    ProgressiveBox(const VolumeStore& store, const Box3i& box0, int startLevel,
                   ReadStats* stats = nullptr);
    ~ProgressiveBox();
    ProgressiveBox(ProgressiveBox&&) noexcept;
    ProgressiveBox& operator=(ProgressiveBox&&) noexcept;

    int level() const;
    /// Samples of the box at level(), as readBox(level(), box0) would return them.
    const LevelVolume& volume() const;
    /// One level finer (level() must be > 0).
    void refine(ReadStats* stats = nullptr);
    /// Refines until level() == target (target <= level()).
    void refineTo(int target, ReadStats* stats = nullptr);

  private:
    struct Impl;
    std::unique_ptr<Impl> mImpl;
};

}  // namespace voxwall::store
