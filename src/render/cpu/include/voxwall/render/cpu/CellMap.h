// voxwall/render/cpu/CellMap.h — the CPU ray caster's own empty-space cells, made from the level
// volume it draws.
//
// The store's map (EmptySpaceMap) has a cell per brick (40-48 voxels on a side for the MRI head)
// and is dilated by a whole cell, because a trilinear sample near a face reads the next cell:
// good for a GPU shader that must keep its loop short, coarse for a CPU loop that pays for every
// sample. A CellMap looks, per block of kEdge^3 voxels of the level volume, at the minimum and
// maximum of the voxels a trilinear sample in the block can read: the block and one voxel more
// along +x, +y and +z. So a cell is empty for a transfer function exactly when no sample that
// falls in it can be visible, without dilation.
//
// For the settings of a frame (LUT coordinate of the raw values, mode), distances() gives one
// byte per cell, cached while the settings hold: for an empty cell its chessboard distance D in
// cells to the nearest visible one, for a visible cell 0x80 | its distance R to the nearest empty
// one (both 1..127). A ray in an empty cell leaps the whole cube of cells within D - 1 of it; a
// ray in a visible cell looks at the map again only when it leaves the cube within R - 1. The
// ranges are not kept: distances() scans the samples again when the settings change (a pass over
// them on every core), so the map is one byte per 64 voxels.
//
// A colour or multichannel level (C interleaved channels) has a range per channel and cell; what
// makes a cell visible is then the caller's (distances() with a predicate over the C ranges):
// the CPU ray caster asks render's ColourCells (CellVisibility.h), GL's rule too.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <span>
#include <vector>

#include "voxwall/core/SampleType.h"
#include "voxwall/core/ThreadPool.h"
#include "voxwall/core/Vec3.h"
#include "voxwall/render/CellVisibility.h"
#include "voxwall/render/RenderParams.h"
#include "voxwall/render/TransferFunction.h"

namespace voxwall::render {

class CellMap {
  public:
    static constexpr int kEdge = 4;  ///< voxels per cell edge

    CellMap() = default;
    static constexpr int kMaxChannels = 16;

    /// The cells of `samples` (x fastest, dims voxels of `type`, `channels` (1..kMaxChannels)
    /// interleaved samples each), which must outlive the map (its owner holds both);
    /// distances() scans them on `pool`.
    CellMap(Vec3i dims, SampleType type, std::span<const std::byte> samples, ThreadPool& pool,
            int channels = 1);

    Vec3i grid() const { return mGrid; }
    Vec3i dims() const { return mDims; }
    int channels() const { return mChannels; }
    bool empty() const { return mPool == nullptr; }
    /// Range of cell `c` in raw sample values of `channel`, as distances() sees it (scans the
    /// cell's slab).
    std::array<uint32_t, 2> range(Vec3i c, int channel = 0) const;

    /// What makes a sample visible in a frame. Composite: a raw value v is classified at LUT
    /// coordinate u = v * scale + offset (GL reads the LUT linearly, so the entries on both
    /// sides count). Iso: v >= isoRaw is a hit. `tfId` names the transfer function's content
    /// (CpuRayCaster counts each one it is given).
    struct Key {
        uint64_t tfId = 0;
        Mode mode = Mode::Composite;
        float scale = 0, offset = 0, isoRaw = 0;
        /// distances() with a predicate: names what the predicate decides (tfId is then 0).
        uint64_t classId = 0;
        bool operator==(const Key&) const = default;
    };
    /// Distances as described above, one byte per cell (x fastest) and 3 bytes more (the SIMD
    /// loop reads 4 bytes per cell); cached for `key`. Mode::Mip: every cell is visible.
    const uint8_t* distances(const Key& key, const TransferFunction& tf);

    /// visible(lo, hi): whether a cell whose channel c ranges over [lo[c], hi[c]] (raw values)
    /// may hold a visible sample.
    using Visible = std::function<bool(const uint32_t* lo, const uint32_t* hi)>;
    /// Distances as above with visibility decided by `visible` (every channel's ranges); cached
    /// for `key` (key.classId names the predicate's settings).
    const uint8_t* distances(const Key& key, const Visible& visible);

    /// The empty cells of the last distances() (0 before any).
    size_t emptyCells() const { return mEmpty; }
    /// Whether the last distances() found enough to leap: at least 1 cell in kLeapShare empty.
    /// Below it a colour frame draws without the map: there is little to leap, and the lanes'
    /// map reads at the edges of the few empty cells cost what their leaps save.
    static constexpr size_t kLeapShare = 16;
    bool worthLeaping() const { return mEmpty * kLeapShare >= size_t(mGrid.product()); }

  private:
    size_t index(Vec3i c) const { return size_t((c.z * mGrid.y + c.y) * mGrid.x + c.x); }
    /// cell(i, lo, hi) for each cell of slab cz.
    template <class T, class Cell>
    void scan(const T* data, size_t cz, const Cell& cell) const;
    template <class Cell>
    void scanSlab(size_t cz, const Cell& cell) const;  ///< scan() with the sample type's T
    template <class Cell>
    void scanAll(const Cell& cell) const;  ///< every slab, on the pool
    Vec3i mDims{}, mGrid{};
    int mChannels = 1;
    SampleType mType = SampleType::UInt8;
    std::span<const std::byte> mSamples;
    ThreadPool* mPool = nullptr;
    std::vector<uint8_t> mDist;
    Key mKey;
    bool mHaveKey = false;
    size_t mEmpty = 0;  ///< empty cells for mKey
};

}  // namespace voxwall::render
