// EmptySpaceMap.cpp — value ranges per cell and channel, visibility per TF, dilation.
#include "voxwall/render/EmptySpaceMap.h"

#include <algorithm>
#include <cstring>

#include "voxwall/core/Error.h"
#include "voxwall/render/CellVisibility.h"

namespace voxwall::render {

EmptySpaceMap::EmptySpaceMap(Vec3i dims, Vec3i cellSize, int channels)
    : mDims(dims), mCell(cellSize), mChannels(channels) {
    VOXWALL_CHECK(cellSize.x > 0 && cellSize.y > 0 && cellSize.z > 0);
    VOXWALL_CHECK(channels >= 1 && channels <= kMaxChannels);
    for (int a = 0; a < 3; ++a) mGrid[a] = ceilDiv(dims[a], cellSize[a]);
    mMin.assign(size_t(mGrid.product()) * size_t(channels), 0);
    mMax.assign(size_t(mGrid.product()) * size_t(channels), 0);
}

EmptySpaceMap::~EmptySpaceMap() = default;
EmptySpaceMap::EmptySpaceMap(EmptySpaceMap&&) noexcept = default;
EmptySpaceMap& EmptySpaceMap::operator=(EmptySpaceMap&&) noexcept = default;

void EmptySpaceMap::setRange(Vec3i cell, uint32_t lo, uint32_t hi, int channel) {
    VOXWALL_CHECK(cell.x >= 0 && cell.y >= 0 && cell.z >= 0 && cell.x < mGrid.x &&
                  cell.y < mGrid.y && cell.z < mGrid.z);
    VOXWALL_CHECK(channel >= 0 && channel < mChannels);
    const size_t i = index(cell) * size_t(mChannels) + size_t(channel);
    mMin[i] = lo;
    mMax[i] = hi;
}

EmptySpaceMap EmptySpaceMap::fromSamples(Vec3i dims, SampleType type,
                                         std::span<const std::byte> samples, int64_t cellEdge,
                                         int channels) {
    const size_t nch = size_t(channels);
    VOXWALL_CHECK(samples.size() == uint64_t(dims.product()) * sampleBytes(type) * nch);
    EmptySpaceMap map(dims, Vec3i::splat(cellEdge), channels);
    std::fill(map.mMin.begin(), map.mMin.end(), UINT32_MAX);
    for (int64_t z = 0; z < dims.z; ++z)
        for (int64_t y = 0; y < dims.y; ++y)
            for (int64_t x = 0; x < dims.x; ++x) {
                const size_t i = size_t((z * dims.y + y) * dims.x + x) * nch;
                const size_t c = map.index({x / cellEdge, y / cellEdge, z / cellEdge}) * nch;
                for (size_t ch = 0; ch < nch; ++ch) {
                    uint32_t v;
                    if (type == SampleType::UInt8) {
                        v = uint32_t(samples[i + ch]);
                    } else {
                        uint16_t s;
                        std::memcpy(&s, &samples[(i + ch) * 2], 2);
                        v = s;
                    }
                    map.mMin[c + ch] = std::min(map.mMin[c + ch], v);
                    map.mMax[c + ch] = std::max(map.mMax[c + ch], v);
                }
            }
    return map;
}

std::vector<uint8_t> EmptySpaceMap::visibility(const TransferFunction& tf, double windowLo,
                                               double windowHi, Mode mode, double isoValue) const {
    const double span = std::max(windowHi - windowLo, 1e-12);
    return visibility(
        GreyCells(tf, mode, float(1 / span), float(-windowLo / span), float(isoValue)));
}

std::vector<uint8_t> EmptySpaceMap::visibility(const CellTest& visible) const {
    const size_t n = size_t(mGrid.product()), nch = size_t(mChannels);
    std::vector<uint8_t> own(n);
    for (size_t i = 0; i < n; ++i) own[i] = visible(&mMin[i * nch], &mMax[i * nch]);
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
