// voxwall/render/EmptySpaceMap.h — per-cell value ranges for empty-space skipping.
//
// The cells are the store's bricks (their min/max from the manifest; bricks not stored read as
// 0), or blocks of an in-memory volume. For a transfer function and mode, a cell is empty when
// nothing in its value range is visible; cells next to a visible one stay visible, because
// trilinear interpolation reaches across a cell's face. One map serves every tile and level:
// ranges are in level-0 voxels, and a level-k voxel never straddles two bricks.
#pragma once

#include <cstdint>
#include <memory>
#include <span>
#include <vector>

#include "voxwall/core/SampleType.h"
#include "voxwall/core/Vec3.h"
#include "voxwall/render/RenderParams.h"
#include "voxwall/render/TransferFunction.h"

namespace voxwall::render {

class EmptySpaceMap {
  public:
    /// Cells of cellSize level-0 voxels over a volume of `dims`, all with range [0, 0].
    EmptySpaceMap(Vec3i dims, Vec3i cellSize);
    /// From level-0 samples (x fastest) of the whole volume.
    static EmptySpaceMap fromSamples(Vec3i dims, SampleType type,
                                     std::span<const std::byte> samples, int64_t cellEdge = 16);
    ~EmptySpaceMap();
    EmptySpaceMap(EmptySpaceMap&&) noexcept;
    EmptySpaceMap& operator=(EmptySpaceMap&&) noexcept;

    Vec3i grid() const { return mGrid; }
    Vec3i cellSize() const { return mCell; }
    Vec3i dims() const { return mDims; }
    void setRange(Vec3i cell, uint32_t lo, uint32_t hi);
    /// Visible cells (1 byte each, x fastest) for these settings; window in stored values.
    std::vector<uint8_t> visibility(const TransferFunction& tf, double windowLo, double windowHi,
                                    Mode mode, double isoValue) const;

  private:
    size_t index(Vec3i c) const { return size_t((c.z * mGrid.y + c.y) * mGrid.x + c.x); }
    Vec3i mDims, mCell, mGrid;
    std::vector<uint32_t> mMin, mMax;
};

}  // namespace voxwall::render
