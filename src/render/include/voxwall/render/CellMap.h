// voxwall/render/CellMap.h — the CPU ray caster's own empty-space cells, made from the level
// volume it draws.
//
// The store's map (EmptySpaceMap) has a cell per brick (40-48 voxels on a side for the MRI head)
// and is dilated by a whole cell, because a trilinear sample near a face reads the next cell:
// good for a GPU shader that must keep its loop short, coarse for a CPU loop that pays for every
// sample. A CellMap holds, per block of kEdge^3 voxels of the level volume, the minimum and
// maximum of the voxels a trilinear sample in the block can read: the block and one voxel more
// along +x, +y and +z (uint16 bounds widened to steps of 256, so a byte each). So a cell is empty
// for a transfer function exactly when no sample that falls in it can be visible, without dilation.
//
// For the settings of a frame (LUT coordinate of the raw values, mode), distances() gives per
// cell the Chebyshev distance in cells to the nearest cell that is not empty (0: not empty;
// capped at 255), cached while the settings hold: a ray in a cell at distance D leaps the whole
// cube of cells within D - 1 of it in one step.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "voxwall/core/SampleType.h"
#include "voxwall/core/ThreadPool.h"
#include "voxwall/core/Vec3.h"
#include "voxwall/render/RenderParams.h"
#include "voxwall/render/TransferFunction.h"

namespace voxwall::render {

class CellMap {
  public:
    static constexpr int kEdge = 4;  ///< voxels per cell edge

    CellMap() = default;
    /// The ranges of `samples` (x fastest, dims voxels of `type`, one channel), on `pool`.
    CellMap(Vec3i dims, SampleType type, std::span<const std::byte> samples, ThreadPool& pool);

    Vec3i grid() const { return mGrid; }
    Vec3i dims() const { return mDims; }
    bool empty() const { return mLo.empty(); }
    /// Range of cell `c` in raw sample values: exact for uint8 samples, widened to whole steps of
    /// 256 for uint16 (one byte per bound keeps the map at 3 bytes per 64 voxels).
    std::array<uint32_t, 2> range(Vec3i c) const { return range(index(c)); }

    /// What makes a sample visible in a frame. Composite: a raw value v is classified at LUT
    /// coordinate u = v * scale + offset (GL reads the LUT linearly, so the entries on both
    /// sides count). Iso: v >= isoRaw is a hit. `tfId` names the transfer function's content
    /// (CpuRayCaster counts each one it is given).
    struct Key {
        uint64_t tfId = 0;
        Mode mode = Mode::Composite;
        float scale = 0, offset = 0, isoRaw = 0;
        bool operator==(const Key&) const = default;
    };
    /// Distances as described above, one byte per cell (x fastest) and 3 bytes more (the SIMD
    /// loop reads 4 bytes per cell); cached for `key`. Mode::Mip: every cell is visible.
    const uint8_t* distances(const Key& key, const TransferFunction& tf);

  private:
    size_t index(Vec3i c) const { return size_t((c.z * mGrid.y + c.y) * mGrid.x + c.x); }
    std::array<uint32_t, 2> range(size_t i) const {
        return {uint32_t(mLo[i]) << mShift, (uint32_t(mHi[i]) << mShift) | ((1u << mShift) - 1)};
    }
    Vec3i mDims{}, mGrid{};
    int mShift = 0;                 ///< bits dropped from each bound (8 for uint16 samples)
    std::vector<uint8_t> mLo, mHi;  ///< per cell, bounds >> mShift
    std::vector<uint8_t> mDist;
    Key mKey;
    bool mHaveKey = false;
};

}  // namespace voxwall::render
