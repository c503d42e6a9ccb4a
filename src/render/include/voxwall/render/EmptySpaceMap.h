// voxwall/render/EmptySpaceMap.h — per-cell value ranges for empty-space skipping.
//
// The cells are the store's bricks (their min/max from the manifest; bricks not stored read as
// 0), or blocks of an in-memory volume. For a transfer function and mode, a cell is empty when
// nothing in its value range is visible; cells next to a visible one stay visible, because
// trilinear interpolation reaches across a cell's face. One map serves every tile and level:
// ranges are in level-0 voxels, and a level-k voxel never straddles two bricks. A colour or
// multi-channel volume has a range per channel and cell; what makes such a cell visible is the
// caller's (visibility() with a test over the C ranges).
#pragma once

#include <cstdint>
#include <functional>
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
    static constexpr int kMaxChannels = 16;

    /// Cells of cellSize level-0 voxels over a volume of `dims` of `channels` (1..kMaxChannels)
    /// channels, every range [0, 0].
    EmptySpaceMap(Vec3i dims, Vec3i cellSize, int channels = 1);
    /// From level-0 samples (x fastest, `channels` interleaved) of the whole volume.
    static EmptySpaceMap fromSamples(Vec3i dims, SampleType type,
                                     std::span<const std::byte> samples, int64_t cellEdge = 16,
                                     int channels = 1);
    ~EmptySpaceMap();
    EmptySpaceMap(EmptySpaceMap&&) noexcept;
    EmptySpaceMap& operator=(EmptySpaceMap&&) noexcept;

    Vec3i grid() const { return mGrid; }
    Vec3i cellSize() const { return mCell; }
    Vec3i dims() const { return mDims; }
    int channels() const { return mChannels; }
    void setRange(Vec3i cell, uint32_t lo, uint32_t hi, int channel = 0);
    /// Visible cells (1 byte each, x fastest) of a single-channel volume for these settings;
    /// window in stored values.
    std::vector<uint8_t> visibility(const TransferFunction& tf, double windowLo, double windowHi,
                                    Mode mode, double isoValue) const;
    /// visible(lo, hi): whether a cell whose channel c ranges over [lo[c], hi[c]] (stored
    /// values) may hold a visible sample.
    using CellTest = std::function<bool(const uint32_t* lo, const uint32_t* hi)>;
    /// Visible cells as above, decided by `visible`; each visible cell's neighbours stay
    /// visible too.
    std::vector<uint8_t> visibility(const CellTest& visible) const;

  private:
    size_t index(Vec3i c) const { return size_t((c.z * mGrid.y + c.y) * mGrid.x + c.x); }
    Vec3i mDims, mCell, mGrid;
    int mChannels = 1;
    std::vector<uint32_t> mMin, mMax;  ///< C entries a cell
};

}  // namespace voxwall::render
