// EmptySpaceMap.cpp — value ranges per cell, visibility per TF, dilation.
#include "voxwall/render/EmptySpaceMap.h"

#include <algorithm>
#include <cstring>

#include "voxwall/core/Error.h"

namespace voxwall::render {

EmptySpaceMap::EmptySpaceMap(Vec3i dims, Vec3i cellSize) : mDims(dims), mCell(cellSize) {
    VOXWALL_CHECK(cellSize.x > 0 && cellSize.y > 0 && cellSize.z > 0);
    for (int a = 0; a < 3; ++a) mGrid[a] = ceilDiv(dims[a], cellSize[a]);
    mMin.assign(size_t(mGrid.product()), 0);
    mMax.assign(size_t(mGrid.product()), 0);
}

EmptySpaceMap::~EmptySpaceMap() = default;
EmptySpaceMap::EmptySpaceMap(EmptySpaceMap&&) noexcept = default;
EmptySpaceMap& EmptySpaceMap::operator=(EmptySpaceMap&&) noexcept = default;

void EmptySpaceMap::setRange(Vec3i cell, uint32_t lo, uint32_t hi) {
    VOXWALL_CHECK(cell.x >= 0 && cell.y >= 0 && cell.z >= 0 && cell.x < mGrid.x &&
                  cell.y < mGrid.y && cell.z < mGrid.z);
    mMin[index(cell)] = lo;
    mMax[index(cell)] = hi;
}

EmptySpaceMap EmptySpaceMap::fromSamples(Vec3i dims, SampleType type,
                                         std::span<const std::byte> samples, int64_t cellEdge) {
    VOXWALL_CHECK(samples.size() == uint64_t(dims.product()) * sampleBytes(type));
    EmptySpaceMap map(dims, Vec3i::splat(cellEdge));
    std::fill(map.mMin.begin(), map.mMin.end(), UINT32_MAX);
    for (int64_t z = 0; z < dims.z; ++z)
        for (int64_t y = 0; y < dims.y; ++y)
            for (int64_t x = 0; x < dims.x; ++x) {
                const size_t i = size_t((z * dims.y + y) * dims.x + x);
                uint32_t v;
                if (type == SampleType::UInt8) {
                    v = uint32_t(samples[i]);
                } else {
                    uint16_t s;
                    std::memcpy(&s, &samples[i * 2], 2);
                    v = s;
                }
                const size_t c = map.index({x / cellEdge, y / cellEdge, z / cellEdge});
                map.mMin[c] = std::min(map.mMin[c], v);
                map.mMax[c] = std::max(map.mMax[c], v);
            }
    return map;
}

std::vector<uint8_t> EmptySpaceMap::visibility(const TransferFunction& tf, double windowLo,
                                               double windowHi, Mode mode, double isoValue) const {
    const size_t n = size_t(mGrid.product());
    std::vector<uint8_t> own(n, 1);
    if (mode != Mode::Mip) {  // MIP looks for the largest value: nothing is skippable by range
        const double span = std::max(windowHi - windowLo, 1e-12);
        for (size_t i = 0; i < n; ++i) {
            if (mode == Mode::Iso)
                own[i] = mMin[i] <= isoValue && isoValue <= mMax[i];
            else
                own[i] = tf.maxAlpha((mMin[i] - windowLo) / span, (mMax[i] - windowLo) / span) > 0;
        }
    }
    // Dilate by one cell (26-neighbourhood): samples near a face interpolate the neighbour.
    std::vector<uint8_t> out(n, 0);
    for (int64_t z = 0; z < mGrid.z; ++z)
        for (int64_t y = 0; y < mGrid.y; ++y)
            for (int64_t x = 0; x < mGrid.x; ++x) {
                if (!own[index({x, y, z})]) continue;
                for (int64_t dz = std::max<int64_t>(z - 1, 0); dz <= std::min(z + 1, mGrid.z - 1);
                     ++dz)
                    for (int64_t dy = std::max<int64_t>(y - 1, 0);
                         dy <= std::min(y + 1, mGrid.y - 1); ++dy)
                        for (int64_t dx = std::max<int64_t>(x - 1, 0);
                             dx <= std::min(x + 1, mGrid.x - 1); ++dx)
                            out[index({dx, dy, dz})] = 1;
            }
    return out;
}

}  // namespace voxwall::render
